#include "encircle/coslam/bundle_adjustment.hpp"

#include <ceres/iteration_callback.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <chrono>
#include <cmath>
#include <optional>

#include "encircle/core/check.hpp"
#include "reprojection_cost.hpp"

namespace encircle::coslam {

Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d W = skew(w);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * W + (1.0 / 6.0) * W * W;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

Vector6d pose_to_params(const Eigen::Isometry3d& T) {
  Vector6d p;
  p.head<3>() = so3_log(T.linear());
  p.tail<3>() = T.translation();
  return p;
}

Eigen::Isometry3d params_to_pose(const Vector6d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3_exp(p.head<3>());
  T.translation() = p.tail<3>();
  return T;
}

void BaProblem::validate() const {
  OptionChecker c("coslam.ba.problem");
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    c.require(cameras[i].T_camera_world.matrix().allFinite(), "cameras",
              "camera " + std::to_string(i) + " has a non-finite pose");
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    c.require(points[i].p_world.allFinite(), "points",
              "point " + std::to_string(i) + " is not finite");
  }
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const BaObservation& o = observations[i];
    const bool ok = o.camera >= 0 && o.camera < static_cast<int>(cameras.size()) && o.point >= 0 &&
                    o.point < static_cast<int>(points.size());
    c.require(ok, "observations",
              "observation " + std::to_string(i) + " refers to camera " + std::to_string(o.camera) +
                  " / point " + std::to_string(o.point) + " (have " +
                  std::to_string(cameras.size()) + " / " + std::to_string(points.size()) + ")");
    c.require(o.uv_px.allFinite(), "observations",
              "observation " + std::to_string(i) + " is not finite");
  }
  c.throw_if_any();
}

void BaOptions::validate() const {
  OptionChecker c("coslam.ba");
  c.gt("pixel_sigma_px", pixel_sigma_px, 0.0).finite("pixel_sigma_px", pixel_sigma_px);
  c.gt("loss_scale_sigma", loss_scale_sigma, 0.0).ge("max_iterations", max_iterations, 1);
  c.gt("max_solver_time_s", max_solver_time_s, 0.0).ge("num_threads", num_threads, 1);
  c.gt("outlier_chi2", outlier_chi2, 0.0)
      .ge("min_observations_per_point", min_observations_per_point, 1);
  c.throw_if_any();
}

namespace {
// Stops the solver at its next iteration once the flag is set (BaJob::cancel).
class CancelCallback final : public ceres::IterationCallback {
 public:
  explicit CancelCallback(const std::atomic<bool>& cancel) : cancel_(cancel) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return cancel_.load(std::memory_order_relaxed) ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>& cancel_;
};
}  // namespace

