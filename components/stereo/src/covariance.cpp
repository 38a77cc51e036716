// The full covariance model of a stereo triangulation and its derivatives (covariance.hpp).
#include "encircle/stereo/covariance.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>

#include "encircle/core/check.hpp"

namespace encircle::stereo {

const char* to_string(TargetKind k) {
  switch (k) {
    case TargetKind::kBall:
      return "ball";
    case TargetKind::kMarker:
      return "marker";
  }
  return "unknown";
}

void DetectionNoise::validate(const std::string& scope) const {
  OptionChecker c(scope);
  c.finite("sigma_px", sigma_px).ge("sigma_px", sigma_px, 0.0);
  c.finite("size_fraction", size_fraction).ge("size_fraction", size_fraction, 0.0);
  c.finite("size_m", size_m).ge("size_m", size_m, 0.0);
  c.in("left_right_correlation", left_right_correlation, -1.0, 1.0);
  c.throw_if_any();
}

void CalibrationUncertainty::validate(const std::string& scope) const {
  OptionChecker c(scope);
  c.finite("baseline_sigma_m", baseline_sigma_m).ge("baseline_sigma_m", baseline_sigma_m, 0.0);
  c.finite("focal_sigma_px", focal_sigma_px).ge("focal_sigma_px", focal_sigma_px, 0.0);
  c.finite("disparity_offset_sigma_px", disparity_offset_sigma_px)
      .ge("disparity_offset_sigma_px", disparity_offset_sigma_px, 0.0);
  c.finite("row_alignment_sigma_px", row_alignment_sigma_px)
      .ge("row_alignment_sigma_px", row_alignment_sigma_px, 0.0);
  c.finite("principal_point_sigma_px", principal_point_sigma_px)
      .ge("principal_point_sigma_px", principal_point_sigma_px, 0.0);
  c.throw_if_any();
}

PoseCovariance isotropic_pose_covariance(double position_sigma_m, double orientation_sigma_rad) {
  PoseCovariance p = PoseCovariance::Zero();
  p.topLeftCorner<3, 3>().diagonal().setConstant(position_sigma_m * position_sigma_m);
  p.bottomRightCorner<3, 3>().diagonal().setConstant(orientation_sigma_rad * orientation_sigma_rad);
  return p;
}

PoseCovariance CovarianceModel::pose_covariance() const {
  return isotropic_pose_covariance(pose_position_sigma_m, pose_orientation_sigma_rad);
}

void CovarianceModel::validate(const std::string& scope) const {
  OptionChecker c(scope);
  c.finite("quantization_sigma_px", quantization_sigma_px)
      .ge("quantization_sigma_px", quantization_sigma_px, 0.0);
  c.finite("pose_position_sigma_m", pose_position_sigma_m)
      .ge("pose_position_sigma_m", pose_position_sigma_m, 0.0);
  c.finite("pose_orientation_sigma_rad", pose_orientation_sigma_rad)
      .ge("pose_orientation_sigma_rad", pose_orientation_sigma_rad, 0.0);
  c.nested([&] { calibration.validate(scope + ".calibration"); });
  c.throw_if_any();
}

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return s;
}

Eigen::Matrix3d symmetric(const Eigen::Matrix3d& m) {
  return 0.5 * (m + m.transpose());
}

PoseCovariance symmetric6(const PoseCovariance& p) {
  return 0.5 * (p + p.transpose());
}

