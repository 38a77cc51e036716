// The closed loop of seed 001 §11 on the stereo core's model: "moving a virtual robot and
// obtaining virtual image coordinates by projecting the target positions into each camera" —
// each view projects the true targets into the rectified pair, rounds them to pixel centres (the
// quantization-only noise the seed's simulation has), triangulates them with the stereo core,
// fuses them per target (information form) and plans the next view by gradient descent on the
// fused trace; a holonomic camera goes exactly to it. The seed's claim: "triangulation errors
// dropping to sub-millimeter levels within 20 iterations". Asserted here for 1 and 3 targets,
// with every true target inside both images at every view and no view closer than the minimum
// range. Printed, not asserted: the fused / mean single-view error and the NEES — with rounding
// as the only noise they are not what a consistent filter gives (the rounding error of nearby
// views is correlated, and a camera that stops re-measures the same rounded pixels), see
// docs/results.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "encircle/nbv/fusion.hpp"
#include "encircle/nbv/nbv.hpp"
#include "encircle/nbv/planner.hpp"
#include "encircle/nbv/stereo_rig.hpp"
#include "encircle/stereo/covariance.hpp"
#include "encircle/stereo/triangulation.hpp"

using namespace encircle;
using namespace encircle::nbv;

namespace {

/// What one closed-loop run measured.
struct LoopResult {
  std::vector<double> worst_error_m;  ///< per view: the worst target's fused error
  int iterations_to_sub_mm = -1;      ///< first view after which every target stays < 1 mm
  double fused_over_mean_measurement_max = 0.0;  ///< views ≥ 2, worst target
  double nees_mean = 0.0;                        ///< fused, over every target and view
  double min_distance_m = 1e9;                   ///< rig centre to the nearest target
  bool all_in_view = true;
  int converged_views = 0;  ///< steps that kept the view
};

/// The rectified pixels of a world point seen from T, rounded to pixel centres (quantization).
stereo::StereoPixels rounded_view(const Eigen::Vector3d& p_world, const Eigen::Isometry3d& T,
                                  const StereoRig& rig) {
  const auto px = stereo::project(T.inverse() * p_world, rig.f_px, rig.baseline_m);
  EXPECT_TRUE(px.ok());
  const auto round_col = [&](double x) { return std::round(x + rig.cx_px) - rig.cx_px; };
  return {round_col(px.value.x_left_px), round_col(px.value.x_right_px),
          std::round(px.value.y_px + rig.cy_px) - rig.cy_px};
}

LoopResult run_loop(const std::vector<Eigen::Vector3d>& truth, Eigen::Isometry3d T, int views) {
  StereoRig rig;          // 640×480, f = 700 px, b = 0.20 m; quantization σ² = 1/12 px² only
  StereoRig image = rig;  // the true targets must be in both images (the plan keeps a margin)
  image.margin_px = 0.0;
  PlannerOptions o;
  o.nbv.mobility = Mobility::kHolonomic3D;
  o.nbv.step_m = 0.3;
  o.nbv.min_range_m = 0.6;
  o.max_iterations = views;
  o.finish_after_converged = views;  // run every view: the figures are per view
  Planner planner(o, stereo_rig_model(rig));
  std::vector<double> measurement_sum(truth.size(), 0.0);
  LoopResult r;
  double nees_sum = 0.0;
  int nees_n = 0;
  const stereo::PoseCovariance no_pose = stereo::PoseCovariance::Zero();
  for (int view = 1; view <= views; ++view) {
    std::vector<ViewedTarget> seen;
    std::vector<Eigen::Vector3d> measured;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const Eigen::Vector3d q = T.inverse() * truth[i];
      if (!image.in_view(q)) {
        r.all_in_view = false;
        ADD_FAILURE() << "view " << view << ": target " << i << " out of the images";
      }
      r.min_distance_m = std::min(r.min_distance_m, q.norm());
      const auto tri = stereo::triangulate_in_world(rounded_view(truth[i], T, rig), rig.f_px,
                                                    rig.baseline_m, rig.covariance, {}, no_pose, T);
      EXPECT_TRUE(tri.ok()) << stereo::to_string(tri.error);
      seen.push_back({"t" + std::to_string(i), static_cast<std::uint8_t>(stereo::TargetKind::kBall),
                      tri.value.p_world_m, tri.value.covariance_world_m2});
      measured.push_back(tri.value.p_world_m);
    }
    const auto it = planner.on_view(seen, T, Time::from_seconds(view));
    if (!it) {
      ADD_FAILURE() << "view " << view << " not taken";
      break;
    }
    double worst = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const auto& out = it->targets[i];
      EXPECT_TRUE(accepted(out.result)) << to_string(out.result) << " view " << view;
      const double err = (out.fused_world_m - truth[i]).norm();
      measurement_sum[i] += (measured[i] - truth[i]).norm();
      if (view >= 2) {
        r.fused_over_mean_measurement_max =
            std::max(r.fused_over_mean_measurement_max, err / (measurement_sum[i] / view));
      }
      nees_sum += nees(out.fused_world_m, out.fused_covariance_m2, truth[i]);
      ++nees_n;
      worst = std::max(worst, err);
    }
    r.worst_error_m.push_back(worst);
    if (it->finished) break;
    EXPECT_TRUE(it->step.has_value()) << it->detail;
    if (!it->step) break;
    r.converged_views += it->step->converged ? 1 : 0;
    T = it->step->next_view;  // the holonomic camera goes exactly there
  }
  r.nees_mean = nees_sum / nees_n;
  for (int v = static_cast<int>(r.worst_error_m.size()); v >= 1; --v) {
    if (r.worst_error_m[static_cast<std::size_t>(v - 1)] >= 1e-3) break;
    r.iterations_to_sub_mm = v;
  }
  return r;
}

