// The NBV objective with the calibration error common to every view (nbv.hpp, "With the
// calibration error common to all views"): on the stereo core's model with calibration σ's, the
// fused covariance the planner predicts for a view is the one TargetFilter's consider update
// computes when that view is fused; its gradient matches central differences of the objective;
// and a prior built from views along one ray makes a view along the same ray worth less than the
// information sum claims, while a view from the side keeps (nearly) its worth — the objective
// sees what moving sideways buys.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "encircle/core/angles.hpp"
#include "encircle/nbv/fusion.hpp"
#include "encircle/nbv/nbv.hpp"
#include "encircle/nbv/stereo_rig.hpp"
#include "encircle/stereo/covariance.hpp"

using namespace encircle;
using namespace encircle::nbv;

namespace {

/// The realistic run's rig (640×480, f = 700 px, b = 0.20 m) with its calibration σ's (f and c
/// 0.3 px, b 0.1 mm) and ball detection noise 0.1 px.
StereoRig calibrated_rig() {
  StereoRig rig;
  rig.covariance.quantization_sigma_px = 0.0;
  rig.covariance.pose_position_sigma_m = 0.001;
  rig.covariance.pose_orientation_sigma_rad = 0.05 * kPi / 180.0;
  rig.covariance.calibration.focal_sigma_px = 0.3;
  rig.covariance.calibration.principal_point_sigma_px = 0.3;
  rig.covariance.calibration.baseline_sigma_m = 1e-4;
  rig.detection[0] = stereo::DetectionNoise{0.10, 0.0, 0.04, 0.1};
  return rig;
}

/// A target whose filter fused `views` views taken from T (the model's covariance and
/// sensitivity, consider fusion): its PlannedTarget with the filter's P and C.
PlannedTarget after_views(const RigModel& model, const Eigen::Vector3d& x,
                          const std::vector<Eigen::Isometry3d>& views, TargetFilter& f) {
  PlannedTarget t{"t", x, Eigen::Matrix3d::Identity(), 0};
  std::int64_t ns = 0;
  for (const auto& T : views) {
    const Eigen::Matrix3d R = T.linear();
    const auto v = model.covariance(t, R.transpose() * (x - T.translation()));
    EXPECT_TRUE(v.has_value());
    f.update(x, R * v->sigma * R.transpose(), Time::from_ns(ns += 1000), R * v->calibration);
  }
  t.P_world = f.covariance();
  t.calibration_correlation_world = f.calibration_correlation();
  return t;
}

const Eigen::Vector3d kTarget(3.0, 0.2, 0.5);

}  // namespace

// The model's view carries L, and Σ includes L Lᵀ (the calibration term of the stereo model).
TEST(NbvConsider, TheModelsViewCarriesItsCalibrationSensitivity) {
  const StereoRig rig = calibrated_rig();
  const RigModel model = stereo_rig_model(rig);
  const Eigen::Vector3d q(0.2, -0.05, 3.0);
  const auto v = model.covariance(PlannedTarget{}, q);
  ASSERT_TRUE(v.has_value());
  ASSERT_FALSE(v->calibration.isZero());
  const auto terms = stereo::relative_covariance(q, rig.f_px, rig.baseline_m, rig.covariance,
                                                 rig.detection.at(0), rig.pose_covariance());
  ASSERT_TRUE(terms.ok());
  EXPECT_LT((v->calibration * v->calibration.transpose() - terms.value.calibration).norm(),
            1e-9 * terms.value.calibration.norm());
  StereoRig plain = calibrated_rig();
  plain.covariance.calibration = {};
  const auto w = stereo_rig_model(plain).covariance(PlannedTarget{}, q);
  ASSERT_TRUE(w.has_value());
  EXPECT_TRUE(w->calibration.isZero());
}

// What the planner predicts is what the filter does: the trace after fusing a view from T equals
// fused_trace(T) computed before, for views along the earlier ray and from the side.
TEST(NbvConsider, PredictedFusedTraceIsTheFiltersUpdate) {
  const RigModel model = stereo_rig_model(calibrated_rig());
  const std::vector<Eigen::Isometry3d> earlier{level_rig_pose({0.0, 0.0, 0.5}, 0.0),
                                               level_rig_pose({0.3, 0.0, 0.5}, 0.0)};
  for (const auto& next :
       {level_rig_pose({0.6, 0.05, 0.5}, 0.0), level_rig_pose({1.2, 1.5, 0.5}, -0.6)}) {
    TargetFilter f;
    const PlannedTarget t = after_views(model, kTarget, earlier, f);
    const auto predicted = fused_trace(t, next, model);
    ASSERT_TRUE(predicted.has_value());
    const Eigen::Matrix3d R = next.linear();
    const auto v = model.covariance(t, R.transpose() * (kTarget - next.translation()));
    ASSERT_EQ(
        f.update(kTarget, R * v->sigma * R.transpose(), Time::from_ns(1000000), R * v->calibration),
        UpdateResult::kFused);
    EXPECT_NEAR(*predicted, f.covariance().trace(), 1e-9 * *predicted);
  }
}

