#pragma once
/// @file
/// The rig's recent poses by stamp, for the pose at a stereo pair's capture time (seed 001 §9:
/// r_global = R r_relative + r_cameras needs the pose of the instant the pair was taken). Between
/// two samples that bracket the stamp the pose is interpolated (position linearly, rotation by
/// slerp; the covariance of the nearer sample); outside them the nearest sample is used if it is
/// within the allowed age. A pose that is missing or too old is a reason, never a guess.
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>

#include "encircle/core/time.hpp"
#include "encircle/stereo/covariance.hpp"

namespace encircle::stereo_target {

/// One pose of the rig: T_world_rig with its 6×6 covariance in the rig frame
/// (stereo/covariance.hpp).
struct RigPose {
  Time stamp;
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
  stereo::PoseCovariance covariance_rig = stereo::PoseCovariance::Zero();
};

/// Why a lookup gave no pose.
enum class PoseLookup : std::uint8_t {
  kOk = 0,
  kMissing,  ///< no pose received yet
  kTooOld,   ///< the nearest pose is farther than max_gap from the stamp (older or newer)
};
/// "ok", "pose_missing", "pose_too_old" (status counter names).
const char* to_string(PoseLookup r);

/// Recent rig poses (bounded). Not thread-safe.
class PoseHistory {
 public:
  /// Keeps the poses of the last `span` before the newest one.
  explicit PoseHistory(Duration span = std::chrono::seconds(2)) : span_(span) {}

  /// Adds a pose; poses older than the newest are inserted in order (a late sample still helps).
  void add(const RigPose& p);

  /// The pose at `stamp`: interpolated between bracketing samples less than 2·max_gap apart, or
  /// the nearest sample when it is within max_gap of the stamp.
  PoseLookup at(Time stamp, Duration max_gap, RigPose& out) const;

  std::size_t size() const { return poses_.size(); }
  /// True when a pose at or after `stamp` has been added (a lookup at `stamp` can interpolate).
  bool covers(Time stamp) const { return !poses_.empty() && poses_.back().stamp >= stamp; }

 private:
  Duration span_;
  std::deque<RigPose> poses_;  // by stamp
};

}  // namespace encircle::stereo_target