bool finite_parameters(const CovarianceModel& m, const DetectionNoise& d) {
  const auto& c = m.calibration;
  for (double v : {m.quantization_sigma_px, m.pose_position_sigma_m, m.pose_orientation_sigma_rad,
                   c.baseline_sigma_m, c.focal_sigma_px, c.disparity_offset_sigma_px,
                   c.row_alignment_sigma_px, c.principal_point_sigma_px, d.sigma_px,
                   d.size_fraction, d.size_m, d.left_right_correlation}) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

StereoError check_inputs(const Eigen::Vector3d& q, double f_px, double b,
                         const CovarianceModel& model, const DetectionNoise& detection,
                         const PoseCovariance& pose_rig) {
  if (!std::isfinite(f_px) || !std::isfinite(b) || !(f_px > 0.0) || !(b > 0.0)) {
    return StereoError::kBadIntrinsics;
  }
  if (!q.allFinite() || !pose_rig.allFinite() || !finite_parameters(model, detection)) {
    return StereoError::kNonFinite;
  }
  if (!(q.z() > kMinDepthM)) return StereoError::kBehindCamera;
  return StereoError::kNone;
}

// Shape of the detection covariance over (x_L, x_R, y), per unit σ_d² (covariance.hpp).
Eigen::Matrix3d detection_shape(double rho) {
  Eigen::Matrix3d s;
  s << 1.0, rho, 0.0,  //
      rho, 1.0, 0.0,   //
      0.0, 0.0, 0.5 * (1.0 + rho);
  return s;
}

// ∂q/∂(b, f, δd, cx, cy) (covariance.hpp).
Eigen::Matrix<double, 3, 5> calibration_jacobian(const Eigen::Vector3d& q, double f, double b) {
  const double z = q.z();
  Eigen::Matrix<double, 3, 5> jc;
  jc.col(0) = q / b;
  jc.col(1) = Eigen::Vector3d(0.0, 0.0, z / f);
  jc.col(2) = -q * z / (b * f);
  jc.col(3) = Eigen::Vector3d(-z / f, 0.0, 0.0);
  jc.col(4) = Eigen::Vector3d(0.0, -z / f, 0.0);
  return jc;
}

// ∂J_c/∂q_k.
std::array<Eigen::Matrix<double, 3, 5>, 3> calibration_jacobian_derivatives(
    const Eigen::Vector3d& q, double f, double b) {
  std::array<Eigen::Matrix<double, 3, 5>, 3> d;
  const double z = q.z();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    d[k].setZero();
    d[k].col(0) = e / b;
    d[k].col(2) = -e * z / (b * f);
  }
  d[2].col(1) = Eigen::Vector3d(0.0, 0.0, 1.0 / f);
  d[2].col(2) = -(q + z * Eigen::Vector3d::UnitZ()) / (b * f);
  d[2].col(3) = Eigen::Vector3d(-1.0 / f, 0.0, 0.0);
  d[2].col(4) = Eigen::Vector3d(0.0, -1.0 / f, 0.0);
  return d;
}

Eigen::Matrix<double, 5, 5> calibration_covariance(const CalibrationUncertainty& c) {
  Eigen::Matrix<double, 5, 1> s;
  s << c.baseline_sigma_m, c.focal_sigma_px, c.disparity_offset_sigma_px,
      c.principal_point_sigma_px, c.principal_point_sigma_px;
  return s.cwiseAbs2().asDiagonal();
}

Eigen::Matrix<double, 3, 6> pose_jacobian(const Eigen::Vector3d& q) {
  Eigen::Matrix<double, 3, 6> g;
  g.leftCols<3>().setIdentity();
  g.rightCols<3>() = -skew(q);
  return g;
}

// The pixel covariance S over (x_L, x_R, y) parts.
struct PixelCovariance {
  Eigen::Matrix3d quantization;
  Eigen::Matrix3d detection;
  Eigen::Matrix3d row_alignment;
};

PixelCovariance pixel_covariance(double z, double f, const CovarianceModel& model,
                                 const DetectionNoise& detection) {
  PixelCovariance s;
  const double sq = model.quantization_sigma_px;
  s.quantization = sq * sq * Eigen::Matrix3d::Identity();
  s.detection = detection.variance_px2(z, f) * detection_shape(detection.left_right_correlation);
  const double sr = model.calibration.row_alignment_sigma_px;
  s.row_alignment = Eigen::Matrix3d::Zero();
  s.row_alignment(2, 2) = 0.25 * sr * sr;
  return s;
}

