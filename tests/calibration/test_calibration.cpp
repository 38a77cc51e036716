// encircle calibrate's core on REAL images: OpenCV's stereo chessboard samples (Debian
// opencv-doc: left01..14.jpg / right01..14.jpg, 9x6 inner corners). Mono is checked against the
// calibration OpenCV's own sample wrote for the same left images (left_intrinsics.yml), stereo
// against physical plausibility and the rectification's own promise (corresponding corners on
// the same rectified row), the files by an independent reader (PyYAML). Bad input: unreadable
// images, mixed sizes, no board, too few views. Hand-eye on synthetic pose pairs with a known
// transform and noise.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "encircle/calibration/calibration.hpp"
#include "encircle/core/check.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/geometry/transform.hpp"
#include "encircle/test/errors.hpp"
#include "encircle/test/scratch_dir.hpp"

using namespace encircle::calibration;
using encircle::InvalidArgument;
using encircle::test::error_of;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const std::string kData = "/usr/share/doc/opencv-doc/examples/data/";
// The pairs OpenCV's stereo_calib sample lists (stereo_calib.xml): 01-09 and 11-14.
const int kPairs[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14};

std::string sample(const char* side, int i) {
  char name[32];
  std::snprintf(name, sizeof name, "%s%02d.jpg", side, i);
  return kData + name;
}

std::vector<std::string> samples(const char* side) {
  std::vector<std::string> v;
  for (int i : kPairs) v.push_back(sample(side, i));
  return v;
}

bool have_samples() {
  return fs::exists(sample("left", 1)) && fs::exists(sample("right", 14));
}

/// Each test's own folder (removed at the end).
class ScratchDir : public encircle::test::ScratchDir {
 public:
  ScratchDir() : encircle::test::ScratchDir("encircle_calibration") {}
};

Board sample_board() {
  return parse_board("9x6", 0.025);  // left_intrinsics.yml: square_size 0.025
}

}  // namespace

TEST(CalibrateMono, OpenCvSampleMatchesOpenCvsOwnCalibration) {
  if (!have_samples()) GTEST_SKIP() << "opencv-doc is not installed";
  MonoOptions o;
  o.board = sample_board();
  o.fix_aspect_ratio = true;  // left_intrinsics.yml: flags 2 = CALIB_FIX_ASPECT_RATIO
  const MonoResult r = calibrate_mono(samples("left"), o);
  EXPECT_EQ(r.views.size(), 13u);
  EXPECT_TRUE(r.skipped.empty());
  // OpenCV's published result for these images (left_intrinsics.yml, 13 frames): fx = fy =
  // 535.9, cx 342.3, cy 235.6, k1 -0.266, RMS 0.393 px.
  const auto& c = r.camera;
  EXPECT_NEAR(c.fx_px(), 535.92, 0.01 * 535.92);
  EXPECT_DOUBLE_EQ(c.fx_px(), c.fy_px());
  EXPECT_NEAR(c.cx_px(), 342.28, 3.0);
  EXPECT_NEAR(c.cy_px(), 235.57, 3.0);
  EXPECT_NEAR(c.d[0], -0.266, 0.03);
  EXPECT_NEAR(r.rms_px, 0.393, 0.1);
  EXPECT_EQ(c.width_px, 640);
  EXPECT_EQ(c.height_px, 480);
  for (const auto& v : r.views) {
    EXPECT_GT(v.rms_px, 0.0) << v.path;
    EXPECT_LT(v.rms_px, 1.5) << v.path;
  }
  // The file is readable by the project's own reader, and the same model.
  ScratchDir dir;
  std::ofstream(dir.str("left.yaml")) << encircle::geometry::calibration_to_yaml(c);
  EXPECT_EQ(encircle::geometry::load_calibration(dir.str("left.yaml")), c);
}

