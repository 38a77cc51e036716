// encircle track INPUT --out tracks.csv: the CoSLAM front-end offline, on a video file or an
// image folder (sorted), one CSV row per live track per frame.
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "cli.hpp"
#include "encircle/feature_tracker/offline.hpp"

namespace {

void draw_bar(const encircle::feature_tracker::OfflineProgress& p) {
  if (p.frames_total > 0) {
    const double f = static_cast<double>(p.frames_done) / static_cast<double>(p.frames_total);
    const int w = 40, n = static_cast<int>(f * w);
    std::fprintf(stderr, "\r[%.*s%*s] %3.0f%% %llu/%llu frames, %zu tracks, %.1f ms/frame", n,
                 "########################################", w - n, "", 100 * f,
                 static_cast<unsigned long long>(p.frames_done), static_cast<unsigned long long>(p.frames_total),
                 p.live_tracks, p.last_frame_ms);
  } else {
    std::fprintf(stderr, "\r%llu frames, %zu tracks, %.1f ms/frame", static_cast<unsigned long long>(p.frames_done),
                 p.live_tracks, p.last_frame_ms);
  }
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand("track", "track FAST+KLT features through a video file or an image folder");
  auto input = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>("tracks.csv");
  auto options = std::make_shared<encircle::feature_tracker::TrackerOptions>();
  cmd->add_option("input", *input, "video file or folder of images")->required()->check(CLI::ExistingPath);
  cmd->add_option("--out,-o", *out, "CSV file (frame,track_id,x,y,age,status)");
  cmd->add_option("--features", options->max_features, "tracks kept alive")->capture_default_str();
  cmd->add_option("--recheck-interval", options->recheck_interval_frames, "BRIEF re-check every N frames (0 = off)")
      ->capture_default_str();
  cmd->add_option("--fast-threshold", options->fast_threshold, "FAST threshold")->capture_default_str();
  cmd->add_option("--window", options->lk_window_px, "LK window side, px")->capture_default_str();
  cmd->add_option("--levels", options->lk_max_level, "LK pyramid levels")->capture_default_str();
  cmd->callback([=, &exit_code] {
    try {
      const bool tty = isatty(STDERR_FILENO);
      std::uint64_t next_report = 0;
      const auto s = encircle::feature_tracker::run_track_offline(
          *input, *options, *out, [&](const encircle::feature_tracker::OfflineProgress& p) {
            if (tty) {
              draw_bar(p);
            } else if (p.frames_done >= next_report) {
              draw_bar(p);
              std::fprintf(stderr, "\n");
              next_report = p.frames_done + 100;
            }
            return true;
          });
      if (tty) std::fprintf(stderr, "\n");
      std::cout << *out << ": " << s.frames << " frames (" << s.width_px << "x" << s.height_px << "), " << s.rows
                << " rows; " << s.totals.born << " tracks born, " << s.totals.lost() << " lost ("
                << s.totals.lost_brief << " by the BRIEF re-check); " << s.mean_frame_ms << " ms per frame\n";
    } catch (const std::exception& e) {
      std::cerr << "track: " << e.what() << "\n";
      exit_code = 2;
    }
  });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
