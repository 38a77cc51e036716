// Robot-side front-end cost on ONE core per camera (distributed CoSLAM, issue 16; the SFU
// robots' onboard computers were cellphone-class, seed 000 §IV). What a robot's feature_tracker
// (packed: true, markers: true) does per frame, pinned to one CPU (sched_setaffinity) with
// OpenCV on the calling thread only (cv::setNumThreads(0)):
//   decode   the camera's JPEG (q75, sim_camera's default) to grey, as the component does;
//   track    FeatureTracker::process (seed 000 §III-A.2: FAST, pyramidal KLT, BRIEF re-check,
//            1000 tracks) — the tracker options are the component's defaults;
//   pack     make_track_set + to_msg + serialized size (the TrackSet the robot sends);
//   markers  ArUco detection, which the robot runs only until the base reports initialised.
// Frames: the paper's scene rendered by sim_camera (coslam_eval's scripted sequence: the room,
// the AR tags until tags_removed_s, the target driving its rectangle, the robots orbiting from
// 4 s), 640x480 at 30 Hz, every camera of the sequence; each camera gets its own tracker, run
// one after the other on the same pinned core (one core per camera).
// Prints per stage the median, p99 and max per frame of the wall time and of the thread's CPU
// time (CLOCK_THREAD_CPUTIME_ID: on a shared machine the CPU time is the cost, the wall time
// adds the waits for the core), and the fraction of the 33.3 ms frame period. Baseline: the
// paper's "around 1000 points within 5 ms for every frame" (tracking alone, a desktop core).
// Usage: bench_robot_frontend [--seconds S] [--robots N] [--cpu K]
#include <sched.h>
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "encircle/core/quantile.hpp"
#include "encircle/coslam_eval/evaluation.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/feature_tracker/marker_corners.hpp"
#include "encircle/feature_tracker/markers.hpp"
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/feature_tracker/tracker.hpp"
#include "encircle/io/image_decode.hpp"

namespace ft = encircle::feature_tracker;
using encircle::QuantileRule;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kFramePeriodMs = 1000.0 / 30.0;

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

/// Wall and thread-CPU milliseconds of each call of one stage.
struct Series {
  std::vector<double> wall, cpu;
};

/// Times `f` into `s`.
template <class F>
auto timed(Series& s, F&& f) {
  const double c0 = thread_cpu_ms();
  const auto t0 = Clock::now();
  if constexpr (std::is_void_v<decltype(f())>) {
    f();
    s.wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    s.cpu.push_back(thread_cpu_ms() - c0);
  } else {
    auto r = f();
    s.wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    s.cpu.push_back(thread_cpu_ms() - c0);
    return r;
  }
}

void print_row(const char* name, const Series& s) {
  if (s.wall.empty()) return;
  const auto q = [](const std::vector<double>& v, double p) {
    return encircle::quantile(v, p, QuantileRule::kSample);
  };
  const double cpu_median = encircle::median(s.cpu, QuantileRule::kInterpolated);
  std::printf("  %-34s %6zu | %6.2f %6.2f %6.2f | %6.2f %6.2f %6.2f | %5.1f %%\n", name,
              s.wall.size(), encircle::median(s.wall, QuantileRule::kInterpolated), q(s.wall, 0.99),
              q(s.wall, 1.0), cpu_median, q(s.cpu, 0.99), q(s.cpu, 1.0),
              100.0 * cpu_median / kFramePeriodMs);
}

Series sum(const Series& a, const Series& b) {
  Series s = a;
  for (std::size_t i = 0; i < s.wall.size(); ++i) {
    s.wall[i] += b.wall.at(i);
    s.cpu[i] += b.cpu.at(i);
  }
  return s;
}

