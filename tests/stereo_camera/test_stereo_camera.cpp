// The stereo_camera core (no DDS): two image folders paired by stamp and rectified with a stereo
// calibration — a rendered rectified pair, un-rectified through a known calibration, comes back;
// pass-through; pairing within and beyond the stamp tolerance; a lost side degraded and
// recovered; bad calibrations and sizes named.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "encircle/camera/jpeg.hpp"
#include "encircle/core/check.hpp"
#include "encircle/stereo_camera/stereo_camera.hpp"
#include "encircle/test/errors.hpp"
#include "encircle/test/stereo_rig.hpp"

using namespace encircle;
using namespace encircle::stereo_camera;
using namespace std::chrono_literals;
using ::testing::HasSubstr;

namespace {

StereoCameraOptions folders(const std::string& left, const std::string& right, double fps = 10) {
  StereoCameraOptions o;
  for (auto* c : {&o.left, &o.right}) {
    c->source.kind = camera::SourceKind::kImageFolder;
    c->source.fps = fps;
    c->reconnect_period_s = 0.2;
  }
  o.left.source.path = left;
  o.right.source.path = right;
  o.jpeg_quality = 95;
  return o;
}

// A rendered rectified pair of the rig with two balls and a marker.
test::RenderedPair scene(const geometry::StereoPair& pair) {
  test::RenderBall red;
  red.centre_rig_m = {0.15, 0.05, 2.0};
  test::RenderBall green;
  green.centre_rig_m = {-0.3, -0.1, 2.5};
  green.bgr = {40, 200, 40};
  test::RenderMarker m;
  m.id = 4;
  m.centre_rig_m = {0.0, 0.2, 1.8};
  return test::render_pair(test::render_options_of(pair), {red, green}, {m});
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b, int border) {
  const cv::Rect roi(border, border, a.cols - 2 * border, a.rows - 2 * border);
  cv::Mat d;
  cv::absdiff(a(roi), b(roi), d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / 3.0;
}

Time t0() {
  return Time::from_seconds(1000.0);
}

}  // namespace

TEST(StereoCamera, RectifiesRawImagesBackToTheRectifiedPair) {
  const geometry::StereoPair pair = test::calibrated_stereo_rig();
  ASSERT_NO_THROW(pair.validate());
  const auto rendered = scene(pair);
  const cv::Mat raw_l = test::unrectify(rendered.left, pair.left);
  const cv::Mat raw_r = test::unrectify(rendered.right, pair.right);
  test::StereoScratch dir;
  StereoCamera cam(folders(dir.folder("left", {raw_l}), dir.folder("right", {raw_r})), pair,
                   [] { return t0(); });
  cam.open();
  const StereoPollResult r = cam.poll(t0());
  ASSERT_TRUE(r.frame.has_value());
  EXPECT_EQ(r.degraded, "");
  EXPECT_EQ(r.frame->stamp, t0());
  EXPECT_EQ(r.frame->skew_s, 0.0);
  // Back to the rendered rectified pair (two bilinear resamplings apart); the raw images are far
  // from it (so the comparison can fail).
  const double back_l = mean_abs_diff(r.frame->left, rendered.left, 24);
  const double back_r = mean_abs_diff(r.frame->right, rendered.right, 24);
  EXPECT_LT(back_l, 2.5);
  EXPECT_LT(back_r, 2.5);
  EXPECT_GT(mean_abs_diff(raw_l, rendered.left, 24), 3.0 * back_l);
  EXPECT_GT(mean_abs_diff(raw_r, rendered.right, 24), 3.0 * back_r);
  std::printf("rectified back: mean |difference| left %.2f, right %.2f DN (raw: %.2f, %.2f)\n",
              back_l, back_r, mean_abs_diff(raw_l, rendered.left, 24),
              mean_abs_diff(raw_r, rendered.right, 24));
  // The JPEGs are the rectified images.
  const cv::Mat jl = camera::decode_image(r.frame->left_jpeg);
  EXPECT_LT(mean_abs_diff(jl, r.frame->left, 0), 2.0);
  EXPECT_EQ(cam.stats().pairs, 1u);
  // The published models: the rectified pair's, R = I, no distortion, the right P[3] = -f b.
  const auto ml = cam.published_model(geometry::StereoSide::kLeft);
  const auto mr = cam.published_model(geometry::StereoSide::kRight);
  EXPECT_FALSE(ml.has_distortion());
  EXPECT_EQ(mr.p, pair.right.p);
  EXPECT_NEAR(-mr.p[3] / mr.p[0], 0.2000125, 1e-6);  // |(-0.2, 0.002, 0.001)|
}

TEST(StereoCamera, PassesRectifiedInputsThrough) {
  geometry::StereoPair pair;
  pair.left = geometry::CameraModel::pinhole(640, 480, 700, 700, 319.5, 239.5);
  pair.right = pair.left;
  pair.right.p[3] = -140.0;
  test::RenderedPairOptions ro;
  const auto rendered = test::render_pair(ro, {test::RenderBall{}});
  test::StereoScratch dir;
  StereoCameraOptions o =
      folders(dir.folder("left", {rendered.left}), dir.folder("right", {rendered.right}));
  o.rectify = false;
  StereoCamera cam(o, pair, [] { return t0(); });
  cam.open();
  const StereoPollResult r = cam.poll(t0());
  ASSERT_TRUE(r.frame.has_value());
  const cv::Mat in_l = cv::imread(dir.str("left/frame_000.png"));
  const cv::Mat in_r = cv::imread(dir.str("right/frame_000.png"));
  EXPECT_EQ(cv::norm(r.frame->left, in_l, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(r.frame->right, in_r, cv::NORM_INF), 0.0);
}

TEST(StereoCamera, PairsWithinTheStampToleranceAndCountsTheRest) {
  const geometry::StereoPair pair = test::calibrated_stereo_rig();
  const auto rendered = scene(pair);
  test::StereoScratch dir;
  const std::string l = dir.folder("left", {rendered.left, rendered.left, rendered.left});
  const std::string r = dir.folder("right", {rendered.right, rendered.right, rendered.right});
  {
    // 4 ms apart, tolerance 10 ms: every frame pairs, with its skew.
    StereoCameraOptions o = folders(l, r);
    o.right.clock_offset_s = 0.004;
    StereoCamera cam(o, pair, [] { return t0(); });
    cam.open();
    for (int k = 0; k < 6; ++k) {
      const StereoPollResult p = cam.poll(t0() + k * 100ms);
      ASSERT_TRUE(p.frame.has_value()) << k;
      EXPECT_EQ(p.frame->stamp, t0() + k * 100ms);  // the left stamp
      EXPECT_NEAR(p.frame->skew_s, 0.004, 1e-9);
    }
    EXPECT_EQ(cam.stats().pairs, 6u);
    EXPECT_EQ(cam.stats().unpaired_left + cam.stats().unpaired_right, 0u);
  }
  {
    // 50 ms apart at 10 Hz: no frame has a partner within 10 ms; all dropped and counted.
    StereoCameraOptions o = folders(l, r);
    o.right.clock_offset_s = 0.05;
    StereoCamera cam(o, pair, [] { return t0(); });
    cam.open();
    for (int k = 0; k < 6; ++k) EXPECT_FALSE(cam.poll(t0() + k * 100ms).frame.has_value());
    EXPECT_EQ(cam.stats().pairs, 0u);
    EXPECT_GE(cam.stats().unpaired_left, 5u);
    EXPECT_GE(cam.stats().unpaired_right, 5u);
    // The same with a 60 ms tolerance pairs them.
    o.stamp_tolerance_s = 0.06;
    StereoCamera wide(o, pair, [] { return t0(); });
    wide.open();
    EXPECT_TRUE(wide.poll(t0()).frame.has_value());
  }
}

TEST(StereoCamera, ALostSideIsDegradedAndRecovers) {
  const geometry::StereoPair pair = test::calibrated_stereo_rig();
  const auto rendered = scene(pair);
  test::StereoScratch dir;
  const std::string l = dir.folder("left", {rendered.left});
  const std::string r = dir.folder("right", {rendered.right});
  StereoCameraOptions o = folders(l, r);
  o.max_queue = 3;
  StereoCamera cam(o, pair, [] { return t0(); });
  cam.open();
  ASSERT_TRUE(cam.poll(t0()).frame.has_value());
  std::filesystem::rename(r, r + ".away");  // the right camera is "unplugged"
  bool degraded = false;
  int k = 1;
  for (; k < 8; ++k) {
    const StereoPollResult p = cam.poll(t0() + k * 100ms);
    EXPECT_FALSE(p.frame.has_value());
    if (p.degraded == "right camera lost (re-opening)") degraded = true;
  }
  EXPECT_TRUE(degraded);
  EXPECT_EQ(cam.right_state(), camera::CameraState::kLost);
  // The left frames wait at most max_queue; the rest are dropped and counted.
  EXPECT_GE(cam.stats().unpaired_left, 3u);
  std::filesystem::rename(r + ".away", r);
  bool recovered = false;
  for (; k < 20 && !recovered; ++k) {
    const StereoPollResult p = cam.poll(t0() + k * 100ms);
    recovered = p.frame.has_value() && p.degraded.empty();
  }
  EXPECT_TRUE(recovered);
  EXPECT_GE(cam.right_stats().reopens, 1u);
}

TEST(StereoCamera, BadCalibrationAndSizesAreNamed) {
  geometry::StereoPair pair = test::calibrated_stereo_rig();
  const auto rendered = scene(pair);
  test::StereoScratch dir;
  const std::string l = dir.folder("left", {rendered.left});
  const std::string r = dir.folder("right", {rendered.right});
  geometry::StereoPair swapped{pair.right, pair.left, std::nullopt};
  EXPECT_THAT(test::error_of<InvalidArgument>([&] { StereoCamera(folders(l, r), swapped); }),
              HasSubstr("stereo_camera.calibration.left.p: Tx"));
  cv::Mat small;
  cv::resize(rendered.right, small, {320, 240});
  const std::string rs = dir.folder("right_small", {small});
  StereoCamera cam(folders(l, rs), pair, [] { return t0(); });
  EXPECT_THAT(test::error_of<camera::CameraError>([&] { cam.open(); }),
              HasSubstr("right: image folder '" + rs +
                        "' (1 images) delivers 320x240 frames but the calibration is for 640x480"));
  StereoCameraOptions bad = folders(l, r);
  bad.stamp_tolerance_s = -1;
  EXPECT_THAT(test::error_of<InvalidArgument>([&] { StereoCamera(bad, pair); }),
              HasSubstr("stereo_camera.stamp_tolerance_s = -1: must be >= 0"));
}
