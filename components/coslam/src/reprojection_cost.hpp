#pragma once
// Private: the pinhole reprojection cost of the bundle adjustment with analytic Jacobians.
// Included by bundle_adjustment.cpp and by the Jacobian tests (not a public header: it pulls
// in Ceres).
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "encircle/coslam/bundle_adjustment.hpp"
#include "encircle/coslam/geometry.hpp"

namespace encircle::coslam::detail {

/// Whitened reprojection residual r = (π(exp(ω)·X + t) − uv) / σ.
/// Parameter blocks: pose (ω rad, t) of T_camera_world [6], point X in world [3].
/// Jacobians (J_π: ∂π/∂p_c, J_r: SO(3) right Jacobian):
///   ∂r/∂ω = J_π · (−R·[X]×·J_r(ω)) / σ,   ∂r/∂t = J_π / σ,   ∂r/∂X = J_π · R / σ.
class ReprojectionCost final : public ceres::SizedCostFunction<2, 6, 3> {
 public:
  /// `K` (the ideal model of the observation) must outlive the cost (the BaProblem owns it).
  ReprojectionCost(const geometry::CameraModel& K, const Eigen::Vector2d& uv_px, double sigma_px)
      : K_(&K), uv_(uv_px), inv_sigma_(1.0 / sigma_px) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Vector3d> w(parameters[0]);
    const Eigen::Map<const Eigen::Vector3d> t(parameters[0] + 3);
    const Eigen::Map<const Eigen::Vector3d> X(parameters[1]);
    const Eigen::Matrix3d R = so3_exp(w);
    const Eigen::Vector3d p_c = R * X + t;
    if (!(p_c.z() > 1e-9)) return false;  // behind the camera: Ceres rejects the step
    const Eigen::Vector2d uv = K_->project_ideal(p_c);
    residuals[0] = (uv.x() - uv_.x()) * inv_sigma_;
    residuals[1] = (uv.y() - uv_.y()) * inv_sigma_;
    if (jacobians == nullptr) return true;
    const Eigen::Matrix<double, 2, 3> Jp = projection_jacobian(*K_, p_c) * inv_sigma_;
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> J(jacobians[0]);
      J.leftCols<3>() = Jp * (-R * skew(X) * so3_right_jacobian(w));
      J.rightCols<3>() = Jp;
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[1]);
      J = Jp * R;
    }
    return true;
  }

 private:
  const geometry::CameraModel* K_;
  Eigen::Vector2d uv_;
  double inv_sigma_;
};

}  // namespace encircle::coslam::detail