std::string load_average() {
  std::string l = "?";
  std::ifstream f("/proc/loadavg");
  std::getline(f, l);
  return l;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 20.0;
  int robots = 2;
  int cpu = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (a == "--robots" && i + 1 < argc) {
      robots = std::atoi(argv[++i]);
    } else if (a == "--cpu" && i + 1 < argc) {
      cpu = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s [--seconds S] [--robots N] [--cpu K]\n", argv[0]);
      return 2;
    }
  }
  // One core: the process (every thread it will start inherits the mask) on one CPU, OpenCV on
  // the calling thread. Default: the last CPU this process may run on.
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
    std::perror("bench_robot_frontend: sched_getaffinity");
    return 1;
  }
  if (cpu < 0)
    for (int k = 0; k < CPU_SETSIZE; ++k)
      if (CPU_ISSET(k, &allowed)) cpu = k;
  if (cpu < 0 || cpu >= CPU_SETSIZE || !CPU_ISSET(cpu, &allowed)) {
    std::fprintf(stderr, "bench_robot_frontend: --cpu %d: not a CPU this process may use\n", cpu);
    return 2;
  }
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  if (sched_setaffinity(0, sizeof one, &one) != 0) {
    std::perror("bench_robot_frontend: sched_setaffinity");
    return 1;
  }
  cv::setNumThreads(0);

  encircle::coslam::SequenceOptions seq;
  seq.num_robots = robots;
  seq.duration_s = seconds;
  seq.validate();
  std::printf(
      "robot-side front-end on one core: CPU %d of %d, cv::setNumThreads(0); %d cameras x %.0f s "
      "at 30 Hz,\n640x480 rendered (coslam_eval's scripted sequence of the paper's scene, tags "
      "until %.0f s), JPEG q75;\nfeature_tracker defaults (1000 tracks, re-check every 10 frames), "
      "packed track sets; load average at start: %s\n",
      cpu, CPU_COUNT(&allowed), robots, seconds, seq.tags_removed_s, load_average().c_str());

  // Render ahead (not timed) and code each frame as sim_camera sends it.
  std::vector<std::vector<std::vector<std::uint8_t>>> jpeg(static_cast<std::size_t>(robots));
  std::vector<double> stamps;
  std::vector<bool> tags_up;
  {
    encircle::coslam::SequenceSimulator sim(seq);
    while (sim.has_next()) {
      const auto set = sim.next();
      stamps.push_back(set.t_s);
      tags_up.push_back(set.t_s < seq.tags_removed_s);
      for (std::size_t c = 0; c < set.input.cameras.size(); ++c) {
        std::vector<std::uint8_t> bytes;
        if (!cv::imencode(".jpg", set.input.cameras[c].image, bytes,
                          {cv::IMWRITE_JPEG_QUALITY, 75})) {
          std::fprintf(stderr, "bench_robot_frontend: JPEG coding failed\n");
          return 1;
        }
        jpeg[c].push_back(std::move(bytes));
      }
    }
  }

  Series decode, track, pack, markers;
  std::vector<double> set_bytes, births_bytes, jpeg_bytes;
  std::size_t tracks_total = 0, descriptors_total = 0, births_total = 0;
  for (int c = 0; c < robots; ++c) {
    ft::FeatureTracker tracker;  // the component's defaults
    const std::string name = "r" + std::to_string(c + 1);
    for (std::size_t k = 0; k < stamps.size(); ++k) {
      const auto& bytes = jpeg[static_cast<std::size_t>(c)][k];
      jpeg_bytes.push_back(static_cast<double>(bytes.size()));
      const auto d = timed(decode, [&] {
        return encircle::io::decode_compressed_image(bytes, encircle::io::ImageExpectation{},
                                                     encircle::io::ImageColour::grey);
      });
      if (!d.ok()) {
        std::fprintf(stderr, "bench_robot_frontend: frame %zu of %s: %s\n", k, name.c_str(),
                     d.why.c_str());
        return 1;
      }
      const auto stamp = encircle::Time::from_seconds(stamps[k]);
      const ft::TrackerFrame f = timed(track, [&] { return tracker.process(d.image, stamp); });
      std::vector<ft::MarkerObservation> seen;
      if (tags_up[k]) seen = timed(markers, [&] { return ft::detect_markers(d.image); });
      std::size_t size = 0;
      timed(pack, [&] {
        ft::TrackSetData ts = ft::make_track_set(f, name, name + "/camera");
        ts.markers_detected = tags_up[k];
        ft::append_markers(seen, ts);
        tracks_total += ts.tracks.size();
        descriptors_total += ts.descriptors.size();
        encircle::dds::Sample<encircle::msg::TrackSet> s;
        ft::to_msg(ts, static_cast<std::uint32_t>(k), *s);
        size = ft::serialized_size(*s);
      });
      set_bytes.push_back(static_cast<double>(size));
      {
        // The same set with the descriptors of births only (not of re-checks): its bytes
        // (docs/results.md, births-only descriptors; not timed).
        ft::TrackSetData ts = ft::make_track_set(f, name, name + "/camera");
        std::map<std::uint64_t, std::uint32_t> age;
        for (const auto& t : f.tracks) age[t.id] = t.age_frames;
        std::erase_if(ts.descriptors, [&](const ft::TrackDescriptor& td) {
          const auto it = age.find(td.id);
          return it == age.end() || it->second != 0;
        });
        births_total += ts.descriptors.size();
        encircle::dds::Sample<encircle::msg::TrackSet> s;
        ft::to_msg(ts, static_cast<std::uint32_t>(k), *s);
        births_bytes.push_back(static_cast<double>(ft::serialized_size(*s)));
      }
    }
  }
  const double frames = static_cast<double>(track.wall.size());
  std::printf(
      "\n%zu frames; %.0f tracks and %.1f descriptors a frame; track set %.0f B, JPEG %.0f B "
      "(medians)\n\n",
      track.wall.size(), double(tracks_total) / frames, double(descriptors_total) / frames,
      encircle::median(set_bytes, QuantileRule::kInterpolated),
      encircle::median(jpeg_bytes, QuantileRule::kInterpolated));
  const auto mean = [](const std::vector<double>& v) {
    double a = 0.0;
    for (double x : v) a += x;
    return a / static_cast<double>(v.size());
  };
  std::printf(
      "bytes a frame (mean): track set %.0f B (%.2f Mbit/s at 30 Hz); with births' descriptors "
      "only %.0f B (%.2f Mbit/s, %.1f births a frame): %.1f %% of it; JPEG q75 %.0f B (%.2f "
      "Mbit/s)\n\n",
      mean(set_bytes), mean(set_bytes) * 8 * 30 / 1e6, mean(births_bytes),
      mean(births_bytes) * 8 * 30 / 1e6, double(births_total) / frames,
      100.0 * mean(births_bytes) / mean(set_bytes), mean(jpeg_bytes),
      mean(jpeg_bytes) * 8 * 30 / 1e6);
  std::printf("  %-34s %6s | %-20s | %-20s | %s\n", "ms per frame", "frames", "wall median p99 max",
              "CPU median p99 max", "CPU of 33.3 ms");
  print_row("decode (JPEG -> grey)", decode);
  print_row("track (FeatureTracker::process)", track);
  print_row("pack (TrackSet, serialized)", pack);
  print_row("markers (until initialised)", markers);
  print_row("track + pack (raw camera frames)", sum(track, pack));
  print_row("decode + track + pack (as run)", sum(sum(decode, track), pack));
  std::printf("load average at end: %s\n", load_average().c_str());
  return 0;
}
