// geometry::StereoPair: a pair from a stereo calibration (cv::stereoRectify of known cameras and
// extrinsics) and from rectified CameraInfos; its rectified intrinsics, derived extrinsics and
// rectification maps checked against hand-worked geometry; every validate() rule; stereo.yaml's
// round trip and its bad files; RectifiedStereo's in-view test hand-worked.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "encircle/core/check.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/geometry/stereo_pair.hpp"
#include "encircle/test/errors.hpp"
#include "encircle/test/scratch_dir.hpp"
#include "encircle/test/stereo_rig.hpp"

using namespace encircle::geometry;
using encircle::InvalidArgument;
using encircle::test::error_of;
using ::testing::HasSubstr;

namespace {

// Two distorted 640x480 cameras 0.12 m apart, the right one turned 2° about y and 0.5° about x
// (a real rig is never exactly parallel), rectified by cv::stereoRectify.
StereoPair calibrated_pair() {
  encircle::test::StereoRigSpec spec;
  spec.left = {540.0, 538.0, 322.0, 236.0, {-0.27, 0.08, 0.001, -0.0005, -0.01}};
  spec.right = {545.0, 544.0, 318.0, 242.0, {-0.25, 0.06, -0.0008, 0.0004, 0.0}};
  spec.yaw_rad = 0.035;
  spec.pitch_rad = 0.009;
  spec.t_right_left_m = {-0.12, 0.002, 0.003};
  return encircle::test::calibrated_stereo_rig(spec);
}

// An already rectified pair as a simulator publishes it: K = P's 3x3, no distortion, R = I.
StereoPair rectified_pair(double f = 700, double b = 0.2) {
  StereoPair p;
  p.left = CameraModel::pinhole(640, 480, f, f, 319.5, 239.5);
  p.right = p.left;
  p.right.p[3] = -f * b;
  return p;
}

}  // namespace

