// One pair's observations to targets in world (pair_targets.hpp).
#include "encircle/stereo_target/pair_targets.hpp"

#include <cmath>

#include "encircle/core/check.hpp"

namespace encircle::stereo_target {

void TriangulationOptions::validate(const std::string& scope) const {
  OptionChecker c(scope);
  c.nested([&] { covariance.validate(scope + ".covariance"); });
  c.ge("min_disparity_px", min_disparity_px, 0.0);
  c.ge("row_tolerance_px", row_tolerance_px, 0.0);
  c.throw_if_any();
}

namespace {

// Seed 001 §10's covariance: J (σ² I) Jᵀ with σ² = 1/12 px² (uniform rounding), rig frame.
Eigen::Matrix3d seed_quantization_covariance(const Eigen::Vector3d& q, double f, double b) {
  const Eigen::Matrix3d J = stereo::triangulation_jacobian(q, f, b);
  return (1.0 / 12.0) * J * J.transpose();
}

}  // namespace

PairTargets triangulate_pair(std::span<const PairObservation> observations, double f_px,
                             double cx_px, double cy_px, double baseline_m,
                             double quantization_sigma_px, const TriangulationOptions& options,
                             const Eigen::Isometry3d& T_world_rig,
                             const stereo::PoseCovariance& pose_rig) {
  PairTargets out;
  const auto reject = [&](const PairObservation& o, const std::string& reason) {
    out.rejected.push_back(o.id + ": " + reason);
    ++out.rejected_by_reason[reason];
  };
  stereo::CovarianceModel model = options.covariance;
  const bool source_ok = std::isfinite(quantization_sigma_px) && quantization_sigma_px >= 0.0 &&
                         std::isfinite(cx_px) && std::isfinite(cy_px);
  model.quantization_sigma_px = source_ok ? quantization_sigma_px : 0.0;
  for (const auto& o : observations) {
    if (!source_ok) {
      reject(o, stereo::to_string(stereo::StereoError::kNonFinite));
      continue;
    }
    if (!o.left_px.allFinite() || !o.right_px.allFinite() || !std::isfinite(o.detection_sigma_px) ||
        o.detection_sigma_px < 0.0 || !std::isfinite(o.detection_correlation) ||
        std::abs(o.detection_correlation) > 1.0) {
      reject(o, stereo::to_string(stereo::StereoError::kNonFinite));
      continue;
    }
    if (std::abs(o.left_px.y() - o.right_px.y()) > options.row_tolerance_px) {
      reject(o, "row_mismatch");
      continue;
    }
    const stereo::StereoPixels px{o.left_px.x() - cx_px, o.right_px.x() - cx_px,
                                  0.5 * (o.left_px.y() + o.right_px.y()) - cy_px};
    stereo::DetectionNoise det;
    det.sigma_px = o.detection_sigma_px;
    det.left_right_correlation = o.detection_correlation;
    const auto r = stereo::triangulate_in_world(px, f_px, baseline_m, model, det, pose_rig,
                                                T_world_rig, options.min_disparity_px);
    if (!r) {
      reject(o, stereo::to_string(r.error));
      continue;
    }
    PairTarget t;
    t.id = o.id;
    t.kind = o.kind;
    t.target = r.value;
    const Eigen::Matrix3d R = T_world_rig.linear();
    t.quantization_world_m2 =
        R * seed_quantization_covariance(r.value.p_rig_m, f_px, baseline_m) * R.transpose();
    t.disparity_px = px.disparity_px();
    t.observation = &o;
    out.targets.push_back(std::move(t));
  }
  return out;
}

}  // namespace encircle::stereo_target