// ∂U/∂t and ∂U/∂φ of the consider objective against central differences of U over the relative
// motion (3 targets, one without calibration correlation: both code paths in one sum).
TEST(NbvConsider, GradientMatchesNumericDifferentiation) {
  const RigModel model = stereo_rig_model(calibrated_rig());
  const Eigen::Isometry3d T0 = level_rig_pose({0.0, 0.0, 0.5}, 0.05);
  std::vector<PlannedTarget> targets;
  std::vector<TargetFilter> filters(3);
  const std::vector<Eigen::Vector3d> xs{{3.0, 0.3, 0.5}, {3.3, -0.3, 0.7}, {2.8, 0.0, 0.3}};
  for (std::size_t i = 0; i < xs.size(); ++i) {
    targets.push_back(
        after_views(model, xs[i], {T0, level_rig_pose({0.2, 0.1, 0.5}, 0.0)}, filters[i]));
  }
  const Eigen::Isometry3d T = level_rig_pose({0.5, 0.1, 0.5}, 0.02);
  const auto g = objective_gradient(targets, T, model);
  ASSERT_TRUE(g.has_value());
  const auto at = [&](const Eigen::Vector3d& t, double phi) {
    Eigen::Isometry3d out = T;
    out.translation() = T.translation() + T.linear() * t;
    out.linear() =
        T.linear() * Eigen::AngleAxisd(phi, Eigen::Vector3d(0, -1, 0)).toRotationMatrix();
    return *objective(targets, out, model);
  };
  EXPECT_NEAR(g->value_m2, at(Eigen::Vector3d::Zero(), 0.0), 1e-15);
  const double h = 1e-4;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(k);
    const double numeric = (at(d, 0.0) - at(-d, 0.0)) / (2 * h);
    EXPECT_NEAR(g->d_translation(k), numeric, 1e-3 * g->d_translation.norm()) << "axis " << k;
  }
  const double numeric_yaw =
      (at(Eigen::Vector3d::Zero(), h) - at(Eigen::Vector3d::Zero(), -h)) / (2 * h);
  EXPECT_NEAR(g->d_yaw, numeric_yaw, 1e-3 * std::abs(numeric_yaw) + 1e-12);
}

// Five views along one ray: the next view along it lowers the trace by far less than the
// information sum (C = 0) claims — its calibration error is the one already in the estimate —
// while a view from 60° to the side keeps most of its worth. So the consider objective ranks the
// side view above the same-ray view by a wider margin than the independent one does.
TEST(NbvConsider, ViewsAlongTheSameRayAreWorthLessThanFromTheSide) {
  const RigModel model = stereo_rig_model(calibrated_rig());
  std::vector<Eigen::Isometry3d> ray;
  for (int i = 0; i < 5; ++i) ray.push_back(level_rig_pose({0.1 * i, 0.02 * i, 0.5}, 0.07));
  TargetFilter f;
  const PlannedTarget consider = after_views(model, kTarget, ray, f);
  PlannedTarget independent = consider;
  independent.calibration_correlation_world.setZero();
  const double prior = consider.P_world.trace();
  const Eigen::Isometry3d same = level_rig_pose({0.6, 0.12, 0.5}, 0.07);
  // 60° around the target, at the same range.
  const Eigen::Vector3d from_target = same.translation() - kTarget;
  const Eigen::Vector3d side_c =
      kTarget + Eigen::AngleAxisd(kPi / 3, Eigen::Vector3d::UnitZ()) * from_target;
  const Eigen::Isometry3d side =
      level_rig_pose(side_c, std::atan2(kTarget.y() - side_c.y(), kTarget.x() - side_c.x()));
  const double gain_same_c = prior - *fused_trace(consider, same, model);
  const double gain_same_i = prior - *fused_trace(independent, same, model);
  const double gain_side_c = prior - *fused_trace(consider, side, model);
  const double gain_side_i = prior - *fused_trace(independent, side, model);
  ASSERT_GT(gain_same_c, 0.0);
  EXPECT_LT(gain_same_c, 0.8 * gain_same_i);  // the same ray repeats the calibration error
  EXPECT_GT(gain_side_c / gain_same_c, 1.2 * gain_side_i / gain_same_i);
}