TEST(CalibrateStereo, OpenCvSamplePairIsPlausibleAndRectifiesRows) {
  if (!have_samples()) GTEST_SKIP() << "opencv-doc is not installed";
  StereoOptions o;
  o.board = sample_board();
  const StereoResult r = calibrate_stereo(samples("left"), samples("right"), o);
  EXPECT_EQ(r.info.images_used, 13);
  EXPECT_TRUE(r.skipped.empty());
  ASSERT_NO_THROW(r.pair.validate());
  // Physically: the right camera to the right (T.x < 0), nearly parallel, a few cm apart (with
  // 25 mm squares); sub-pixel reprojection.
  const Eigen::Vector3d T = r.info.extrinsics.t_right_left_m;
  EXPECT_LT(T.x(), 0.0);
  EXPECT_GT(r.info.baseline_m, 0.03);
  EXPECT_LT(r.info.baseline_m, 0.20);
  EXPECT_LT(std::abs(T.y()), 0.1 * r.info.baseline_m);
  EXPECT_LT(std::abs(T.z()), 0.1 * r.info.baseline_m);
  const double angle_deg = Eigen::AngleAxisd(r.info.extrinsics.r_right_left).angle() * 180.0 / M_PI;
  EXPECT_LT(angle_deg, 5.0);
  EXPECT_LT(r.info.rms_left_px, 0.6);
  EXPECT_LT(r.info.rms_right_px, 0.6);
  EXPECT_LT(r.info.rms_stereo_px, 1.0);
  EXPECT_EQ(r.views.size(), 13u);
  EXPECT_DOUBLE_EQ(r.pair.baseline_m(), r.info.baseline_m);
  // The rectification's promise on the real images: a board corner is on the same rectified row
  // in both images.
  double sum = 0, worst = 0;
  std::vector<double> dys;
  int n = 0;
  cv::Size size;
  for (int i : kPairs) {
    std::vector<cv::Point2f> cl, cr;
    const cv::Mat l = cv::imread(sample("left", i), cv::IMREAD_GRAYSCALE);
    const cv::Mat rr = cv::imread(sample("right", i), cv::IMREAD_GRAYSCALE);
    ASSERT_TRUE(cv::findChessboardCorners(l, {9, 6}, cl));
    ASSERT_TRUE(cv::findChessboardCorners(rr, {9, 6}, cr));
    const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
    cv::cornerSubPix(l, cl, {11, 11}, {-1, -1}, crit);
    cv::cornerSubPix(rr, cr, {11, 11}, {-1, -1}, crit);
    for (std::size_t k = 0; k < cl.size(); ++k) {
      const auto a = r.pair.left.rectify_px({cl[k].x, cl[k].y});
      const auto b = r.pair.right.rectify_px({cr[k].x, cr[k].y});
      ASSERT_TRUE(a && b);
      const double dy = std::abs(a->y() - b->y());
      sum += dy;
      worst = std::max(worst, dy);
      dys.push_back(dy);
      ++n;
    }
  }
  // A few corners at the board's edge (the first column of pairs 2 and 5) are detected a few
  // pixels off in one image; the bulk is what rectification promises.
  std::sort(dys.begin(), dys.end());
  const double p95 = dys[dys.size() * 95 / 100];
  EXPECT_LT(sum / n, 0.3) << "mean rectified row difference, px";
  EXPECT_LT(p95, 0.5) << "95th percentile of the rectified row difference, px";
  std::printf(
      "opencv-doc stereo sample: T = (%.5f, %.5f, %.5f) m, baseline %.5f m, rotation "
      "%.3f deg, RMS left %.4f right %.4f stereo %.4f px; rectified f %.2f px; "
      "row difference mean %.4f, 95th percentile %.4f, worst %.4f px over %d corners\n",
      T.x(), T.y(), T.z(), r.info.baseline_m, angle_deg, r.info.rms_left_px, r.info.rms_right_px,
      r.info.rms_stereo_px, r.pair.rectified().f_px, sum / n, p95, worst, n);

  // The board's pose from each camera (solvePnP, the hand-eye stations' other half) agrees with
  // the extrinsics: T_right_board = [R | T] T_left_board.
  for (int i : {1, 4, 11}) {
    const BoardPose pl = board_pose(sample("left", i), r.pair.left, o.board);
    const BoardPose pr = board_pose(sample("right", i), r.pair.right, o.board);
    EXPECT_LT(pl.rms_px, 0.6) << i;
    EXPECT_LT(pr.rms_px, 0.6) << i;
    Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
    E.linear() = r.info.extrinsics.r_right_left;
    E.translation() = r.info.extrinsics.t_right_left_m;
    const Eigen::Isometry3d predicted = E * pl.T_camera_board;
    const double dt = (predicted.translation() - pr.T_camera_board.translation()).norm();
    const double da =
        Eigen::AngleAxisd(predicted.linear().transpose() * pr.T_camera_board.linear()).angle() *
        180.0 / M_PI;
    EXPECT_LT(dt, 0.003) << i;
    EXPECT_LT(da, 1.0) << i;
    std::printf(
        "pair %02d: board at %.3f m, RMS %.3f | %.3f px; right pose from the left and the "
        "extrinsics off by %.2f mm, %.3f deg\n",
        i, pl.T_camera_board.translation().norm(), pl.rms_px, pr.rms_px, dt * 1e3, da);
  }
  EXPECT_THAT(
      error_of<CalibrationFailure>([&] { board_pose(kData + "baboon.jpg", r.pair.left, o.board); }),
      HasSubstr("baboon.jpg: size 512x512 differs from the calibration's 640x480"));

  // The files: our reader gives the same pair back, and an independent reader (PyYAML, the ROS
  // camera_info shape) accepts them.
  ScratchDir dir;
  write_stereo(r, dir.str("cal"));
  const auto back = encircle::geometry::load_stereo_pair(
      dir.str("cal/left.yaml"), dir.str("cal/right.yaml"), dir.str("cal/stereo.yaml"));
  EXPECT_EQ(back.left, r.pair.left);
  EXPECT_EQ(back.right, r.pair.right);
  const std::string check = "python3 " + std::string(ENCIRCLE_SOURCE_DIR) +
                            "/tests/calibration/check_calibration_files.py " + dir.str("cal");
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
  // The independent reader catches a wrong shape (so its pass above means something).
  std::string text;
  {
    std::ifstream in(dir.str("cal/left.yaml"));
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto at = text.find("  cols: 4\n");  // the projection matrix, the only 3x4
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, 10, "  cols: 3\n");
  std::ofstream(dir.str("cal/left.yaml")) << text;
  EXPECT_NE(std::system((check + " > /dev/null").c_str()), 0);
}

