#include "encircle/coslam/moving_region.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/core/quantile.hpp"

namespace encircle::coslam {

void MovingObjectOptions::validate() const {
  OptionChecker c("coslam.moving_object");
  c.gt("radius_m", radius_m, 0.0)
      .finite("radius_m", radius_m)
      .ge("height_margin_m", height_margin_m, 0.0)
      .ge("min_points", min_points, 3);
  c.ge("hold_s", hold_s, 0.0).gt("velocity_time_constant_s", velocity_time_constant_s, 0.0);
  c.throw_if_any();
}

void DynamicMotionOptions::validate() const {
  OptionChecker c("coslam.dynamic_motion");
  c.ge("window_fixes", window_fixes, 3)
      .gt("max_velocity_difference_mps", max_velocity_difference_mps, 0.0)
      .finite("max_velocity_difference_mps", max_velocity_difference_mps);
  c.ge("min_points_for_consensus", min_points_for_consensus, 3)
      .ge("max_inconsistent_frames", max_inconsistent_frames, 1);
  c.throw_if_any();
}

MovingRegion::MovingRegion(MovingObjectOptions options) : opt_(options) {
  opt_.validate();
}

void MovingRegion::reset() {
  valid_ = false;
  velocity_.setZero();
}

int MovingRegion::update(Time stamp, std::span<const Eigen::Vector3d> dynamic_points_world) {
  if (!opt_.enabled) {
    valid_ = false;
    return 0;
  }
  if (valid_ && stamp < stamp_) reset();
  std::vector<double> xs, ys, zs;
  for (const Eigen::Vector3d& p : dynamic_points_world) {
    if (!p.allFinite()) continue;
    if (valid_ && (p.head<2>() - centre_).norm() > kGateRadii * opt_.radius_m) continue;
    xs.push_back(p.x());
    ys.push_back(p.y());
    zs.push_back(p.z());
  }
  if (static_cast<int>(xs.size()) >= opt_.min_points) {
    const Eigen::Vector2d c(median(std::move(xs), QuantileRule::kSample),
                            median(std::move(ys), QuantileRule::kSample));
    const double z_top = quantile(zs, kTopQuantile, QuantileRule::kSample);
    if (valid_) {
      const double dt = std::max(kMinStepS, to_seconds(stamp - updated_));
      const double a = std::min(1.0, dt / opt_.velocity_time_constant_s);
      velocity_ = (1.0 - a) * velocity_ +
                  a * (c - centre_) / std::max(dt, to_seconds(stamp - stamp_) + kMinStepS);
    } else {
      velocity_.setZero();
    }
    centre_ = c;
    z_top_ = z_top;
    updated_ = stamp;
    stamp_ = stamp;
    valid_ = true;
    return static_cast<int>(zs.size());
  }
  if (valid_) {
    if (to_seconds(stamp - updated_) > opt_.hold_s) {
      valid_ = false;
    } else {
      centre_ += velocity_ * to_seconds(stamp - stamp_);
      stamp_ = stamp;
    }
  }
  return 0;
}

bool MovingRegion::contains(const Eigen::Vector3d& p) const {
  return valid_ && (p.head<2>() - centre_).norm() <= opt_.radius_m &&
         p.z() <= z_top_ + opt_.height_margin_m && p.z() >= -opt_.height_margin_m;
}

RegionImageBox MovingRegion::image_box(const Eigen::Isometry3d& T_camera_world,
                                       const geometry::CameraModel& ideal) const {
  RegionImageBox box;
  if (!valid_) return box;
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  bool any = false;
  for (int k = 0; k < kRimSamples; ++k) {
    const double a = 2.0 * kPi * k / static_cast<double>(kRimSamples);
    for (double z : {-opt_.height_margin_m, z_top_ + opt_.height_margin_m}) {
      const Eigen::Vector3d pw(centre_.x() + opt_.radius_m * std::cos(a),
                               centre_.y() + opt_.radius_m * std::sin(a), z);
      const Eigen::Vector3d pc = T_camera_world * pw;
      if (pc.z() < kMinDepthM) continue;
      const Eigen::Vector2d uv = ideal.project_ideal(pc);
      u0 = std::min(u0, uv.x());
      v0 = std::min(v0, uv.y());
      u1 = std::max(u1, uv.x());
      v1 = std::max(v1, uv.y());
      any = true;
    }
  }
  if (any) box = RegionImageBox{u0, v0, u1, v1};
  return box;
}

}  // namespace encircle::coslam
