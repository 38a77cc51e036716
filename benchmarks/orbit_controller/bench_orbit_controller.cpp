// Cost of one OrbitController::step (seed 000 eqs. 1–4, Table I, both PIDs, diagnostics strings).
// Baseline: the 50 ms period of the 20 Hz control loop it runs in.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "encircle/orbit_controller/orbit_controller.hpp"

namespace oc = encircle::orbit_controller;

namespace {

void BM_OrbitControllerStep(benchmark::State& state) {
  const int neighbours = static_cast<int>(state.range(0));
  oc::OrbitController c;
  oc::OrbitInputs in;
  std::int64_t k = 0;
  for (auto _ : state) {
    const encircle::Time t = encircle::Time::from_ns(50'000'000 * (k + 1));
    in.own = oc::StampedPose2D{{0.01 * static_cast<double>(k % 100), -2.0, 0.0}, t};
    in.target = oc::TargetObservation{Eigen::Vector2d::Zero(), 0.86, oc::TargetTrack::kTracking, t};
    for (int i = 0; i < neighbours; ++i) {
      const double a = -1.0 - 0.3 * i;
      in.neighbours["r" + std::to_string(i + 2)] = oc::StampedPose2D{{2.0 * std::cos(a), 2.0 * std::sin(a), a + 1.57}, t};
    }
    benchmark::DoNotOptimize(c.step(in, t).omega_rad_s);
    ++k;
  }
  state.counters["budget_ms"] = 50.0;
}
BENCHMARK(BM_OrbitControllerStep)->Arg(0)->Arg(2)->Arg(8);

}  // namespace

BENCHMARK_MAIN();