TEST(StereoPair, FromCalibrationRectifiedIntrinsicsAndExtrinsics) {
  const StereoPair pair = calibrated_pair();
  EXPECT_NO_THROW(pair.validate());
  // stereoRectify keeps the length of T: the baseline is |T|.
  EXPECT_NEAR(pair.baseline_m(), pair.extrinsics->t_right_left_m.norm(), 1e-12);
  const RectifiedStereo r = pair.rectified();
  EXPECT_EQ(r.f_px, pair.left.p[0]);
  EXPECT_EQ(r.cx_px, pair.left.p[2]);
  EXPECT_EQ(r.cy_px, pair.left.p[6]);
  EXPECT_EQ(r.width_px, 640);
  EXPECT_EQ(r.height_px, 480);
  EXPECT_NO_THROW(r.validate());
  // R and P alone give back the calibration's extrinsics.
  const StereoExtrinsics d = pair.derived_extrinsics();
  EXPECT_LT((d.r_right_left - pair.extrinsics->r_right_left).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((d.t_right_left_m - pair.extrinsics->t_right_left_m).norm(), 1e-12);
  EXPECT_FALSE(pair.is_rectified());
  // Without stereo.yaml the pair is as valid.
  StereoPair no_extrinsics = pair;
  no_extrinsics.extrinsics.reset();
  EXPECT_NO_THROW(no_extrinsics.validate());
}

TEST(StereoPair, RectifiedPointsShareTheirRowAndTriangulate) {
  const StereoPair pair = calibrated_pair();
  const RectifiedStereo r = pair.rectified();
  const StereoExtrinsics& e = *pair.extrinsics;
  for (const Eigen::Vector3d& X : {Eigen::Vector3d(0.3, -0.2, 2.0), Eigen::Vector3d(-0.5, 0.3, 3.5),
                                   Eigen::Vector3d(0.05, 0.1, 1.2)}) {
    // Raw pixels through each lens, then rectified.
    const auto ul = pair.left.rectify_px(pair.left.project(X));
    const auto ur =
        pair.right.rectify_px(pair.right.project(e.r_right_left * X + e.t_right_left_m));
    ASSERT_TRUE(ul && ur);
    EXPECT_NEAR(ul->y(), ur->y(), 1e-6) << "rectified rows differ";
    // Seed 001 §9 on the rectified pair: z = b f / d, in the rectified left frame.
    const double disparity = ul->x() - ur->x();
    const Eigen::Vector3d X_rect = pair.left.rectification_matrix() * X;
    EXPECT_NEAR(r.baseline_m * r.f_px / disparity, X_rect.z(), 1e-6);
  }
}

TEST(StereoPair, RectificationMapSamplesTheRawPixelOfEachRectifiedPixel) {
  const StereoPair pair = calibrated_pair();
  for (StereoSide side : {StereoSide::kLeft, StereoSide::kRight}) {
    const CameraModel& c = side == StereoSide::kLeft ? pair.left : pair.right;
    const RectificationMap m = pair.rectification_map(side);
    ASSERT_EQ(m.width_px, 640);
    ASSERT_EQ(m.height_px, 480);
    ASSERT_EQ(m.x_px.size(), 640u * 480u);
    ASSERT_EQ(m.y_px.size(), 640u * 480u);
    // Hand-worked: the rectified pixel's ray (P's 3x3 inverse), back to the camera by Rᵀ,
    // through the lens (CameraModel::project).
    const Eigen::Matrix3d Kp = c.projection_matrix().leftCols<3>();
    for (const auto& [u, v] : {std::pair{0, 0}, {639, 479}, {320, 240}, {100, 400}, {600, 20}}) {
      const Eigen::Vector3d ray =
          c.rectification_matrix().transpose() * Kp.inverse() * Eigen::Vector3d(u, v, 1.0);
      const Eigen::Vector2d raw = c.project(ray);
      const std::size_t i = static_cast<std::size_t>(v) * 640 + static_cast<std::size_t>(u);
      EXPECT_NEAR(m.x_px[i], raw.x(), 2e-3) << u << "," << v;
      EXPECT_NEAR(m.y_px[i], raw.y(), 2e-3) << u << "," << v;
    }
  }
}

TEST(StereoPair, FromRectifiedCameraInfos) {
  const StereoPair pair = rectified_pair(700, 0.2);
  EXPECT_NO_THROW(pair.validate());
  EXPECT_TRUE(pair.is_rectified());
  EXPECT_DOUBLE_EQ(pair.baseline_m(), 0.2);
  const StereoExtrinsics e = pair.derived_extrinsics();
  EXPECT_TRUE(e.r_right_left.isIdentity(0.0));
  EXPECT_DOUBLE_EQ(e.t_right_left_m.x(), -0.2);
  EXPECT_EQ(e.t_right_left_m.y(), 0.0);
  EXPECT_EQ(e.t_right_left_m.z(), 0.0);
  // The identity map: each rectified pixel samples itself.
  const RectificationMap m = pair.rectification_map(StereoSide::kRight);
  EXPECT_NEAR(m.x_px[479 * 640 + 17], 17.0f, 1e-4);
  EXPECT_NEAR(m.y_px[479 * 640 + 17], 479.0f, 1e-4);
  // The rectified models are the models themselves here.
  EXPECT_EQ(pair.rectified_model(StereoSide::kLeft), pair.left);
}

TEST(StereoPair, EveryRuleIsNamed) {
  {
    StereoPair p = rectified_pair();
    p.right.width_px = 800;
    p.right.k[2] = 399.5;
    p.right.p[2] = 319.5;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig: image sizes differ: left 640x480, right 800x480"));
  }
  {
    StereoPair p = rectified_pair();
    p.right.p[3] = 0.0;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig: zero baseline: right.p[3] = Tx = -f' b = 0"));
  }
  {
    StereoPair p = rectified_pair();
    p.right.p[3] = +140.0;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("left and right swapped?"));
  }
  {
    StereoPair p = rectified_pair();
    p.right.p[0] = 710.0;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig.right.p: fx' = p[0] = 710 differs from the left's 700"));
  }
  {
    StereoPair p = rectified_pair();
    p.left.p[5] = 690.0;
    p.right.p[5] = 690.0;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig.left.p: fy' = p[5] = 690 differs from fx' = p[0] = 700"));
  }
  {
    StereoPair p = rectified_pair();
    p.right.p[7] = 5.0;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig.right.p: Ty = p[7] = 5: must be 0"));
  }
  {
    StereoPair p = rectified_pair();
    p.left.k[0] = 0.0;  // a broken model: named under its side
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig.left.k: fx = k[0] = 0: focal length must be > 0"));
  }
  {
    StereoPair p = calibrated_pair();
    p.extrinsics->r_right_left(0, 0) = 1.5;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig.extrinsics.r_right_left: must be a rotation (R Rᵀ = I)"));
  }
  {
    StereoPair p = calibrated_pair();
    p.extrinsics->r_right_left = Eigen::Vector3d(1, -1, 1).asDiagonal();
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig.extrinsics.r_right_left: must be a rotation (det = +1), det = -1"));
  }
  {
    StereoPair p = calibrated_pair();
    p.extrinsics->t_right_left_m.setZero();
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig: zero baseline: extrinsics.t_right_left_m = (0, 0, 0)"));
  }
  {
    // Extrinsics of another calibration: 1 cm more baseline, and 1° more toe-in.
    StereoPair p = calibrated_pair();
    p.extrinsics->t_right_left_m.x() -= 0.01;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig: the rectification does not match the extrinsics: R_right T"));
    p = calibrated_pair();
    p.extrinsics->r_right_left =
        Eigen::AngleAxisd(0.017, Eigen::Vector3d::UnitY()) * p.extrinsics->r_right_left;
    EXPECT_THAT(error_of<InvalidArgument>([&] { p.validate("rig"); }),
                HasSubstr("rig: the rectification does not match the extrinsics: R_right R"));
  }
}

