#pragma once
/// @file
/// The target's motion: a constant-speed walk along a path, parameterised by arc length.
/// Default: seed 000 §IV-B, a 3 m × 1 m rectangle at 0.06 m/s traversed exactly once (8 m,
/// 133.3 s), then the target stops and reports the path completed.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "encircle/geometry/pose.hpp"
#include "encircle/geometry/room.hpp"

namespace encircle::world_sim {

/// Which path the target drives.
enum class TargetPathKind {
  kRectangle,    ///< closed rectangle from `start`, first side along the start heading
  kFigureEight,  ///< closed figure eight (1:2 Lissajous) centred on `figure_eight_centre`
  kRandomWalk,   ///< seeded random walk of `random_walk_length_m`, bounded in the room
  kStationary,   ///< stands at `start` for ever (progress stays 0)
};

/// Target path options (lengths m, speeds m/s, times s, angles rad; world frame).
struct TargetPathOptions {
  TargetPathKind kind = TargetPathKind::kRectangle;
  double speed_mps = 0.06;     ///< along the path (seed 000 §IV-B)
  double start_delay_s = 0.0;  ///< stands still at the start this long after the world starts
  /// Start pose of the rectangle and the random walk. Default: the rectangle's corners are
  /// (0,0), (3,0), (3,1), (0,1), driven in that (counter-clockwise) order from (0,0) heading +x.
  geometry::Pose2D start{0.0, 0.0, 0.0};
  int laps = 1;  ///< closed paths (rectangle, figure eight): times around

  double rectangle_length_m = 3.0;    ///< first side, along the start heading
  double rectangle_width_m = 1.0;     ///< second side
  bool rectangle_counter_clockwise = true;  ///< turns left at the corners (false: right)

  /// Figure eight x = c_x + (L/2)·sin φ, y = c_y + (W/2)·sin 2φ, φ: 0 → 2π; starts at the centre
  /// heading up-right. Default: the same 3 m × 1 m footprint as the rectangle.
  Eigen::Vector2d figure_eight_centre{1.5, 0.5};
  double figure_eight_length_m = 3.0;  ///< extent along x
  double figure_eight_width_m = 1.0;   ///< extent along y
  int figure_eight_samples = 720;      ///< polyline vertices per lap (arc-length accuracy)

  double random_walk_length_m = 8.0;        ///< then stops (completed), like the rectangle
  std::uint64_t random_walk_seed = 1;       ///< std::mt19937_64 seed
  double random_walk_step_m = 0.05;         ///< polyline vertex spacing
  double random_walk_turn_sigma_rad = 0.15; ///< heading change per step, 1σ
  /// The walk stays this far from every wall, so robots orbiting it at d̂_T ≈ 1.92 m (seed 000
  /// §IV-B) stay inside the room too.
  double random_walk_wall_margin_m = 2.5;

  /// Throws encircle::InvalidArgument naming every broken rule (scope "world_sim.target").
  void validate() const;
};

/// The target's state at an instant.
struct TargetState {
  geometry::Pose2D pose;                   ///< base centre on the floor; yaw = direction of travel
  Eigen::Vector2d velocity_mps{0.0, 0.0};  ///< world frame
  double progress = 0.0;                 ///< travelled / path length, in [0, 1]
  bool completed = false;                ///< the whole path has been driven; the target stands
  bool moving = false;                   ///< started (delay over) and not completed
};

/// A path sampled as a polyline with cumulative arc length; evaluated in O(log n).
class TargetPath {
 public:
  /// Builds the path; throws encircle::InvalidArgument on bad options or when the path (or the
  /// random walk's region) does not fit in the room.
  TargetPath(const TargetPathOptions& options, const geometry::Room& room);

  /// State `elapsed_s` after the world started (before start_delay_s: at the start, still).
  TargetState at(double elapsed_s) const;

  /// Total length over all laps, m (0 for a stationary target).
  double length_m() const { return cumulative_m_.back(); }
  /// Time from world start until the path is completed, s (infinite for a stationary target).
  double completion_time_s() const;
  /// Where the target starts (before it moves).
  geometry::Pose2D start_pose() const;
  /// The polyline (one lap repeated `laps` times for closed paths), world frame.
  const std::vector<Eigen::Vector2d>& vertices() const { return vertices_; }

 private:
  TargetPathOptions options_;
  std::vector<Eigen::Vector2d> vertices_;
  std::vector<double> cumulative_m_;  // arc length at each vertex, cumulative_m_[0] = 0
};

}  // namespace encircle::world_sim
