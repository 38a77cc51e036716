#include "encircle/nbv/stereo_rig.hpp"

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