CovarianceTerms compute_terms(const Eigen::Vector3d& q, double f, double b,
                              const CovarianceModel& model, const DetectionNoise& detection,
                              const PoseCovariance& pose_rig) {
  const Eigen::Matrix3d j = triangulation_jacobian(q, f, b);
  const PixelCovariance s = pixel_covariance(q.z(), f, model, detection);
  const auto jc = calibration_jacobian(q, f, b);
  const auto g = pose_jacobian(q);
  CovarianceTerms t;
  t.quantization = symmetric(j * s.quantization * j.transpose());
  t.detection = symmetric(j * s.detection * j.transpose());
  t.calibration = symmetric(j * s.row_alignment * j.transpose() +
                            jc * calibration_covariance(model.calibration) * jc.transpose());
  t.pose = symmetric(g * symmetric6(pose_rig) * g.transpose());
  t.total = t.quantization + t.detection + t.calibration + t.pose;
  return t;
}

}  // namespace

StereoError check_covariance(const Eigen::Matrix3d& covariance) {
  if (!covariance.allFinite()) return StereoError::kNonFinite;
  const double scale = covariance.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return StereoError::kSingularCovariance;
  if ((covariance - covariance.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    return StereoError::kSingularCovariance;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance, Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) return StereoError::kSingularCovariance;
  const Eigen::Vector3d l = eig.eigenvalues();  // ascending
  if (!(l(0) > 0.0) || !(l(0) >= kMinEigenRatio * l(2))) return StereoError::kSingularCovariance;
  return StereoError::kNone;
}

PoseCovariance rig_pose_covariance_from_world(const PoseCovariance& world_body,
                                              const Eigen::Isometry3d& T_world_rig,
                                              const Eigen::Vector3d& body_origin_world_m) {
  const Eigen::Matrix3d rt = T_world_rig.linear().transpose();
  const Eigen::Vector3d a = rt * (T_world_rig.translation() - body_origin_world_m);
  Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Zero();
  m.topLeftCorner<3, 3>() = rt;
  m.topRightCorner<3, 3>() = -skew(a) * rt;
  m.bottomRightCorner<3, 3>() = rt;
  const PoseCovariance p = m * world_body * m.transpose();
  return 0.5 * (p + p.transpose());
}

StereoResult<CovarianceTerms> relative_covariance(const Eigen::Vector3d& q_rig_m, double f_px,
                                                  double baseline_m, const CovarianceModel& model,
                                                  const DetectionNoise& detection,
                                                  const PoseCovariance& pose_rig) {
  if (const auto e = check_inputs(q_rig_m, f_px, baseline_m, model, detection, pose_rig);
      e != StereoError::kNone) {
    return {{}, e};
  }
  CovarianceTerms t = compute_terms(q_rig_m, f_px, baseline_m, model, detection, pose_rig);
  if (const auto e = check_covariance(t.total); e != StereoError::kNone) return {{}, e};
  return {t, StereoError::kNone};
}

StereoResult<CalibrationSensitivity> calibration_sensitivity(const Eigen::Vector3d& q, double f,
                                                             double b,
                                                             const CalibrationUncertainty& c) {
  if (!std::isfinite(f) || !std::isfinite(b) || !(f > 0.0) || !(b > 0.0)) {
    return {{}, StereoError::kBadIntrinsics};
  }
  const double sigmas[] = {c.baseline_sigma_m,          c.focal_sigma_px,
                           c.disparity_offset_sigma_px, c.principal_point_sigma_px,
                           c.principal_point_sigma_px,  c.row_alignment_sigma_px};
  for (double v : sigmas) {
    if (!std::isfinite(v)) return {{}, StereoError::kNonFinite};
  }
  if (!q.allFinite()) return {{}, StereoError::kNonFinite};
  if (!(q.z() > kMinDepthM)) return {{}, StereoError::kBehindCamera};
  CalibrationSensitivity l;
  l.leftCols<5>() = calibration_jacobian(q, f, b);
  l.col(5) = 0.5 * triangulation_jacobian(q, f, b).col(2);
  for (int k = 0; k < kCalibrationParameters; ++k) l.col(k) *= sigmas[k];
  return {l, StereoError::kNone};
}

StereoResult<CovarianceDerivatives> relative_covariance_derivatives(
    const Eigen::Vector3d& q, double f, double b, const CovarianceModel& model,
    const DetectionNoise& detection, const PoseCovariance& pose_rig) {
  if (const auto e = check_inputs(q, f, b, model, detection, pose_rig); e != StereoError::kNone) {
    return {{}, e};
  }
  const CovarianceTerms t = compute_terms(q, f, b, model, detection, pose_rig);
  if (const auto e = check_covariance(t.total); e != StereoError::kNone) return {{}, e};

  const Eigen::Matrix3d j = triangulation_jacobian(q, f, b);
  const auto dj = triangulation_jacobian_derivatives(q, f, b);
  const PixelCovariance s = pixel_covariance(q.z(), f, model, detection);
  const Eigen::Matrix3d s_all = s.quantization + s.detection + s.row_alignment;
  // Only the detection part of S depends on q, through z (the apparent size).
  const Eigen::Matrix3d ds_dz = detection.variance_derivative_px2_per_m(q.z(), f) *
                                detection_shape(detection.left_right_correlation);
  const auto jc = calibration_jacobian(q, f, b);
  const auto djc = calibration_jacobian_derivatives(q, f, b);
  const auto c = calibration_covariance(model.calibration);
  const auto g = pose_jacobian(q);
  const PoseCovariance p = symmetric6(pose_rig);

  CovarianceDerivatives out;
  out.covariance = t.total;
  for (int k = 0; k < 3; ++k) {
    Eigen::Matrix3d d = dj[k] * s_all * j.transpose();
    d += d.transpose().eval();
    if (k == 2) d += j * ds_dz * j.transpose();
    Eigen::Matrix3d dc = djc[k] * c * jc.transpose();
    dc += dc.transpose().eval();
    Eigen::Matrix<double, 3, 6> dg = Eigen::Matrix<double, 3, 6>::Zero();
    dg.rightCols<3>() = -skew(Eigen::Vector3d::Unit(k));
    Eigen::Matrix3d dp = dg * p * g.transpose();
    dp += dp.transpose().eval();
    out.d_covariance_dq[static_cast<std::size_t>(k)] = symmetric(d + dc + dp);
  }
  return {out, StereoError::kNone};
}

StereoResult<TriangulatedTarget> triangulate_in_world(
    const StereoPixels& px, double f_px, double baseline_m, const CovarianceModel& model,
    const DetectionNoise& detection, const PoseCovariance& pose_rig,
    const Eigen::Isometry3d& T_world_rig, double min_disparity_px) {
  const auto q = triangulate(px, f_px, baseline_m, min_disparity_px);
  if (!q) return {{}, q.error};
  const Eigen::Matrix3d r = T_world_rig.linear();
  if (!T_world_rig.matrix().allFinite() ||
      !((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6) ||
      !(r.determinant() > 0.0)) {
    return {{}, StereoError::kBadPose};
  }
  const auto terms = relative_covariance(q.value, f_px, baseline_m, model, detection, pose_rig);
  if (!terms) return {{}, terms.error};
  TriangulatedTarget t;
  t.p_rig_m = q.value;
  t.covariance_rig_m2 = terms.value.total;
  t.terms = terms.value;
  // Seed 001 §9: r_global = R_cameras · r_relative + r_cameras.
  t.p_world_m = T_world_rig * q.value;
  t.covariance_world_m2 = symmetric(r * t.covariance_rig_m2 * r.transpose());
  if (const auto e = check_covariance(t.covariance_world_m2); e != StereoError::kNone) {
    return {{}, e};
  }
  return {t, StereoError::kNone};
}

}  // namespace encircle::stereo