TEST(CalibrateBadInput, UnreadableMixedSizesNoBoardAreNamedAndSkipped) {
  if (!have_samples()) GTEST_SKIP() << "opencv-doc is not installed";
  ScratchDir dir;
  const std::string garbage = dir.str("garbage.jpg");
  std::ofstream(garbage) << "not an image";
  const std::string small = dir.str("small.jpg");
  cv::Mat img = cv::imread(sample("left", 1));
  cv::Mat half;
  cv::resize(img, half, {320, 240});
  cv::imwrite(small, half);
  const std::string no_board = kData + "baboon.jpg";  // 512x512: a size mismatch first
  const std::string no_board_640 = dir.str("blank.png");
  cv::imwrite(no_board_640, cv::Mat(480, 640, CV_8UC3, cv::Scalar(128, 128, 128)));
  const std::string missing = dir.str("missing.jpg");
  std::vector<std::string> images = samples("left");
  images.insert(images.begin() + 2, {garbage, small, no_board_640, missing});
  MonoOptions o;
  o.board = sample_board();
  const MonoResult r = calibrate_mono(images, o);
  EXPECT_EQ(r.views.size(), 13u);
  ASSERT_EQ(r.skipped.size(), 4u);
  EXPECT_EQ(r.skipped[0].path, garbage);
  EXPECT_EQ(r.skipped[0].reason, "cannot be read as an image");
  EXPECT_EQ(r.skipped[1].path, small);
  EXPECT_EQ(r.skipped[1].reason, "size 320x240 differs from the first image's 640x480");
  EXPECT_EQ(r.skipped[2].path, no_board_640);
  EXPECT_EQ(r.skipped[2].reason, "no 9x6 chessboard found");
  EXPECT_EQ(r.skipped[3].reason, "does not exist");

  // Too few views: a clear error listing what was skipped.
  o.min_views = 5;
  const std::string e = error_of<CalibrationFailure>([&] {
    calibrate_mono({sample("left", 1), sample("left", 2), no_board_640, no_board}, o);
  });
  EXPECT_THAT(e, HasSubstr("2 usable images of 4, at least 5 needed"));
  EXPECT_THAT(e, HasSubstr(no_board_640 + ": no 9x6 chessboard found"));
  EXPECT_THAT(e, HasSubstr(no_board + ": size 512x512 differs from the first image's 640x480"));

  // Stereo: unequal lists, and a pair skipped when either image is.
  StereoOptions so;
  so.board = sample_board();
  EXPECT_THAT(error_of<InvalidArgument>(
                  [&] { calibrate_stereo(samples("left"), {sample("right", 1)}, so); }),
              HasSubstr("--left gives 13 images and --right 1"));
  auto left = samples("left"), right = samples("right");
  right[0] = no_board_640;
  const StereoResult sr = calibrate_stereo(left, right, so);
  EXPECT_EQ(sr.info.images_used, 12);
  ASSERT_EQ(sr.skipped.size(), 2u);
  EXPECT_EQ(sr.skipped[0].path, no_board_640);
  EXPECT_EQ(sr.skipped[1].path, left[0]);
  EXPECT_THAT(sr.skipped[1].reason, HasSubstr("its pair " + no_board_640 + " is unusable"));
  // Left and right swapped: not a valid pair, said so.
  EXPECT_THAT(error_of<CalibrationFailure>(
                  [&] { calibrate_stereo(samples("right"), samples("left"), so); }),
              HasSubstr("left and right swapped?"));
}

