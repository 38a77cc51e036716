// Processing time of the CoSLAM back-end per synchronized frame set, by stage, for 2 and 3
// cameras at 640x480 (tracking included; rendering excluded: the scripted sequence of
// evaluation.hpp is rendered ahead). Real-time configuration: cameras tracked and posed in
// parallel, bundle adjustment on its worker thread.
//
// Baseline it is compared against: the mission goal of <= 20 ms per 3-camera frame set on
// 2 cores, and the 30 Hz frame period (33.3 ms).
//
// Usage: bench_coslam [--seconds S] [--robots 2,3] [--threads T] [--camera-threads C]
//                     [--features N] [--sync] [--unify]
//   --threads: cv::setNumThreads (OpenCV's pool, used inside LK); --camera-threads: cameras
//   tracked/posed in parallel (1 = one after the other, each using OpenCV's pool); --unify:
//   duplicate map points merged (UnifyOptions; its pass runs inside the mapping stage)
//   wall time per frame set (what real time needs) and process CPU time (all threads,
//   including the BA worker: what the cores pay). The machine may be shared: the load average
//   is printed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <string>
#include <vector>

#include "encircle/core/quantile.hpp"
#include "encircle/coslam_eval/evaluation.hpp"

namespace {

double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Series {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double q(double f) const {
    return v.empty() ? 0.0 : encircle::quantile(v, f, encircle::QuantileRule::kSample);
  }
};

}  // namespace

int main(int argc, char** argv) {
  using namespace encircle::coslam;
  double seconds = 12.0;
  std::vector<int> robots{2, 3};
  int threads = 2;
  int camera_threads = -1;  // default: = threads
  int features = 1000;
  bool sync = false;
  bool unify = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc)
      seconds = std::atof(argv[++i]);
    else if (a == "--threads" && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (a == "--sync")
      sync = true;
    else if (a == "--unify")
      unify = true;
    else if (a == "--camera-threads" && i + 1 < argc)
      camera_threads = std::atoi(argv[++i]);
    else if (a == "--features" && i + 1 < argc)
      features = std::atoi(argv[++i]);
    else if (a == "--robots" && i + 1 < argc) {
      robots.clear();
      std::string s = argv[++i];
      for (std::size_t p = 0; p < s.size();
           p = s.find(',', p) == std::string::npos ? s.size() : s.find(',', p) + 1)
        robots.push_back(std::atoi(s.c_str() + p));
    } else {
      std::fprintf(stderr,
                   "usage: %s [--seconds S] [--robots 2,3] [--threads T] [--camera-threads C] "
                   "[--features N] [--sync] [--unify]\n",
                   argv[0]);
      return 2;
    }
  }
  cv::setNumThreads(threads);
  if (camera_threads < 0) camera_threads = threads;
  std::string load = "?";
  {
    std::ifstream f("/proc/loadavg");
    std::getline(f, load);
  }
  std::printf(
      "coslam benchmark: 640x480, scripted sequence %.0f s at 30 Hz (robots orbit from 4 s, target "
      "moves from 2 s),\n"
      "cv::setNumThreads %d, cameras in parallel on %d threads, %d features per camera, BA %s, "
      "duplicate points %s; load average at start: %s\n"
      "goal: <= 20 ms per 3-camera frame set on 2 cores; frame period 33.3 ms\n\n",
      seconds, threads, camera_threads, features,
      sync ? "inline (synchronous)" : "on its worker thread", unify ? "merged" : "not merged",
      load.c_str());
  for (int nr : robots) {
    SequenceOptions seq;
    seq.num_robots = nr;
    seq.duration_s = seconds;
    SequenceSimulator sim(seq);
    std::vector<FrameSetInput> sets;
    while (sim.has_next()) sets.push_back(sim.next().input);
    CoSlamOptions o;
    o.num_threads = camera_threads;
    o.tracker.max_features = features;
    o.synchronous_ba = sync;
    o.unify.enabled = unify;
    sim.configure(o);
    CoSlam slam(o);
    Series wall, cpu, trk, pose, cls, map, kf, scale;
    Series ba;
    int over_goal = 0, over_period = 0, n = 0;
    double init_ms = 0.0;
    for (const FrameSetInput& s : sets) {
      const double c0 = cpu_ms();
      const auto t0 = std::chrono::steady_clock::now();
      const FrameResult r = slam.process(s);
      const double w =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const double c = cpu_ms() - c0;
      if (r.initialized_now) {
        init_ms = w;
        continue;
      }
      if (!r.initialized) continue;
      ++n;
      wall.add(w);
      cpu.add(c);
      trk.add(r.times.tracking_ms);
      pose.add(r.times.pose_ms);
      cls.add(r.times.classification_ms);
      map.add(r.times.mapping_ms);
      kf.add(r.times.key_frame_ms);
      scale.add(r.times.scale_ms);
      if (r.ba_applied) ba.add(r.ba_solve_ms);
      over_goal += w > 20.0;
      over_period += w > 1000.0 / 30.0;
    }
    slam.finish_bundle_adjustment();
    std::printf("%d cameras: %d frame sets after initialisation (initialisation frame: %.1f ms)\n",
                nr, n, init_ms);
    std::printf("  %-26s %8s %8s\n", "stage (wall, ms)", "median", "p99");
    std::printf("  %-26s %8.2f %8.2f\n", "tracking (all cameras)", trk.q(0.5), trk.q(0.99));
    std::printf("  %-26s %8.2f %8.2f\n", "pose (PnP)", pose.q(0.5), pose.q(0.99));
    std::printf("  %-26s %8.2f %8.2f\n", "classification + groups", cls.q(0.5), cls.q(0.99));
    std::printf("  %-26s %8.2f %8.2f\n", "mapping + registration", map.q(0.5), map.q(0.99));
    std::printf("  %-26s %8.2f %8.2f\n", "key frames / BA launch", kf.q(0.5), kf.q(0.99));
    std::printf("  %-26s %8.2f %8.2f\n", "total per frame set", wall.q(0.5), wall.q(0.99));
    std::printf("  %-26s %8.2f %8.2f\n", "process CPU per frame set", cpu.q(0.5), cpu.q(0.99));
    std::printf("  frame sets over 20 ms: %d (%.1f %%), over 33.3 ms: %d (%.1f %%)\n", over_goal,
                100.0 * over_goal / std::max(1, n), over_period,
                100.0 * over_period / std::max(1, n));
    std::printf("  bundle adjustments applied: %zu, solve median %.1f ms, max %.1f ms (%s)\n\n",
                ba.v.size(), ba.q(0.5), ba.q(1.0), sync ? "inline" : "worker thread");
  }
  return 0;
}
