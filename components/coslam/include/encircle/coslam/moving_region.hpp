#pragma once
/// @file
/// The moving object's region (one dominant target, seed 000): a vertical cylinder around the
/// median of the current dynamic points, carried on at its estimated velocity while they are
/// missing. CoSlam uses it to keep the target out of the static map (PnP, single-camera mapping,
/// static confirmation; see MovingObjectOptions). Pure: no DDS, no map — the caller passes this
/// frame's dynamic points and asks where the region is.
#include <Eigen/Geometry>
#include <span>

#include "encircle/core/time.hpp"
#include "encircle/geometry/camera_model.hpp"

namespace encircle::coslam {

/// The moving object's region (one dominant target, seed 000): a vertical cylinder around the
/// median of the current dynamic points, carried on at its estimated velocity while they are
/// missing. Inside it static points do not feed the PnP, single-camera mapping does not run and
/// new points are not confirmed static — so the target cannot creep back into the static map
/// when cross-camera matches on it thin out (measured: without it, after ~25 s of orbiting).
/// The SFU code similarly gated dynamic points by distance to the previous target estimate.
struct MovingObjectOptions {
  bool enabled = true;
  double radius_m = 0.35;  ///< cylinder radius about the centre (target radius 0.2 m + margin)
  double height_margin_m = 0.2;  ///< above the highest dynamic point (and below the floor)
  int min_points = 8;            ///< dynamic points needed to update the region
  double hold_s = 5.0;           ///< extrapolated this long without an update, then dropped
  double velocity_time_constant_s = 1.0;  ///< low-pass of the centre's velocity
  /// Dynamic points that stop moving inside the region stay dynamic (ClassifierOptions::
  /// frames_still_to_static applies outside it): when the target stops, its points are still
  /// the target. Measured without it: the target halts at the end of the paper's path, within
  /// 1 s its points turn static, the few false dynamic points left pull target_estimator away
  /// and a camera loses the target 2 s later.
  bool keep_still_points_dynamic = true;
  /// Throws InvalidArgument naming the field (scope "coslam.moving_object").
  void validate() const;
};

/// The motion check of dynamic points (issue 15; classification.hpp check_dynamic_motion): with
/// two cameras a wrong cross-camera match — a target feature in one camera, a background one in
/// the other, at the target's silhouette — re-triangulates consistently at every instant (two
/// views always meet on the epipolar line), so the same-instant test cannot expose it. Over
/// several frames it can: as the target moves, such a point slides along the background camera's
/// ray, at about twice the target's speed and in another direction, while the target's own points
/// move together. A dynamic point is reported only when
///   - its horizontal velocity over its last window_fixes fits (least-squares slope) is within
///     max_velocity_difference_mps of the consensus (component-wise median) of the velocities of
///     every dynamic point with that many fits, when at least min_points_for_consensus have them;
///   - or, while it is younger or there is no consensus, it lies inside the moving-object region
///     (the region as a prior: the object is where its points were; without a region, reported).
/// A point inconsistent for max_inconsistent_frames consecutive fits is a false match: discarded.
/// Measured on the scripted 20 s two-robot sequence (coslam_sequence --points-csv, offline over
/// the reported points): false dynamic points move at a median 0.090 m/s from the target's
/// velocity, the target's at 0.001 (90 % below 0.077); the rule kept 98.5 % of the reports within
/// 0.1 m of the target and raised their share from 0.776 to 0.970.
struct DynamicMotionOptions {
  bool enabled = true;
  int window_fixes = 10;                      ///< fits a point's velocity is taken over
  double max_velocity_difference_mps = 0.05;  ///< from the consensus velocity, horizontal
  int min_points_for_consensus = 5;           ///< points with a velocity needed for a consensus
  int max_inconsistent_frames = 30;           ///< consecutive inconsistent fits, then false
  /// Throws InvalidArgument naming the field (scope "coslam.dynamic_motion").
  void validate() const;
};

/// What the motion check did in one frame set.
struct DynamicMotionStats {
  bool consensus = false;  ///< a consensus velocity was formed
  Eigen::Vector2d consensus_velocity_mps = Eigen::Vector2d::Zero();
  int with_velocity = 0;         ///< fitted points with window_fixes fits
  int consistent = 0;            ///< … agreeing with the consensus (reported)
  int inconsistent = 0;          ///< … disagreeing (not reported)
  int young_in_region = 0;       ///< judged by the region: inside (reported)
  int young_outside_region = 0;  ///< … outside (not reported)
  int discarded = 0;             ///< inconsistent for max_inconsistent_frames: false
};

/// The region's bounding box in one camera's ideal (undistorted) image, pixels. Empty (u1 < u0)
/// when there is no region or no part of it is in front of the camera.
struct RegionImageBox {
  double u0 = 0.0, v0 = 0.0, u1 = -1.0, v1 = -1.0;
  bool empty() const { return u1 < u0 || v1 < v0; }
  bool contains(const Eigen::Vector2d& uv) const {
    return uv.x() >= u0 && uv.x() <= u1 && uv.y() >= v0 && uv.y() <= v1;
  }
};

/// The region and its update rule. World frame: z up, the floor at z = 0.
class MovingRegion {
 public:
  /// Dynamic points farther than this many radii (horizontally) from a held region are not the
  /// object: one object is tracked, a point that far belongs to something else or is false.
  static constexpr double kGateRadii = 3.0;
  /// The region's top is this quantile of the points' heights (kSample rule) plus the margin:
  /// robust to a few false points above the object, while the highest true ones are inside.
  static constexpr double kTopQuantile = 0.95;
  /// Smallest time step of the velocity update, s: two updates at the same stamp (or 1 ns
  /// apart) must not divide by zero.
  static constexpr double kMinStepS = 1e-3;
  /// The image box is the hull of this many points around each of the cylinder's two rims.
  static constexpr int kRimSamples = 8;
  /// Rim points closer than this in front of the camera are left out of the image box, m
  /// (a point at or behind the image plane has no meaningful projection).
  static constexpr double kMinDepthM = 0.05;