TEST(CalibrateArguments, BoardAndGlobs) {
  const Board b = parse_board("9x6", 0.025);
  EXPECT_EQ(b.cols, 9);
  EXPECT_EQ(b.rows, 6);
  EXPECT_THAT(error_of<InvalidArgument>([] { parse_board("9", 0.025); }),
              HasSubstr("--board '9': expected COLSxROWS"));
  EXPECT_THAT(error_of<InvalidArgument>([] { parse_board("9x-6", 0.025); }),
              HasSubstr("expected COLSxROWS"));
  EXPECT_THAT(error_of<InvalidArgument>([] { parse_board("9x6", 0.0); }),
              HasSubstr("--square 0: the side of one square in metres"));
  EXPECT_THAT(error_of<InvalidArgument>([] { parse_board("6x6", 0.02); }),
              HasSubstr("a square board's orientation is ambiguous"));
  EXPECT_THAT(error_of<InvalidArgument>([] { parse_board("1x6", 0.02); }),
              HasSubstr("needs at least 2x2"));
  ScratchDir dir;
  for (const char* n : {"a10.png", "a2.png", "a1.png", "b1.png"}) std::ofstream(dir.str(n)) << "x";
  const auto v = expand_images({dir.str("a*.png"), dir.str("b1.png")});
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0], dir.str("a1.png"));
  EXPECT_EQ(v[1], dir.str("a2.png"));
  EXPECT_EQ(v[2], dir.str("a10.png"));
  EXPECT_EQ(v[3], dir.str("b1.png"));
  EXPECT_THAT(error_of<InvalidArgument>([&] { expand_images({dir.str("z*.png")}); }),
              HasSubstr("z*.png' matches no file"));
}

