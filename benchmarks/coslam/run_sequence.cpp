// Runs the scripted CoSLAM evaluation sequence (components/coslam evaluation.hpp) and prints
// the summary; optional per-frame CSV. Usage:
//   coslam_sequence [--robots N] [--duration S] [--scale none|camera_height|target_height]
//                   [--sync] [--csv FILE] [--points-csv FILE] [--no-motion-check]
//                   [--unify | --no-unify] [--forget-after FRAMES]
//                   [--verbose]
#include <cstdio>
#include <cstdlib>
#include <string>

#include "encircle/coslam_eval/evaluation.hpp"

int main(int argc, char** argv) {
  using namespace encircle::coslam;
  SequenceOptions seq;
  CoSlamOptions slam;
  std::string csv, points_csv;
  bool verbose = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--robots" && i + 1 < argc)
      seq.num_robots = std::atoi(argv[++i]);
    else if (a == "--duration" && i + 1 < argc)
      seq.duration_s = std::atof(argv[++i]);
    else if (a == "--seed" && i + 1 < argc)
      seq.seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--sigma" && i + 1 < argc)
      slam.pixel_sigma_px = std::atof(argv[++i]);
    else if (a == "--speed" && i + 1 < argc)
      seq.robot_speed_mps = std::atof(argv[++i]);
    else if (a == "--sync")
      slam.synchronous_ba = true;
    else if (a == "--features" && i + 1 < argc)
      slam.tracker.max_features = std::atoi(argv[++i]);
    else if (a == "--tag-scale-error" && i + 1 < argc)
      seq.tag_scale_error = std::atof(argv[++i]);
    else if (a == "--tags-removed" && i + 1 < argc)
      seq.tags_removed_s = std::atof(argv[++i]);
    else if (a == "--robots-start" && i + 1 < argc)
      seq.robots_start_s = std::atof(argv[++i]);
    else if (a == "--target-start" && i + 1 < argc)
      seq.target_start_s = std::atof(argv[++i]);
    else if (a == "--no-register")
      slam.mapping.register_points = false;
    else if (a == "--uncertain-pnp" && i + 1 < argc)
      slam.pose.uncertain_min_frames = std::atoi(argv[++i]);
    else if (a == "--confirm" && i + 1 < argc)
      slam.classifier.frames_to_confirm = std::atoi(argv[++i]);
    else if (a == "--mask" && i + 1 < argc)
      slam.mapping.dynamic_mask_radius_px = std::atof(argv[++i]);
    else if (a == "--no-inter")
      slam.mapping.inter_camera_interval_frames = 1000000;
    else if (a == "--no-intra")
      slam.mapping.max_new_points_per_camera = 0;
    else if (a == "--no-ba")
      slam.key_frames.bundle_adjust = false;
    else if (a == "--csv" && i + 1 < argc)
      csv = argv[++i];
    else if (a == "--no-motion-check")
      slam.dynamic_motion.enabled = false;
    else if (a == "--unify")
      slam.unify.enabled = true;
    else if (a == "--no-unify")
      slam.unify.enabled = false;
    else if (a == "--forget-after" && i + 1 < argc)
      slam.mapping.forget_after_frames = std::atoi(argv[++i]);
    else if (a == "--points-csv" && i + 1 < argc)
      points_csv = argv[++i];
    else if (a == "--verbose")
      verbose = true;
    else if (a == "--scale" && i + 1 < argc) {
      const std::string s = argv[++i];
      slam.scale.signal = s == "camera_height"   ? ScaleSignal::kCameraHeight
                          : s == "target_height" ? ScaleSignal::kTargetHeight
                                                 : ScaleSignal::kNone;
    } else {
      std::fprintf(
          stderr,
          "usage: %s [--robots N] [--duration S] [--seed K] [--sigma PX] [--speed MPS] "
          "[--scale none|camera_height|target_height] [--sync] [--no-ba] [--csv FILE] "
          "[--points-csv FILE] [--no-motion-check] [--unify|--no-unify] [--forget-after FRAMES] "
          "[--verbose]\n",
          argv[0]);
      return 2;
    }
  }
  // --points-csv: every reported dynamic point of every frame set while the target moves, with
  // its horizontal distance to the true target's axis (the 3-D precision's test: within the
  // target's radius + 0.1 m and its height ± 0.1 m).
  std::FILE* points = nullptr;
  if (!points_csv.empty()) {
    points = std::fopen(points_csv.c_str(), "w");
    if (points == nullptr) {
      std::fprintf(stderr, "--points-csv %s: cannot open for writing\n", points_csv.c_str());
      return 2;
    }
    std::fprintf(points, "t_s,id,x_m,y_m,z_m,radial_m,num_views,target_x_m,target_y_m\n");
  }
  long merged = 0, revisits = 0;
  auto on_frame = [&](const FrameResult& r, const FrameEvaluation& e) {
    merged += r.merged_points;
    revisits += r.merged_revisits;
    if (points != nullptr && e.target_moving) {
      for (const PointOutput& p : r.dynamic_points) {
        std::fprintf(points, "%.4f,%llu,%.4f,%.4f,%.4f,%.4f,%d,%.4f,%.4f\n", e.t_s,
                     static_cast<unsigned long long>(p.id), p.p_world.x(), p.p_world.y(),
                     p.p_world.z(), (p.p_world.head<2>() - e.target_xy_m).norm(), p.num_views,
                     e.target_xy_m.x(), e.target_xy_m.y());
      }
    }
    if (!verbose) return;
    std::printf("t %5.2f init %d", e.t_s, r.initialized ? 1 : 0);
    for (std::size_t c = 0; c < r.cameras.size(); ++c) {
      std::printf(" | %s %s%s mot %.2f reg %3d rms %.2f err %.3f", r.cameras[c].name.c_str(),
                  to_string(r.cameras[c].state), r.cameras[c].stationary ? " (still)" : "",
                  r.cameras[c].median_motion_px, r.cameras[c].num_registered,
                  r.cameras[c].reprojection_rms_px, e.position_error_m[c]);
    }
    std::printf(
        " | S %d D %d U %d F %d new %d reg %d merged %d dyn %d/%d tgt %d(s%d u%d d%d) base %.3f "
        "scale %.3f "
        "%s %.1f ms%s\n",
        r.counts.num_static, r.counts.num_dynamic, r.counts.num_uncertain, r.counts.num_false,
        r.new_points, r.registered_points, r.merged_points, e.dynamic_on_target, e.dynamic_reported,
        e.target_points, e.target_static, e.target_uncertain, e.target_dynamic, e.baseline_ratio,
        r.scale, r.ba_applied ? "BA" : "  ", r.times.total_ms,
        r.init_failure.empty() ? "" : (" init: " + r.init_failure).c_str());
  };
  const EvaluationReport rep = run_evaluation(seq, slam, on_frame);
  std::printf("%s", rep.summary().c_str());
  std::printf(
      "duplicate points merged: %ld, %ld of them into points unseen > %d frames (unify %s)\n",
      merged, revisits, slam.mapping.active_window_frames, slam.unify.enabled ? "on" : "off");
  if (!csv.empty()) rep.write_csv(csv);
  if (points != nullptr) std::fclose(points);
  return 0;
}