TEST(StereoPair, StereoYamlRoundTripAndFiles) {
  const StereoPair rig = calibrated_pair();
  StereoCalibrationInfo info;
  info.extrinsics = *rig.extrinsics;
  info.width_px = 640;
  info.height_px = 480;
  info.rms_left_px = 0.21;
  info.rms_right_px = 0.23;
  info.rms_stereo_px = 0.31;
  info.images_used = 12;
  info.board = "9x6";
  info.square_m = 0.025;
  const std::string text = stereo_calibration_to_yaml(info);
  const StereoCalibrationInfo back = parse_stereo_calibration(text, "stereo.yaml");
  EXPECT_EQ(back.extrinsics.r_right_left, info.extrinsics.r_right_left);  // 17 digits: exact
  EXPECT_EQ(back.extrinsics.t_right_left_m, info.extrinsics.t_right_left_m);
  EXPECT_DOUBLE_EQ(back.baseline_m, info.extrinsics.t_right_left_m.norm());
  EXPECT_EQ(back.rms_stereo_px, 0.31);
  EXPECT_EQ(back.images_used, 12);
  EXPECT_EQ(back.board, "9x6");
  EXPECT_EQ(back.square_m, 0.025);
  EXPECT_EQ(back.width_px, 640);

  encircle::test::ScratchDir dir("encircle_stereo_pair");
  const std::string l = dir.write("left.yaml", calibration_to_yaml(rig.left));
  const std::string r = dir.write("right.yaml", calibration_to_yaml(rig.right));
  const std::string s = dir.write("stereo.yaml", text);
  const StereoPair pair = load_stereo_pair(l, r, s);
  EXPECT_EQ(pair.left, rig.left);
  EXPECT_EQ(pair.right, rig.right);
  ASSERT_TRUE(pair.extrinsics.has_value());
  EXPECT_NEAR(pair.baseline_m(), 0.1200541, 1e-7);  // |(-0.12, 0.002, 0.003)|
  EXPECT_NO_THROW(load_stereo_pair(l, r));
  // Left and right given the wrong way round: named with the files.
  EXPECT_THAT(error_of<CalibrationError>([&] { load_stereo_pair(r, l); }),
              HasSubstr("stereo pair (" + r + ", " + l + "): stereo.left.p: Tx = p[3]"));
  EXPECT_THAT(error_of<CalibrationError>([&] { load_stereo_pair(l, r, s + ".missing"); }),
              HasSubstr("stereo.yaml.missing' does not exist"));
}