// ------------------------------------------------------------------------------- hand-eye
namespace {

Eigen::Isometry3d pose(double x, double y, double z, double roll, double pitch, double yaw) {
  const double v[6] = {x, y, z, roll, pitch, yaw};
  return encircle::geometry::isometry_from_xyz_rpy(v);
}

// The body moved around a board fixed in world; the board seen from the camera X = T_body_camera
// (optionally with noise on the board pose: what solvePnP would give).
std::vector<PosePair> synthetic_pairs(const Eigen::Isometry3d& X, int n, double noise_m,
                                      double noise_rad, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Isometry3d T_world_board = pose(2.0, 0.5, 0.8, M_PI / 2, 0.0, -M_PI / 2);
  std::vector<PosePair> out;
  for (int i = 0; i < n; ++i) {
    PosePair p;
    p.T_world_body = pose(0.5 * u(rng), 0.5 * u(rng), 0.3 + 0.2 * u(rng), 0.3 * u(rng),
                          0.3 * u(rng), 0.5 * u(rng));
    Eigen::Isometry3d board = (p.T_world_body * X).inverse() * T_world_board;
    if (noise_m > 0) {
      board.translation() += noise_m * Eigen::Vector3d(g(rng), g(rng), g(rng));
      const Eigen::Vector3d w = noise_rad * Eigen::Vector3d(g(rng), g(rng), g(rng));
      board.linear() =
          Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * board.linear();
    }
    p.T_camera_board = board;
    out.push_back(p);
  }
  return out;
}

double angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

}  // namespace

TEST(CalibrateHandEye, RecoversAKnownTransform) {
  // Seed 001 §7: the optical centre a few cm from the body's origin, turned about 1° — here
  // 12 cm ahead, 3 cm left, 8 cm up, looking forward (optical z = body x) and tilted 1°.
  const Eigen::Isometry3d X = pose(0.12, 0.03, 0.08, -M_PI / 2 + 0.0175, 0.01, -M_PI / 2 - 0.02);
  for (const char* method : {"tsai", "park", "horaud", "andreff", "daniilidis"}) {
    HandEyeOptions o;
    o.method = method;
    const HandEyeResult exact = calibrate_hand_eye(synthetic_pairs(X, 20, 0, 0, 1), o);
    EXPECT_LT((exact.T_body_camera.translation() - X.translation()).norm(), 1e-6) << method;
    EXPECT_LT(angle_deg(exact.T_body_camera.linear(), X.linear()), 1e-4) << method;
    EXPECT_LT(exact.translation_rms_m, 1e-6) << method;
    // With board-pose noise of 1 mm and 0.1° (a good solvePnP): within 5 mm and 0.3°.
    const HandEyeResult noisy =
        calibrate_hand_eye(synthetic_pairs(X, 30, 1e-3, 0.1 * M_PI / 180, 2), o);
    EXPECT_LT((noisy.T_body_camera.translation() - X.translation()).norm(), 5e-3) << method;
    EXPECT_LT(angle_deg(noisy.T_body_camera.linear(), X.linear()), 0.3) << method;
    EXPECT_GT(noisy.translation_rms_m, 1e-4) << method;  // the noise shows in the residual
    EXPECT_EQ(noisy.pairs_used, 30);
  }
}

TEST(CalibrateHandEye, OutputIsTheOffsetMocapAndStereoTargetTake) {
  const Eigen::Isometry3d X = pose(0.12, 0.03, 0.08, -M_PI / 2 + 0.0175, 0.01, -M_PI / 2 - 0.02);
  HandEyeOptions o;
  const HandEyeResult r = calibrate_hand_eye(synthetic_pairs(X, 20, 0, 0, 3), o);
  // A rectified rig 0.2 m wide whose left camera is the calibrated one.
  encircle::geometry::StereoPair pair;
  pair.left = encircle::geometry::CameraModel::pinhole(640, 480, 700, 700, 319.5, 239.5);
  pair.right = pair.left;
  pair.right.p[3] = -700 * 0.2;
  const std::string text = hand_eye_to_yaml(r, o, &pair);
  const YAML::Node doc = YAML::Load(text);
  std::vector<double> cam, rig;
  for (const auto& v : doc["camera_offset"]) cam.push_back(v.as<double>());
  for (const auto& v : doc["rig_offset"]) rig.push_back(v.as<double>());
  ASSERT_EQ(cam.size(), 6u);
  ASSERT_EQ(rig.size(), 6u);
  // Back through the manifests' own conversion (geometry::isometry_from_xyz_rpy).
  const Eigen::Isometry3d C = encircle::geometry::isometry_from_xyz_rpy(cam);
  EXPECT_LT((C.matrix() - X.matrix()).cwiseAbs().maxCoeff(), 1e-6);
  // The rig frame is 0.1 m along the camera's x from the left camera.
  const Eigen::Isometry3d R = encircle::geometry::isometry_from_xyz_rpy(rig);
  EXPECT_LT((R.translation() - X * Eigen::Vector3d(0.1, 0, 0)).norm(), 1e-6);
  EXPECT_LT(angle_deg(R.linear(), X.linear()), 1e-4);
  EXPECT_EQ(doc["method"].as<std::string>(), "tsai");
  EXPECT_EQ(doc["pairs_used"].as<int>(), 20);
}

