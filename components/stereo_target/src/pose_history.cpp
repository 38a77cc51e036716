// Rig poses by stamp (pose_history.hpp).
#include "encircle/stereo_target/pose_history.hpp"

#include <algorithm>
#include <cstdlib>

namespace encircle::stereo_target {

const char* to_string(PoseLookup r) {
  switch (r) {
    case PoseLookup::kOk:
      return "ok";
    case PoseLookup::kMissing:
      return "pose_missing";
    case PoseLookup::kTooOld:
      return "pose_too_old";
  }
  return "?";
}

void PoseHistory::add(const RigPose& p) {
  const auto it = std::upper_bound(poses_.begin(), poses_.end(), p.stamp,
                                   [](Time t, const RigPose& q) { return t < q.stamp; });
  poses_.insert(it, p);
  const Time newest = poses_.back().stamp;
  while (poses_.size() > 2 && newest - poses_.front().stamp > span_) poses_.pop_front();
}

PoseLookup PoseHistory::at(Time stamp, Duration max_gap, RigPose& out) const {
  if (poses_.empty()) return PoseLookup::kMissing;
  const auto after = std::lower_bound(poses_.begin(), poses_.end(), stamp,
                                      [](const RigPose& q, Time t) { return q.stamp < t; });
  if (after != poses_.end() && after != poses_.begin() && after->stamp != stamp) {
    const RigPose& a = *(after - 1);
    const RigPose& b = *after;
    if (b.stamp - a.stamp <= 2 * max_gap) {
      const double f = to_seconds(stamp - a.stamp) / to_seconds(b.stamp - a.stamp);
      out.stamp = stamp;
      out.T_world_rig = Eigen::Isometry3d::Identity();
      out.T_world_rig.linear() = Eigen::Quaterniond(a.T_world_rig.linear())
                                     .slerp(f, Eigen::Quaterniond(b.T_world_rig.linear()))
                                     .toRotationMatrix();
      out.T_world_rig.translation() =
          (1.0 - f) * a.T_world_rig.translation() + f * b.T_world_rig.translation();
      out.covariance_rig = f < 0.5 ? a.covariance_rig : b.covariance_rig;
      return PoseLookup::kOk;
    }
  }
  // The nearest sample.
  const RigPose* best = nullptr;
  if (after != poses_.end()) best = &*after;
  if (after != poses_.begin()) {
    const RigPose& prev = *(after - 1);
    if (!best ||
        std::llabs((stamp - prev.stamp).count()) < std::llabs((best->stamp - stamp).count())) {
      best = &prev;
    }
  }
  if (std::llabs((best->stamp - stamp).count()) > max_gap.count()) return PoseLookup::kTooOld;
  out = *best;
  return PoseLookup::kOk;
}

}  // namespace encircle::stereo_target