BaResult solve_bundle_adjustment(const BaProblem& problem, const BaOptions& options,
                                 const std::atomic<bool>* cancel) {
  options.validate();
  problem.validate();
  const auto t0 = std::chrono::steady_clock::now();
  BaResult res;
  const std::size_t nc = problem.cameras.size(), np = problem.points.size();
  std::vector<Vector6d> poses(nc);
  for (std::size_t i = 0; i < nc; ++i) poses[i] = pose_to_params(problem.cameras[i].T_camera_world);
  std::vector<Eigen::Vector3d> points(np);
  for (std::size_t i = 0; i < np; ++i) points[i] = problem.points[i].p_world;

  std::vector<int> obs_count(np, 0);
  for (const BaObservation& o : problem.observations)
    ++obs_count[static_cast<std::size_t>(o.point)];
  res.point_optimised.assign(np, 0);

  // The problem owns the costs and the loss; one loss object is shared by every residual
  // block (Ceres deletes a shared loss once).
  ceres::Problem::Options popts;
  popts.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  popts.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem cp(popts);
  ceres::LossFunction* loss = nullptr;
  if (options.loss == BaLoss::kHuber) loss = new ceres::HuberLoss(options.loss_scale_sigma);
  if (options.loss == BaLoss::kCauchy) loss = new ceres::CauchyLoss(options.loss_scale_sigma);

  std::vector<int> used_obs;
  used_obs.reserve(problem.observations.size());
  std::vector<std::uint8_t> camera_used(nc, 0);
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    const BaObservation& o = problem.observations[i];
    const auto pi = static_cast<std::size_t>(o.point), ci = static_cast<std::size_t>(o.camera);
    if (!problem.points[pi].fixed && obs_count[pi] < options.min_observations_per_point) continue;
    // A point behind its camera at the start would make the first evaluation fail.
    if (!((params_to_pose(poses[ci]) * points[pi]).z() > 1e-9)) continue;
    auto* cost =
        new detail::ReprojectionCost(problem.cameras[ci].camera, o.uv_px, options.pixel_sigma_px);
    cp.AddResidualBlock(cost, loss, poses[ci].data(), points[pi].data());
    used_obs.push_back(static_cast<int>(i));
    camera_used[ci] = 1;
    res.point_optimised[pi] = problem.points[pi].fixed ? 0 : 1;
  }
  res.T_camera_world.resize(nc);
  for (std::size_t i = 0; i < nc; ++i) res.T_camera_world[i] = problem.cameras[i].T_camera_world;
  res.p_world = points;
  res.outlier.assign(problem.observations.size(), 0);
  if (used_obs.empty()) {
    if (loss != nullptr) delete loss;  // never handed to the problem
    res.termination = "nothing to optimise";
    return res;
  }
  for (std::size_t i = 0; i < nc; ++i) {
    if (camera_used[i] && problem.cameras[i].fixed) cp.SetParameterBlockConstant(poses[i].data());
  }
  for (std::size_t i = 0; i < np; ++i) {
    if (problem.points[i].fixed && cp.HasParameterBlock(points[i].data()))
      cp.SetParameterBlockConstant(points[i].data());
  }
  ceres::Problem* solve_problem = &cp;

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  if (nc > 40 && ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    so.linear_solver_type = ceres::SPARSE_SCHUR;
  }
  so.max_num_iterations = options.max_iterations;
  so.max_solver_time_in_seconds = options.max_solver_time_s;
  so.num_threads = options.num_threads;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  std::optional<CancelCallback> cancel_callback;
  if (cancel != nullptr) {
    cancel_callback.emplace(*cancel);
    so.callbacks.push_back(&*cancel_callback);
  }
  ceres::Solver::Summary summary;
  ceres::Solve(so, solve_problem, &summary);

  res.usable = summary.IsSolutionUsable();
  res.initial_cost = summary.initial_cost;
  res.final_cost = summary.final_cost;
  res.iterations = static_cast<int>(summary.iterations.size());
  res.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
                    summary.message;
  if (!res.usable) {
    for (std::size_t i = 0; i < nc; ++i)
      poses[i] = pose_to_params(problem.cameras[i].T_camera_world);
    points.assign(res.p_world.begin(), res.p_world.end());
  }
  // Reprojection statistics before and after, and the outlier flags.
  double sum0 = 0.0, sum1 = 0.0;
  for (int oi : used_obs) {
    const BaObservation& o = problem.observations[static_cast<std::size_t>(oi)];
    const auto pi = static_cast<std::size_t>(o.point), ci = static_cast<std::size_t>(o.camera);
    const geometry::CameraModel& K = problem.cameras[ci].camera;
    const Eigen::Vector3d p0 = problem.cameras[ci].T_camera_world * problem.points[pi].p_world;
    sum0 += (K.project_ideal(p0) - o.uv_px).squaredNorm();
    const Eigen::Vector3d p1 = params_to_pose(poses[ci]) * points[pi];
    const double e2 = p1.z() > 1e-9 ? (K.project_ideal(p1) - o.uv_px).squaredNorm() : 1e12;
    sum1 += e2;
    if (e2 / (options.pixel_sigma_px * options.pixel_sigma_px) > options.outlier_chi2) {
      res.outlier[static_cast<std::size_t>(oi)] = 1;
      ++res.num_outliers;
    }
  }
  const double n2 = 2.0 * static_cast<double>(used_obs.size());
  res.initial_rms_px = std::sqrt(sum0 / n2);
  res.final_rms_px = std::sqrt(sum1 / n2);
  if (res.usable) {
    // Fixed cameras and points are returned bit for bit (the parameter round trip is not exact).
    for (std::size_t i = 0; i < nc; ++i) {
      if (!problem.cameras[i].fixed) res.T_camera_world[i] = params_to_pose(poses[i]);
    }
    for (std::size_t i = 0; i < np; ++i) {
      if (res.point_optimised[i]) res.p_world[i] = points[i];
    }
  }
  res.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace encircle::coslam