  /// Throws InvalidArgument (MovingObjectOptions::validate) for bad options.
  explicit MovingRegion(MovingObjectOptions options);

  /// One frame at `stamp` with the world positions of this frame's dynamic points. With at
  /// least min_points of them (finite, inside the gate of a held region) the centre becomes
  /// their median (x, y; kSample rule), the top their kTopQuantile height and the velocity is
  /// low-passed (time constant velocity_time_constant_s); with fewer the held region is carried
  /// on at its velocity, and dropped hold_s after its last update. A stamp before the region's
  /// (the clock went back: a replay restarted) drops the held region first, then updates as on
  /// a first frame. Non-finite points are ignored. Disabled (options.enabled false): never
  /// valid. Returns the number of points used (0 when the region was not updated).
  int update(Time stamp, std::span<const Eigen::Vector3d> dynamic_points_world);

  /// Drops the region (not valid until min_points dynamic points are seen again).
  void reset();

  bool valid() const { return valid_; }
  /// Centre (x, y) at stamp(), m (updated or extrapolated); zero before the first update.
  const Eigen::Vector2d& centre() const { return centre_; }
  /// Low-passed velocity of the centre, m/s.
  const Eigen::Vector2d& velocity() const { return velocity_; }
  /// Height of the region's top without the margin, m (the kTopQuantile height).
  double z_top() const { return z_top_; }
  /// Stamp of the centre (the last update or extrapolation).
  Time stamp() const { return stamp_; }
  /// Stamp of the last update from points.
  Time updated() const { return updated_; }
  const MovingObjectOptions& options() const { return opt_; }

  /// Whether a world point is inside the cylinder: within radius_m of the centre horizontally
  /// and between −height_margin_m and z_top + height_margin_m. False when not valid.
  bool contains(const Eigen::Vector3d& p_world) const;

  /// The region's box in the ideal image of a camera at T_camera_world (`ideal`: a model
  /// without distortion, CameraModel::ideal()): the hull of the projections of kRimSamples
  /// points on each rim (z = −height_margin_m and z_top + height_margin_m) that lie at least
  /// kMinDepthM in front. Empty when not valid or no rim point is in front.
  RegionImageBox image_box(const Eigen::Isometry3d& T_camera_world,
                           const geometry::CameraModel& ideal) const;

 private:
  MovingObjectOptions opt_;
  bool valid_ = false;
  Eigen::Vector2d centre_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity_ = Eigen::Vector2d::Zero();
  double z_top_ = 0.0;
  Time updated_;
  Time stamp_;
};

}  // namespace encircle::coslam
