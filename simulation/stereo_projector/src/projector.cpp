// Seed 001 §11's projected observations (projector.hpp).
#include "encircle/stereo_projector/projector.hpp"

#include <cmath>

#include "encircle/core/check.hpp"

namespace encircle::stereo_projector {

void ProjectorOptions::validate(const std::string& scope) const {
  OptionChecker c(scope);
  c.gt("f_px", f_px, 0.0).finite("f_px", f_px);
  c.finite("cx_px", cx_px).finite("cy_px", cy_px);
  c.gt("baseline_m", baseline_m, 0.0).finite("baseline_m", baseline_m);
  c.ge("width_px", width_px, 1).ge("height_px", height_px, 1);
  c.ge("detection_sigma_px", detection_sigma_px, 0.0)
      .finite("detection_sigma_px", detection_sigma_px);
  c.gt("min_depth_m", min_depth_m, 0.0);
  c.gt("max_depth_m", max_depth_m, bound(min_depth_m, "min_depth_m"));
  c.ge("min_disparity_px", min_disparity_px, 0.0);
  c.throw_if_any();
}

double ProjectorOptions::quantization_sigma_px() const {
  return round_to_pixel ? std::sqrt(1.0 / 12.0) : 0.0;
}

Projection project_targets(std::span<const TrueTarget> targets,
                           const Eigen::Isometry3d& T_world_rig, const ProjectorOptions& o,
                           std::mt19937_64& rng) {
  Projection out;
  const Eigen::Isometry3d T_rig_world = T_world_rig.inverse();
  std::normal_distribution<double> noise(0.0, 1.0);
  for (const auto& t : targets) {
    const Eigen::Vector3d q = T_rig_world * t.p_world_m;
    const auto px = stereo::project(q, o.f_px, o.baseline_m);  // seed 001 §9's inverse
    if (!px || q.z() < o.min_depth_m || q.z() > o.max_depth_m) {
      out.not_seen.push_back(t.id);
      continue;
    }
    double xl = px.value.x_left_px + o.cx_px, xr = px.value.x_right_px + o.cx_px,
           y = px.value.y_px + o.cy_px;
    if (o.detection_sigma_px > 0.0) {
      xl += o.detection_sigma_px * noise(rng);
      xr += o.detection_sigma_px * noise(rng);
      y += o.detection_sigma_px * noise(rng);
    }
    if (o.round_to_pixel) {
      xl = std::round(xl);
      xr = std::round(xr);
      y = std::round(y);
    }
    // In both images: pixel centres 0 .. size − 1, the pixel's extent ± 0.5.
    const auto inside = [&](double x) { return x >= -0.5 && x <= o.width_px - 0.5; };
    if (!inside(xl) || !inside(xr) || y < -0.5 || y > o.height_px - 0.5 ||
        xl - xr < o.min_disparity_px) {
      out.not_seen.push_back(t.id);
      continue;
    }
    out.seen.push_back({t.id, t.kind, Eigen::Vector2d(xl, y), Eigen::Vector2d(xr, y)});
  }
  return out;
}

}  // namespace encircle::stereo_projector