TEST(StereoPair, BadStereoYamlNamesLineAndKey) {
  const std::string R = "rotation: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n";
  const std::string T = "translation: {rows: 3, cols: 1, data: [-0.2, 0, 0]}\n";
  auto err = [](const std::string& text) {
    return error_of<CalibrationError>([&] { parse_stereo_calibration(text, "s.yaml"); });
  };
  EXPECT_NO_THROW(parse_stereo_calibration(R + T, "s.yaml"));
  EXPECT_EQ(err(T), "s.yaml: missing key 'rotation'");
  EXPECT_EQ(err(R), "s.yaml: missing key 'translation'");
  EXPECT_EQ(err("rotation: {rows: 2, cols: 3, data: [1, 0, 0, 0, 1, 0]}\n" + T),
            "s.yaml:1: rotation: must be 3x3, found 2x3");
  EXPECT_EQ(err("rotation: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 2]}\n" + T),
            "s.yaml:1: rotation: must be a rotation (R Rᵀ = I), |R Rᵀ - I| = 3");
  EXPECT_EQ(err(R + "translation: {rows: 3, cols: 1, data: [0, 0, 0]}\n"),
            "s.yaml:2: translation = (0, 0, 0): zero baseline");
  EXPECT_EQ(err(R + "translation: {rows: 3, cols: 1, data: [-0.2, .nan, 0]}\n"),
            "s.yaml:2: translation.data[1] = .nan: must be finite");
  EXPECT_EQ(err(R + "translation: {rows: 2, cols: 2, data: [1, 2, 3, 4]}\n"),
            "s.yaml:2: translation: must be 3x1, found 2x2");
  EXPECT_EQ(err(R + T + "baseline_m: 0.3\n"),
            "s.yaml:3: baseline_m = 0.3 differs from |translation| = 0.2 m");
  EXPECT_THAT(err("rotation: [1\n"), HasSubstr("s.yaml:"));
}

TEST(RectifiedStereo, InBothImagesHandWorked) {
  const RectifiedStereo r;  // f 700, c (319.5, 239.5), 640x480, b 0.2
  EXPECT_TRUE(r.in_both_images({0, 0, 2}));
  // x_L = 700 (x + 0.1) / z + 319.5: at z = 1, x = 0.356 → x_L = 638.7 (in), x = 0.358 → 640.1.
  EXPECT_TRUE(r.in_both_images({0.356, 0, 1}));
  EXPECT_FALSE(r.in_both_images({0.358, 0, 1}));
  // The right image's edge: x_R = 700 (x − 0.1) / z + 319.5 ≥ −0.5 ⇔ x ≥ −0.35714 at z = 1.
  EXPECT_TRUE(r.in_both_images({-0.357, 0, 1}));
  EXPECT_FALSE(r.in_both_images({-0.358, 0, 1}));
  // A margin of 20 px moves the edge in by 20 / 700 m at z = 1.
  EXPECT_FALSE(r.in_both_images({0.356, 0, 1}, 20.0));
  EXPECT_TRUE(r.in_both_images({0.356 - 0.03, 0, 1}, 20.0));
  EXPECT_FALSE(r.in_both_images({0, 0, -1}));
  EXPECT_FALSE(r.in_both_images({0, 0, 0}));
  EXPECT_FALSE(r.in_both_images({NAN, 0, 1}));
  RectifiedStereo bad;
  bad.f_px = 0;
  bad.baseline_m = NAN;
  const std::string e = error_of<InvalidArgument>([&] { bad.validate("rig"); });
  EXPECT_THAT(e, HasSubstr("rig.f_px = 0: must be > 0"));
  EXPECT_THAT(e, HasSubstr("rig.baseline_m = nan: must be > 0"));
}
