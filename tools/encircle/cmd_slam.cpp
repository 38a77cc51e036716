// encircle slam RECORDING --out DIR: CoSLAM on a recording (the original CoSLAM's offline use on
// pre-recorded sequences), writing poses, dynamic points and the static map, and, when the
// recording holds the simulation's ground truth, the evaluation (evaluation/slam_offline).
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "cli.hpp"
#include "encircle/slam_offline/slam_offline.hpp"

namespace {

namespace so = encircle::slam_offline;

void draw_progress(const so::OfflineProgress& p) {
  const char* state = p.initialized ? "tracking" : "initialising";
  if (p.frames_total > 0) {
    const double f = static_cast<double>(p.frames_done) / static_cast<double>(p.frames_total);
    const int w = 40, n = static_cast<int>(f * w);
    std::fprintf(
        stderr, "\r[%.*s%*s] %3.0f%% %llu/%llu frame sets, %s, %zu dynamic points, %.1f ms", n,
        "########################################", w - n, "", 100 * f,
        static_cast<unsigned long long>(p.frames_done),
        static_cast<unsigned long long>(p.frames_total), state, p.dynamic_points, p.last_frame_ms);
  } else {
    std::fprintf(stderr, "\r%llu frame sets, %s, %zu dynamic points, %.1f ms",
                 static_cast<unsigned long long>(p.frames_done), state, p.dynamic_points,
                 p.last_frame_ms);
  }
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand(
      "slam", "run CoSLAM on a recording (MCAP): poses, dynamic points, static map, evaluation");
  auto o = std::make_shared<so::OfflineSlamOptions>();
  auto recording = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto markers_file = std::make_shared<std::string>();
  auto scale_signal = std::make_shared<std::string>("none");
  auto async_ba = std::make_shared<bool>(false);
  cmd->add_option("recording", *recording, "MCAP recording (encircle record)")->required();
  cmd->add_option("--out,-o", *out, "output directory (created)")->required();
  cmd->add_option("--cameras", o->cameras,
                  "camera names in frame-set order (default: those of the first frame set)");
  cmd->add_option("--markers-file", *markers_file,
                  "AR tags, one per line: id x_m y_m centre_height_m yaw_deg side_m (default: the "
                  "simulated lab's four)");
  cmd->add_option("--frame-set-topic", o->frame_set_topic, "frame set topic")
      ->capture_default_str();
  cmd->add_option("--sync-tolerance", o->sync_tolerance_s,
                  "s, per-camera images: max stamp distance within a set")
      ->capture_default_str();
  cmd->add_option("--map-period", o->map_period_s,
                  "s, static map sampling for the 3D recall (as rt/slam/map_points)")
      ->capture_default_str();
  cmd->add_option("--camera-height", o->camera_height_m, "m, optical centre above the base")
      ->capture_default_str();
  cmd->add_option("--camera-yaw-offset", o->camera_yaw_offset_deg,
                  "deg, optical axis relative to the heading")
      ->capture_default_str();
  cmd->add_option("--features", o->slam.tracker.max_features, "tracks per camera")
      ->capture_default_str();
  cmd->add_option("--scale-signal", *scale_signal, "scale-drift correction")
      ->check(CLI::IsMember({"none", "camera_height", "target_height"}))
      ->capture_default_str();
  cmd->add_option("--max-frames", o->max_frames, "stop after this many frame sets (0: all)")
      ->capture_default_str();
  cmd->add_flag("--async-ba", *async_ba,
                "bundle adjustment on its worker thread, as live (default: inline, deterministic)");
  cmd->callback([=, &exit_code] {
    try {
      so::OfflineSlamOptions opt = *o;
      opt.recording = *recording;
      opt.out_dir = *out;
      if (!markers_file->empty()) opt.markers = so::read_marker_rows(*markers_file);
      opt.slam.synchronous_ba = !*async_ba;
      opt.slam.scale.camera_height_m = opt.camera_height_m;
      opt.slam.scale.signal =
          *scale_signal == "camera_height"   ? encircle::coslam::ScaleSignal::kCameraHeight
          : *scale_signal == "target_height" ? encircle::coslam::ScaleSignal::kTargetHeight
                                             : encircle::coslam::ScaleSignal::kNone;
      const bool tty = isatty(STDERR_FILENO);
      std::uint64_t next_report = 0;
      const so::OfflineSlamResult r = so::run_slam_offline(opt, [&](const so::OfflineProgress& p) {
        if (tty) {
          draw_progress(p);
        } else if (p.frames_done >= next_report) {
          draw_progress(p);
          std::fprintf(stderr, "\n");
          next_report = p.frames_done + 100;
        }
        return true;
      });
      if (tty) std::fprintf(stderr, "\n");
      std::cout << r.summary_text();
      for (const auto& f : r.files) std::cout << "wrote " << f.string() << "\n";
    } catch (const std::exception& e) {
      std::cerr << "slam: " << e.what() << "\n";
      exit_code = 2;
    }
  });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
