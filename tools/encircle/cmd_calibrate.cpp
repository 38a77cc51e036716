// encircle calibrate mono|stereo|hand-eye (issue 11 "Calibration", seed 001 §7): OpenCV
// chessboard calibration written in the ROS camera_info YAML format, the stereo pair's
// left.yaml / right.yaml / stereo.yaml, and the hand-eye transform of a motion-capture body.
// The work is in components/calibration (no DDS); this file parses arguments and prints.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include "cli.hpp"
#include "encircle/calibration/calibration.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/geometry/transform.hpp"

namespace {

namespace cal = encircle::calibration;

void print_skipped(const std::vector<cal::SkippedImage>& skipped) {
  for (const auto& s : skipped) std::cout << "  skipped " << s.path << ": " << s.reason << "\n";
}

void write_file(const std::string& path, const std::string& text) {
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
}

struct BoardArgs {
  std::string board = "9x6";
  double square_m = 0.025;
  int min_views = 5;
  bool fix_aspect_ratio = false;
  void add(CLI::App* app, bool calibration = true) {
    app->add_option("--board", board, "inner corners COLSxROWS (OpenCV's sample board: 9x6)")
        ->required();
    app->add_option("--square", square_m, "side of one square, metres")->required();
    if (!calibration) return;
    app->add_option("--min-views", min_views, "fewer usable views is an error")
        ->capture_default_str();
    app->add_flag("--fix-aspect-ratio", fix_aspect_ratio, "fx = fy (cv::CALIB_FIX_ASPECT_RATIO)");
  }
};

void setup_mono(CLI::App* calibrate, int& exit_code) {
  auto* cmd = calibrate->add_subcommand(
      "mono", "one camera from chessboard images -> ROS camera_info YAML (cv::calibrateCamera)");
  auto images = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto name = std::make_shared<std::string>();
  auto board = std::make_shared<BoardArgs>();
  cmd->add_option("images", *images, "image files or quoted glob patterns ('left*.jpg')")
      ->required();
  board->add(cmd);
  cmd->add_option("--out,-o", *out, "the calibration file (ROS camera_info YAML)")->required();
  cmd->add_option("--camera-name", *name, "camera_name written to the file");
  cmd->callback([=, &exit_code] {
    try {
      cal::MonoOptions o;
      o.board = cal::parse_board(board->board, board->square_m);
      o.min_views = board->min_views;
      o.fix_aspect_ratio = board->fix_aspect_ratio;
      o.camera_name = *name;
      const auto paths = cal::expand_images(*images);
      const cal::MonoResult r = cal::calibrate_mono(paths, o);
      for (const auto& v : r.views) std::printf("  %s: RMS %.4f px\n", v.path.c_str(), v.rms_px);
      print_skipped(r.skipped);
      write_file(*out, encircle::geometry::calibration_to_yaml(r.camera));
      const auto& c = r.camera;
      std::printf(
          "%s: %zu of %zu images used, RMS reprojection error %.4f px; %dx%d, fx %.2f fy %.2f cx "
          "%.2f cy %.2f px, D [%.5f %.5f %.5f %.5f %.5f]\n",
          out->c_str(), r.views.size(), paths.size(), r.rms_px, c.width_px, c.height_px, c.fx_px(),
          c.fy_px(), c.cx_px(), c.cy_px(), c.d[0], c.d[1], c.d[2], c.d[3], c.d[4]);
    } catch (const std::exception& e) {
      std::cerr << "calibrate mono: " << e.what() << "\n";
      exit_code = 2;
    }
  });
}

void setup_stereo(CLI::App* calibrate, int& exit_code) {
  auto* cmd = calibrate->add_subcommand(
      "stereo",
      "a stereo pair from chessboard image pairs -> DIR/left.yaml, right.yaml (ROS camera_info "
      "YAML, rectified R and P) and stereo.yaml (R, T, baseline, RMS) (cv::stereoCalibrate, "
      "cv::stereoRectify)");
  auto left = std::make_shared<std::string>();
  auto right = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto alpha = std::make_shared<double>(0.0);
  auto board = std::make_shared<BoardArgs>();
  cmd->add_option("--left", *left, "left images: a quoted glob ('cal/left*.jpg'), natural order")
      ->required();
  cmd->add_option("--right", *right, "right images: a quoted glob, paired with --left in order")
      ->required();
  board->add(cmd);
  cmd->add_option("--out,-o", *out, "output folder")->required();
  cmd->add_option("--alpha", *alpha,
                  "stereoRectify alpha: 0 = only valid pixels (zoomed in), 1 = every pixel")
      ->capture_default_str();
  cmd->callback([=, &exit_code] {
    try {
      cal::StereoOptions o;
      o.board = cal::parse_board(board->board, board->square_m);
      o.min_views = board->min_views;
      o.fix_aspect_ratio = board->fix_aspect_ratio;
      o.alpha = *alpha;
      const auto l = cal::expand_images({*left});
      const auto r = cal::expand_images({*right});
      const cal::StereoResult res = cal::calibrate_stereo(l, r, o);
      for (const auto& v : res.views) {
        std::printf("  %s | %s: RMS %.4f | %.4f px\n", v.left.c_str(), v.right.c_str(),
                    v.left_rms_px, v.right_rms_px);
      }
      print_skipped(res.skipped);
      cal::write_stereo(res, *out);
      const auto& i = res.info;
      const auto& t = i.extrinsics.t_right_left_m;
      const auto rect = res.pair.rectified();
      std::printf(
          "%s: %d of %zu pairs used; RMS reprojection error left %.4f px, right %.4f px, stereo "
          "%.4f px\n  T = (%.5f, %.5f, %.5f) m, baseline %.5f m; rectified f %.2f px, c (%.2f, "
          "%.2f)\n",
          out->c_str(), i.images_used, l.size(), i.rms_left_px, i.rms_right_px, i.rms_stereo_px,
          t.x(), t.y(), t.z(), i.baseline_m, rect.f_px, rect.cx_px, rect.cy_px);
    } catch (const std::exception& e) {
      std::cerr << "calibrate stereo: " << e.what() << "\n";
      exit_code = 2;
    }
  });
}

void setup_hand_eye(CLI::App* calibrate, int& exit_code) {
  auto* cmd = calibrate->add_subcommand(
      "hand-eye",
      "the camera in a motion-capture body from paired poses (body in world, board in camera) "
      "(cv::calibrateHandEye) -> mocap's offsets / stereo_target's pose_offset");
  auto poses = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto stereo = std::make_shared<std::string>();
  auto options = std::make_shared<cal::HandEyeOptions>();
  cmd->add_option("--poses", *poses,
                  "CSV: body_x,body_y,body_z,body_qx,body_qy,body_qz,body_qw,board_x,...,board_qw "
                  "per line (body in world, board in the camera)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", *out, "output YAML")->required();
  cmd->add_option("--method", options->method, "tsai, park, horaud, andreff, daniilidis")
      ->capture_default_str();
  cmd->add_option(
      "--stereo", *stereo,
      "the rig's stereo calibration folder (left.yaml, right.yaml[, stereo.yaml]): also "
      "write rig_offset, the rig frame in the body (stereo_target's pose_offset)");
  cmd->callback([=, &exit_code] {
    try {
      const auto pairs = cal::load_pose_pairs_csv(*poses);
      const cal::HandEyeResult r = cal::calibrate_hand_eye(pairs, *options);
      std::optional<encircle::geometry::StereoPair> pair;
      if (!stereo->empty()) {
        const auto dir = std::filesystem::path(*stereo);
        const auto s = dir / "stereo.yaml";
        pair = encircle::geometry::load_stereo_pair((dir / "left.yaml").string(),
                                                    (dir / "right.yaml").string(),
                                                    std::filesystem::exists(s) ? s.string() : "");
      }
      write_file(*out, cal::hand_eye_to_yaml(r, *options, pair ? &*pair : nullptr));
      const auto v = encircle::geometry::xyz_rpy_from_isometry(r.T_body_camera);
      std::printf(
          "%s: %d pairs (%s); camera in body [x y z roll pitch yaw] = [%.4f %.4f %.4f %.4f %.4f "
          "%.4f] (m, rad); board-in-world consistency %.4f m, %.3f deg RMS\n",
          out->c_str(), r.pairs_used, options->method.c_str(), v[0], v[1], v[2], v[3], v[4], v[5],
          r.translation_rms_m, r.rotation_rms_deg);
    } catch (const std::exception& e) {
      std::cerr << "calibrate hand-eye: " << e.what() << "\n";
      exit_code = 2;
    }
  });
}

void setup_board_pose(CLI::App* calibrate, int& exit_code) {
  auto* cmd = calibrate->add_subcommand(
      "board-pose",
      "the board's pose in a calibrated camera per image (cv::solvePnP): the board_* columns of "
      "hand-eye's --poses CSV");
  auto images = std::make_shared<std::vector<std::string>>();
  auto camera = std::make_shared<std::string>();
  auto board = std::make_shared<BoardArgs>();
  cmd->add_option("images", *images, "image files or quoted glob patterns")->required();
  cmd->add_option("--camera", *camera, "the camera's calibration (ROS camera_info YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  board->add(cmd, false);
  cmd->callback([=, &exit_code] {
    try {
      const auto b = cal::parse_board(board->board, board->square_m);
      const auto model = encircle::geometry::load_calibration(*camera);
      std::printf("image,board_x,board_y,board_z,board_qx,board_qy,board_qz,board_qw,rms_px\n");
      for (const auto& path : cal::expand_images(*images)) {
        try {
          const cal::BoardPose p = cal::board_pose(path, model, b);
          const Eigen::Quaterniond q(p.T_camera_board.linear());
          const Eigen::Vector3d t = p.T_camera_board.translation();
          std::printf("%s,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%.4f\n", path.c_str(), t.x(), t.y(),
                      t.z(), q.x(), q.y(), q.z(), q.w(), p.rms_px);
        } catch (const cal::CalibrationFailure& e) {
          std::fprintf(stderr, "skipped %s\n", e.what());
        }
      }
    } catch (const std::exception& e) {
      std::cerr << "calibrate board-pose: " << e.what() << "\n";
      exit_code = 2;
    }
  });
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand(
      "calibrate", "camera calibration (OpenCV): mono, stereo, hand-eye, in ROS formats");
  cmd->require_subcommand(1);
  setup_mono(cmd, exit_code);
  setup_stereo(cmd, exit_code);
  setup_hand_eye(cmd, exit_code);
  setup_board_pose(cmd, exit_code);
}
ENCIRCLE_CLI_COMMAND(setup)

}  // namespace
