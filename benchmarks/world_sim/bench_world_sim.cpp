// Wall-clock cost of one seed 000 §IV-B run in the world simulator: the 8 m rectangle at 0.06 m/s
// (133.33 s of simulation time) with 3 robots, a 10 ms step, commands refreshed at 10 Hz. Prints
// the time for stepping alone, with a ground-truth snapshot every step, and with the reference
// source (CoSLAM stand-in, 30 frames/s) on top. Baseline: real time (133.34 s), i.e. the figure
// to beat for a lockstep simulation to run faster than the experiment it reproduces.
#include <chrono>
#include <cstdio>

#include "encircle/world_sim/reference_source.hpp"
#include "encircle/world_sim/world.hpp"

namespace {

using encircle::Time;
using namespace encircle::world_sim;

enum class Mode { kStepOnly, kWithTruth, kWithReference };

double run_once(Mode mode, std::size_t* checksum) {
  World world{WorldOptions{}};
  ReferenceSource reference(ReferenceOptions{}, 1);
  const Time end = Time::from_seconds(133.34);
  const auto t0 = std::chrono::steady_clock::now();
  int step = 0;
  while (world.now() < end) {
    if (step % 10 == 0) {
      for (const auto& name : world.options().robot_names) world.set_command(name, 0.3, 0.15, world.now());
    }
    world.step();
    ++step;
    if (mode == Mode::kStepOnly) continue;
    const GroundTruth g = world.truth();
    *checksum += static_cast<std::size_t>(g.num_cameras_seeing_whole_target);
    if (mode == Mode::kWithReference) {
      const ReferenceOutput out = reference.sample(g, world.now());
      for (const auto& b : out.point_batches) *checksum += b.points.size();
    }
  }
  *checksum += static_cast<std::size_t>(world.truth().robots[0].pose.x_m * 1000.0);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double best_of(Mode mode, int repeats, std::size_t* checksum) {
  double best = 1e30;
  for (int i = 0; i < repeats; ++i) {
    const double s = run_once(mode, checksum);
    best = s < best ? s : best;
  }
  return best;
}

}  // namespace

int main() {
  std::size_t checksum = 0;
  const double sim_s = 133.34;
  const double step_only = best_of(Mode::kStepOnly, 5, &checksum);
  const double with_truth = best_of(Mode::kWithTruth, 5, &checksum);
  const double with_ref = best_of(Mode::kWithReference, 5, &checksum);
  std::printf("world_sim: 133.34 s simulated, 3 robots, 10 ms step (13334 steps), best of 5\n");
  std::printf("  step only                      : %8.3f ms  (%9.0fx real time)\n", step_only * 1e3, sim_s / step_only);
  std::printf("  + truth() every step           : %8.3f ms  (%9.0fx real time)\n", with_truth * 1e3, sim_s / with_truth);
  std::printf("  + reference source (30 fps)    : %8.3f ms  (%9.0fx real time)\n", with_ref * 1e3, sim_s / with_ref);
  std::printf("  baseline: real time = %.2f s; checksum %zu\n", sim_s, checksum);
  return 0;
}