TEST(CalibrateHandEye, BadInput) {
  const Eigen::Isometry3d X = pose(0.1, 0, 0, 0, 0, 0);
  HandEyeOptions o;
  EXPECT_THAT(
      error_of<CalibrationFailure>([&] { calibrate_hand_eye(synthetic_pairs(X, 2, 0, 0, 1), o); }),
      HasSubstr("2 pose pairs, at least 3 needed"));
  auto pairs = synthetic_pairs(X, 5, 0, 0, 1);
  pairs[3].T_world_body.translation().x() = NAN;
  EXPECT_THAT(error_of<InvalidArgument>([&] { calibrate_hand_eye(pairs, o); }),
              HasSubstr("hand-eye pair 4: the body pose is not finite"));
  pairs = synthetic_pairs(X, 5, 0, 0, 1);
  pairs[1].T_camera_board.linear() *= 2.0;
  EXPECT_THAT(error_of<InvalidArgument>([&] { calibrate_hand_eye(pairs, o); }),
              HasSubstr("hand-eye pair 2: the board pose is not a rotation"));
  o.method = "magic";
  EXPECT_THAT(
      error_of<InvalidArgument>([&] { calibrate_hand_eye(synthetic_pairs(X, 5, 0, 0, 1), o); }),
      HasSubstr("--method 'magic'"));
}

TEST(CalibrateHandEye, PoseCsv) {
  ScratchDir dir;
  const std::string header =
      "stamp,body_x,body_y,body_z,body_qx,body_qy,body_qz,body_qw,board_x,board_y,board_z,"
      "board_qx,board_qy,board_qz,board_qw\n";
  const std::string good = dir.str("poses.csv");
  std::ofstream(good) << "# mocap + solvePnP\n"
                      << header
                      << "1.0,1,2,3,0,0,0,1,0.1,0.2,2.0,0,0,0.7071067811865476,0.7071067811865476\n"
                      << "\n2.0,0,0,0,0,0,0,1,0,0,1,0,0,0,1\n";
  const auto pairs = load_pose_pairs_csv(good);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].T_world_body.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(pairs[0].T_camera_board.linear()(1, 0), 1.0, 1e-12);  // 90° about z
  EXPECT_EQ(pairs[1].T_camera_board.translation(), Eigen::Vector3d(0, 0, 1));
  auto bad = [&](const std::string& body) {
    const std::string p = dir.str("bad.csv");
    std::ofstream(p) << body;
    return error_of<InvalidArgument>([&] { load_pose_pairs_csv(p); });
  };
  EXPECT_THAT(bad("body_x,body_y\n"), HasSubstr("bad.csv:1: the header has no column 'body_z'"));
  EXPECT_THAT(bad(header + "1,1,2,3,0,0,0,1,0,0,x,0,0,0,1\n"),
              HasSubstr("bad.csv:2: board_z = 'x' is not a finite number"));
  EXPECT_THAT(bad(header + "1,1,2,3,0,0,0,2,0,0,1,0,0,0,1\n"),
              HasSubstr("bad.csv:2: the body quaternion has norm 2, not 1"));
  EXPECT_THAT(bad(header + "1,1,2\n"), HasSubstr("bad.csv:2: column 'body_z' is missing"));
  EXPECT_THAT(bad(""), HasSubstr("has no header line"));
}
