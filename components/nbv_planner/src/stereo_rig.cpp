#include "encircle/nbv/stereo_rig.hpp"

#include "encircle/core/check.hpp"
#include "encircle/stereo/triangulation.hpp"

namespace encircle::nbv {

void StereoRig::validate() const {
  OptionChecker c("stereo_rig");
  c.gt("f_px", f_px, 0.0).finite("f_px", f_px);
  c.finite("cx_px", cx_px).finite("cy_px", cy_px);
  c.gt("width_px", width_px, 0).gt("height_px", height_px, 0);
  c.gt("baseline_m", baseline_m, 0.0).finite("baseline_m", baseline_m);
  c.ge("margin_px", margin_px, 0.0);
  c.require(2.0 * margin_px < width_px && 2.0 * margin_px < height_px, "margin_px",
            "must leave part of the image");
  c.throw_if_any();
  covariance.validate("stereo_rig.covariance");
  for (const auto& [kind, d] : detection)
    d.validate("stereo_rig.detection." + std::to_string(kind));
}

bool StereoRig::in_view(const Eigen::Vector3d& q) const {
  const auto px = stereo::project(q, f_px, baseline_m);
  if (!px) return false;
  const double lo_x = -0.5 + margin_px, hi_x = width_px - 0.5 - margin_px;
  const double lo_y = -0.5 + margin_px, hi_y = height_px - 0.5 - margin_px;
  const double xl = px.value.x_left_px + cx_px, xr = px.value.x_right_px + cx_px,
               y = px.value.y_px + cy_px;
  return xl >= lo_x && xl <= hi_x && xr >= lo_x && xr <= hi_x && y >= lo_y && y <= hi_y;
}

RigModel stereo_rig_model(const StereoRig& rig) {
  rig.validate();
  RigModel m;
  const stereo::PoseCovariance pose = rig.pose_covariance();
  m.covariance = [rig, pose](const PlannedTarget& t,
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
    return v;
  };
  m.in_view = [rig](const Eigen::Vector3d& q) { return rig.in_view(q); };
  return m;
}

}  // namespace encircle::nbv
