#include "encircle/mocap/mocap_frames.hpp"

#include <cmath>

#include "encircle/geometry/transform.hpp"

namespace encircle::mocap {

std::optional<UpAxis> parse_up_axis(std::string_view s) {
  if (s == "y") return UpAxis::kY;
  if (s == "z") return UpAxis::kZ;
  return std::nullopt;
}

Eigen::Matrix3d world_from_motive(UpAxis up) {
  if (up == UpAxis::kZ) return Eigen::Matrix3d::Identity();
  // R_x(+90°): (x, y, z)_motive -> (x, -z, y)_world
  Eigen::Matrix3d C;
  C << 1, 0, 0,  //
      0, 0, -1,  //
      0, 1, 0;
  return C;
}

std::string_view rejection_name(BodyRejection r) {
  switch (r) {
    case BodyRejection::kNone:
      return "none";
    case BodyRejection::kUntracked:
      return "untracked";
    case BodyRejection::kInvalidPosition:
      return "invalid_position";
    case BodyRejection::kInvalidQuaternion:
      return "invalid_quaternion";
  }
  return "unknown";
}

BodyPoseResult body_pose_in_world(const natnet::RigidBodySample& b, UpAxis up,
                                  bool accept_untracked) {
  BodyPoseResult out;
  if (!b.tracking_valid() && !accept_untracked) {
    out.rejection = BodyRejection::kUntracked;
    return out;
  }
  const Eigen::Vector3d p(b.position[0], b.position[1], b.position[2]);
  if (!p.allFinite()) {
    out.rejection = BodyRejection::kInvalidPosition;
    return out;
  }
  const auto& q = b.orientation_xyzw;
  Eigen::Quaterniond qm(q[3], q[0], q[1], q[2]);
  const double n = qm.norm();
  if (!std::isfinite(n) || std::abs(n - 1.0) > kQuaternionNormTolerance) {
    out.rejection = BodyRejection::kInvalidQuaternion;
    return out;
  }
  qm.normalize();
  const Eigen::Matrix3d C = world_from_motive(up);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = C * qm.toRotationMatrix() * C.transpose();
  T.translation() = C * p;
  out.T_world_body = T;
  return out;
}

natnet::RigidBodySample motive_sample_from_world(std::int32_t id,
                                                 const Eigen::Isometry3d& T_world_body, UpAxis up) {
  const Eigen::Matrix3d C = world_from_motive(up);
  const Eigen::Vector3d p = C.transpose() * T_world_body.translation();
  const Eigen::Quaterniond q(C.transpose() * T_world_body.linear() * C);
  natnet::RigidBodySample s;
  s.id = id;
  s.position = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
  s.orientation_xyzw = {static_cast<float>(q.x()), static_cast<float>(q.y()),
                        static_cast<float>(q.z()), static_cast<float>(q.w())};
  s.params = 0x01;  // tracking valid
  return s;
}

Eigen::Isometry3d offset_transform(const Eigen::Vector3d& xyz_m, const Eigen::Vector3d& rpy_rad) {
  const double v[6] = {xyz_m.x(), xyz_m.y(), xyz_m.z(), rpy_rad.x(), rpy_rad.y(), rpy_rad.z()};
  return geometry::isometry_from_xyz_rpy(v, "offset");
}

Duration ServerClockMapper::ticks_to_duration(std::uint64_t ticks, std::uint64_t hz) {
  constexpr std::uint64_t kNsPerS = 1'000'000'000ULL;
  // (ticks / hz) s + (ticks % hz) / hz s; the remainder term stays below 2^64 for hz < 1.8e10.
  const std::uint64_t whole = ticks / hz;
  const std::uint64_t rest = ticks % hz;
  return Duration{static_cast<std::int64_t>(whole * kNsPerS + rest * kNsPerS / hz)};
}

Time ServerClockMapper::map(const natnet::FrameOfData& f, std::uint64_t hz, Time received) {
  Duration t_tx, t_exposure;
  if (hz > 0 && f.stamp_transmit != 0) {
    t_tx = ticks_to_duration(f.stamp_transmit, hz);
    t_exposure = ticks_to_duration(f.stamp_mid_exposure, hz);
  } else {
    t_tx = t_exposure = seconds_to_duration(f.timestamp_s);
  }
  if (last_tx_ && t_tx < *last_tx_) {
    reset();
    ++resets_;
  }
  last_tx_ = t_tx;
  const Duration d = received - Time{t_tx.count()};
  // Monotonic deque: drop samples that can no longer be the minimum, then those out of the window.
  while (!minima_.empty() && minima_.back().d >= d) minima_.pop_back();
  minima_.push_back({received, d});
  while (minima_.front().received < received - window_) minima_.pop_front();
  return Time{t_exposure.count()} + minima_.front().d;
}

std::optional<Duration> ServerClockMapper::offset() const {
  if (minima_.empty()) return std::nullopt;
  return minima_.front().d;
}

void ServerClockMapper::reset() {
  minima_.clear();
  last_tx_.reset();
}

}  // namespace encircle::mocap
