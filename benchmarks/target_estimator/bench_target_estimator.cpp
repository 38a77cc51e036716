// Cost of seed 000 §III-A.3 per batch of dynamic points. Baseline: the SFU code's medoid (the data
// point with the smallest summed distance, SL_CoSLAM.cpp), O(n²), side by side with the geometric
// median (Weiszfeld / Vardi–Zhang) on the same batches. Budget: CoSLAM delivers ≈ 10 batches/s,
// so anything under a millisecond is negligible. Batches: n points on the target's visible side
// (0.86 m × 0.2 m, 2 cm noise) plus 20 % outliers within 5 m, as in the closed-loop test.
#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "encircle/target_estimator/geometric_median.hpp"
#include "encircle/target_estimator/target_estimator.hpp"

namespace te = encircle::target_estimator;

namespace {

std::vector<Eigen::Vector3d> batch(int n, unsigned seed, double x_m = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<Eigen::Vector3d> p;
  const int inliers = n * 4 / 5;
  for (int i = 0; i < inliers; ++i) {
    const double a = std::acos(-1.0) * u(rng);  // the half facing the cameras
    p.emplace_back(x_m + 0.2 * std::cos(a) + noise(rng), 0.2 * std::sin(a) + noise(rng), 0.86 * u(rng) + noise(rng));
  }
  for (int i = inliers; i < n; ++i) {
    const double r = 5.0 * std::sqrt(u(rng)), a = 2.0 * std::acos(-1.0) * u(rng);
    p.emplace_back(x_m + r * std::cos(a), r * std::sin(a), 2.0 * u(rng));
  }
  return p;
}

// Baseline: the SFU medoid.
Eigen::Vector3d medoid(const std::vector<Eigen::Vector3d>& p) {
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d out = p.front();
  for (const auto& a : p) {
    double s = 0.0;
    for (const auto& b : p) s += (a - b).norm();
    if (s < best) {
      best = s;
      out = a;
    }
  }
  return out;
}

void BM_Medoid_Baseline(benchmark::State& state) {
  const auto p = batch(static_cast<int>(state.range(0)), 1);
  for (auto _ : state) benchmark::DoNotOptimize(medoid(p));
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_Medoid_Baseline)->Arg(50)->Arg(200)->Arg(1000);

void BM_GeometricMedian(benchmark::State& state) {
  const auto p = batch(static_cast<int>(state.range(0)), 1);
  int iterations = 0;
  for (auto _ : state) {
    const auto r = te::geometric_median(p);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.median);
  }
  state.counters["weiszfeld_iterations"] = iterations;
}
BENCHMARK(BM_GeometricMedian)->Arg(50)->Arg(200)->Arg(1000);

// A whole update (non-finite filter, travel gate, median, scatter, quantile, filter, velocity fit)
// of a tracking estimator, target moving 6 mm per batch.
void BM_TargetEstimatorUpdate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<std::vector<Eigen::Vector3d>> batches;
  for (int i = 0; i < 64; ++i) batches.push_back(batch(n, 100 + i, 0.006 * i));
  te::TargetEstimator est;
  std::int64_t k = 0;
  for (auto _ : state) {
    const auto& b = batches[static_cast<std::size_t>(k % 64)];
    if (k % 64 == 0) est.reset();
    benchmark::DoNotOptimize(est.update(b, encircle::Time::from_ns(100'000'000 * (k + 1))).position_world_m);
    ++k;
  }
}
BENCHMARK(BM_TargetEstimatorUpdate)->Arg(50)->Arg(200)->Arg(1000);

}  // namespace

BENCHMARK_MAIN();
