// Cost of one NBV iteration (seed 001 §10): the fusion of one triangulation per target into its
// information-form filter, then one next_best_view step (∂U/∂ξ over every target, stage 2's
// projection onto walls, ranges and the field of view, backtracking) on the stereo core's full
// covariance model. Baseline: issue 11's budget of 1 ms for 3 targets.
#include <benchmark/benchmark.h>

#include <vector>

#include "encircle/nbv/fusion.hpp"
#include "encircle/nbv/nbv.hpp"
#include "encircle/nbv/stereo_rig.hpp"
#include "encircle/stereo/covariance.hpp"

namespace nbv = encircle::nbv;
namespace stereo = encircle::stereo;

namespace {

/// range(0): targets; range(1): 1 = calibration σ's as in sim-stereo-nbv-create.yaml (the views
/// carry L, the filters the consider correlation C, and the step's gradient is the Schmidt
/// update's, by central differences: nbv.hpp), 0 = none (the analytic gradient).
void BM_NbvIteration(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool calibrated = state.range(1) != 0;
  nbv::StereoRig rig;  // 640x480, f = 700 px, b = 0.20 m
  rig.covariance.pose_position_sigma_m = 0.002;
  rig.covariance.pose_orientation_sigma_rad = 0.002;
  if (calibrated) {
    rig.covariance.calibration.focal_sigma_px = 0.3;
    rig.covariance.calibration.principal_point_sigma_px = 0.3;
    rig.covariance.calibration.baseline_sigma_m = 1e-4;
  }
  rig.detection[0] = stereo::DetectionNoise{0.3, 0.02, 0.04, 0.3};
  const nbv::RigModel model = nbv::stereo_rig_model(rig);
  nbv::NbvOptions o;
  o.mobility = nbv::Mobility::kPlanar;
  const Eigen::Isometry3d T = nbv::level_rig_pose({0.0, 0.0, 0.5}, 0.0);
  const std::vector<Eigen::Vector3d> truth{{2.5, 0.3, 0.5}, {2.8, -0.3, 0.6}, {2.3, 0.0, 0.4}};
  std::vector<nbv::TargetFilter> filters(static_cast<std::size_t>(n));
  std::vector<Eigen::Matrix3d> views;
  std::vector<nbv::ConsiderSensitivity> sensitivities;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d q = T.inverse() * truth[static_cast<std::size_t>(i)];
    const auto c = stereo::relative_covariance(q, rig.f_px, rig.baseline_m, rig.covariance,
                                               rig.detection[0], rig.pose_covariance());
    views.push_back(T.linear() * c.value.total * T.linear().transpose());
    sensitivities.push_back(T.linear() * stereo::calibration_sensitivity(q, rig.f_px,
                                                                         rig.baseline_m,
                                                                         rig.covariance.calibration)
                                             .value);
  }
  // Each target has three views fused before the iteration (a fresh copy every iteration, so
  // the covariance the planner sees stays that of the fourth view).
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    for (int v = 0; v < 3; ++v)
      filters[ui].update(truth[ui], views[ui], encircle::Time::from_ns(v), sensitivities[ui]);
  }
  const std::vector<nbv::TargetFilter> prior = filters;
  nbv::NbvStep last;
  for (auto _ : state) {
    filters = prior;
    std::vector<nbv::PlannedTarget> planned;
    for (int i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      filters[ui].update(truth[ui], views[ui], encircle::Time::from_ns(10), sensitivities[ui]);
      planned.push_back(
          {"t", truth[ui], filters[ui].covariance(), 0, filters[ui].calibration_correlation()});
    }
    last = nbv::next_best_view(planned, T, model, o);
    benchmark::DoNotOptimize(last.objective_after_m2);
  }
  state.counters["budget_ms"] = 1.0;
  state.counters["step_fraction"] = last.step_fraction;  // > 0: the step moved (not a no-op)
}
BENCHMARK(BM_NbvIteration)
    ->Args({1, 0})
    ->Args({3, 0})
    ->Args({1, 1})
    ->Args({3, 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