void print(const char* name, const LoopResult& r) {
  std::printf("%s: worst fused error per view (mm):", name);
  for (double e : r.worst_error_m) std::printf(" %.3f", e * 1e3);
  std::printf(
      "\n  iterations_to_sub_mm %d, fused/mean measurement max %.3f, NEES mean %.2f, "
      "min distance %.3f m, views that kept the pose %d\n",
      r.iterations_to_sub_mm, r.fused_over_mean_measurement_max, r.nees_mean, r.min_distance_m,
      r.converged_views);
}

constexpr int kViews = 40;
constexpr int kSubMmWithin = 20;  // seed 001 §11

}  // namespace

// One target 3 m ahead, slightly off axis and above the rig.
TEST(NbvClosedLoop, OneTargetUnderAMillimetreWithin20Iterations) {
  const std::vector<Eigen::Vector3d> truth{{3.0, 0.2, 0.6}};
  const auto r = run_loop(truth, level_rig_pose({0.0, 0.0, 0.5}, 0.0), kViews);
  print("1 target", r);
  ASSERT_GT(r.iterations_to_sub_mm, 0) << "never stayed under 1 mm";
  EXPECT_LE(r.iterations_to_sub_mm, kSubMmWithin);
  EXPECT_GT(r.worst_error_m.front(), 5e-3);  // the first view, at 3 m, is centimetres off
  EXPECT_TRUE(r.all_in_view);
  EXPECT_GE(r.min_distance_m, 0.6 - 1e-6);
}

// Three targets spread over 0.7 m, all kept in view.
TEST(NbvClosedLoop, ThreeTargetsUnderAMillimetreWithin20Iterations) {
  const std::vector<Eigen::Vector3d> truth{{3.0, 0.3, 0.5}, {3.3, -0.3, 0.7}, {2.8, 0.0, 0.3}};
  const auto r = run_loop(truth, level_rig_pose({0.0, 0.0, 0.5}, 0.0), kViews);
  print("3 targets", r);
  ASSERT_GT(r.iterations_to_sub_mm, 0) << "never stayed under 1 mm";
  EXPECT_LE(r.iterations_to_sub_mm, kSubMmWithin);
  EXPECT_TRUE(r.all_in_view);
  EXPECT_GE(r.min_distance_m, 0.6 - 1e-6);
}

// Same loop, same start: the same numbers (no hidden state, no randomness).
TEST(NbvClosedLoop, Deterministic) {
  const std::vector<Eigen::Vector3d> truth{{3.0, 0.3, 0.5}, {3.3, -0.3, 0.7}};
  const auto a = run_loop(truth, level_rig_pose({0.0, 0.0, 0.5}, 0.0), 12);
  const auto b = run_loop(truth, level_rig_pose({0.0, 0.0, 0.5}, 0.0), 12);
  EXPECT_EQ(a.worst_error_m, b.worst_error_m);
}
