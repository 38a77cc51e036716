#include "encircle/nbv/stereo_rig.hpp"

#include <algorithm>
#include <optional>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/stereo/triangulation.hpp"

namespace encircle::nbv {

void StereoRig::validate() const {
  geometry::RectifiedStereo::validate("stereo_rig");
  OptionChecker c("stereo_rig");
  c.ge("margin_px", margin_px, 0.0);
  c.require(2.0 * margin_px < width_px && 2.0 * margin_px < height_px, "margin_px",
            "must leave part of the image");
  c.nested([&] { covariance.validate("stereo_rig.covariance"); });
  for (const auto& [kind, d] : detection) {
    const char* name =
        kind == static_cast<std::uint8_t>(stereo::TargetKind::kMarker) ? "marker" : "ball";
    c.nested([&] { d.validate(std::string("stereo_rig.detection.") + name); });
  }
  c.throw_if_any();
}

bool StereoRig::in_view(const Eigen::Vector3d& q) const {
  return in_both_images(q, margin_px);
}

RigModel stereo_rig_model(const StereoRig& rig) {
  rig.validate();
  RigModel m;
  const stereo::PoseCovariance pose = rig.pose_covariance();
  // With calibration σ's the model's Σ includes L Lᵀ (CovarianceTerms::calibration) and each
  // view carries L, so the planner predicts the consider filter's update (nbv.hpp).
  const stereo::CalibrationUncertainty& cal = rig.covariance.calibration;
  const bool calibrated = cal.baseline_sigma_m > 0.0 || cal.focal_sigma_px > 0.0 ||
                          cal.disparity_offset_sigma_px > 0.0 || cal.row_alignment_sigma_px > 0.0 ||
                          cal.principal_point_sigma_px > 0.0;
  m.covariance = [rig, pose, calibrated](
                     const PlannedTarget& t,
                     const Eigen::Vector3d& q) -> std::optional<ViewCovariance> {
    const auto it = rig.detection.find(t.kind);
    const stereo::DetectionNoise none{};
    const auto d = stereo::relative_covariance_derivatives(
        q, rig.f_px, rig.baseline_m, rig.covariance, it == rig.detection.end() ? none : it->second,
        pose);
    if (!d) return std::nullopt;
    ViewCovariance v;
    v.sigma = d.value.covariance;
    v.d_sigma_dq = d.value.d_covariance_dq;
    if (calibrated) {
      const auto l =
          stereo::calibration_sensitivity(q, rig.f_px, rig.baseline_m, rig.covariance.calibration);
      if (!l) return std::nullopt;
      v.calibration = l.value;
    }
    return v;
  };
  m.in_view = [rig](const Eigen::Vector3d& q) { return rig.in_view(q); };
  return m;
}

double image_centring_yaw(const StereoRig& rig, const std::vector<PlannedTarget>& targets,
                          const Eigen::Vector3d& c) {
  const double middle = centring_yaw(targets, c);
  if (targets.empty()) return middle;
  // g(yaw) = right margin − left margin of the group's columns; decreasing in the yaw.
  const auto g = [&](double yaw) -> std::optional<double> {
    const Eigen::Isometry3d T = level_rig_pose(c, yaw);
    double hi = -1e300, lo = 1e300;
    for (const auto& t : targets) {
      const Eigen::Vector3d q = T.linear().transpose() * (t.x_world - c);
      if (!(q.z() > 1e-6)) return std::nullopt;
      const double k = rig.f_px / q.z();
      hi = std::max(hi, k * (q.x() + 0.5 * rig.baseline_m) + rig.cx_px);  // left image
      lo = std::min(lo, k * (q.x() - 0.5 * rig.baseline_m) + rig.cx_px);  // right image
    }
    return (rig.width_px - 0.5 - hi) - (lo + 0.5);
  };
  double a = middle - 0.5, b = middle + 0.5;
  const auto ga = g(a), gb = g(b);
  if (!ga || !gb || !(*ga >= 0.0 && *gb <= 0.0)) return middle;
  for (int i = 0; i < 40; ++i) {
    const double m = 0.5 * (a + b);
    const auto gm = g(m);
    if (!gm) return middle;
    (*gm >= 0.0 ? a : b) = m;
  }
  return wrap_angle(0.5 * (a + b));
}

}  // namespace encircle::nbv
