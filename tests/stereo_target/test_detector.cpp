// The stereo detector (seed 001 §8) on rendered rectified pairs (rendered_pair.hpp: ray-cast
// balls, exactly warped ArUco markers, sensor noise, JPEG) against the exact projections of the
// targets: centre accuracy per kind, the triangulated error at 3 m (the seed's abstract: < 1 cm
// from a single view), the same-row correspondence, no detection as a status, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "encircle/core/check.hpp"
#include "encircle/stereo/triangulation.hpp"
#include "encircle/stereo_target/detector.hpp"
#include "encircle/test/rendered_pair.hpp"

namespace encircle::stereo_target {
namespace {

using test::RenderBall;
using test::RenderedPairOptions;
using test::RenderMarker;

// Tolerances (measured, with margin; see docs/results.md "stereo_target detection noise").
constexpr double kBallCentreTolPx = 0.40;    // worst |centre error| per image, balls 1–4 m
constexpr double kMarkerCentreTolPx = 0.50;  // worst |centre error| per image, markers 1–4 m
constexpr double kErrorAt3mTolM = 0.01;      // seed 001 abstract: single view < 1 cm at 3 m

const cv::Vec3b kRed{40, 40, 210}, kGreen{50, 190, 40}, kBlue{200, 80, 30};

DetectorOptions three_balls() {
  DetectorOptions o;
  o.balls = {{"ball/red", {170, 10, 120, 255, 60, 255}, 0.04},
             {"ball/green", {45, 80, 120, 255, 60, 255}, 0.04},
             {"ball/blue", {105, 130, 120, 255, 60, 255}, 0.04}};
  return o;
}

PrincipalPoint pp_of(const RenderedPairOptions& r) {
  return {r.f_px, r.cx_px, r.cy_px};
}

const PairDetection* find(const PairResult& r, const std::string& id) {
  for (const auto& m : r.matched) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

TEST(Detector, BallsAtRandomPositionsAreFoundOnTheirRowsWithinTolerance) {
  RenderedPairOptions ro;
  StereoDetector det(three_balls());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> depth(1.0, 4.0), ang(-0.3, 0.3);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    ro.seed = 100 + static_cast<std::uint64_t>(trial);
    std::vector<RenderBall> balls;
    const cv::Vec3b colours[3] = {kRed, kGreen, kBlue};
    for (int k = 0; k < 3; ++k) {
      // Spread the three balls across the image so that they do not overlap, wholly inside both
      // images (a ball cut by the image border is not a circle: drawn again).
      for (;;) {
        const double z = depth(rng);
        const double ax = -0.35 + 0.35 * k + 0.1 * ang(rng);
        const Eigen::Vector3d c(z * std::tan(ax), z * std::tan(ang(rng)), z);
        const double margin = ro.f_px * 0.02 / z + 3.0;
        const Eigen::Vector2d l = test::project_left(ro, c), r = test::project_right(ro, c);
        if (std::min({l.x(), r.x(), l.y()}) < margin ||
            std::max(l.x(), r.x()) > ro.width - 1 - margin || l.y() > ro.height - 1 - margin) {
          continue;
        }
        balls.push_back({c, 0.02, colours[k]});
        break;
      }
    }
    const auto pair = test::render_pair(ro, balls);
    const PairResult r = det.detect(pair.left, pair.right, pp_of(ro));
    ASSERT_EQ(r.matched.size(), 3u) << "trial " << trial;
    EXPECT_TRUE(r.not_detected.empty());
    const char* ids[3] = {"ball/red", "ball/green", "ball/blue"};
    for (int k = 0; k < 3; ++k) {
      const auto* m = find(r, ids[k]);
      ASSERT_NE(m, nullptr) << ids[k] << " trial " << trial;
      EXPECT_EQ(m->kind, stereo::TargetKind::kBall);
      const double el =
          (m->left_px - test::project_left(ro, balls[static_cast<std::size_t>(k)].centre_rig_m))
              .norm();
      const double er =
          (m->right_px - test::project_right(ro, balls[static_cast<std::size_t>(k)].centre_rig_m))
              .norm();
      worst = std::max({worst, el, er});
      EXPECT_LT(el, kBallCentreTolPx) << ids[k] << " trial " << trial;
      EXPECT_LT(er, kBallCentreTolPx) << ids[k] << " trial " << trial;
      // Apparent diameter f·d/z (within 10 %).
      EXPECT_NEAR(m->size_px, ro.f_px * 0.04 / balls[static_cast<std::size_t>(k)].centre_rig_m.z(),
                  0.5 + 0.1 * ro.f_px * 0.04 / balls[static_cast<std::size_t>(k)].centre_rig_m.z());
    }
  }
  std::printf("balls 1-4 m: worst centre error %.3f px\n", worst);
}

// Near balls (1 m: 28 px across) over the image: found in both images everywhere (HoughCircles at
// dp 1 missed most of them, which the noise measurement showed).
TEST(Detector, NearBallsAreFoundAllOverTheImage) {
  RenderedPairOptions ro;
  StereoDetector det(three_balls());
  for (double x : {-0.3, -0.2, -0.1, 0.0, 0.1}) {
    for (double y : {-0.2, 0.0, 0.2}) {
      const Eigen::Vector3d c(x, y, 1.0);
      const auto pair = test::render_pair(ro, {{c, 0.02, kRed}});
      const PairResult r = det.detect(pair.left, pair.right, pp_of(ro));
      const auto* m = find(r, "ball/red");
      ASSERT_NE(m, nullptr) << "x " << x << " y " << y;
      EXPECT_LT((m->left_px - test::project_left(ro, c)).norm(), kBallCentreTolPx);
      EXPECT_LT((m->right_px - test::project_right(ro, c)).norm(), kBallCentreTolPx);
    }
  }
}

// Balls at 1.5 m (9.3 px radius) on raw images (no JPEG, a camera delivering BGR) at 40 sub-pixel
// phases of their centre: found in both images every time, at the centre. A disc centred between
// HoughCircles' accumulator cells splits its votes between them; before the retry on a grid moved
// by half a cell, 7 of these 80 images had no ball (and 9 of 80 without sensor noise).
TEST(Detector, BallsAreFoundAtEverySubPixelPhaseOfTheirCentre) {
  RenderedPairOptions ro;
  ro.jpeg_quality = 0;
  DetectorOptions o = three_balls();
  o.markers = false;
  StereoDetector det(o);
  for (const double noise : {1.5, 0.0}) {
    ro.noise_sigma_dn = noise;
    for (int i = 0; i < 40; ++i) {
      ro.seed = 100 + static_cast<std::uint64_t>(i);
      const double z = 1.5;
      // The left image centre steps by 0.025 px in x and 0.013 px in y.
      const Eigen::Vector3d c((0.025 * i) * z / ro.f_px - 0.05 * z, 0.013 * i * z / ro.f_px, z);
      const auto pair = test::render_pair(ro, {{c, 0.02, kRed}});
      const PairResult r = det.detect(pair.left, pair.right, pp_of(ro));
      const auto* m = find(r, "ball/red");
      ASSERT_NE(m, nullptr) << "phase " << i << ", noise " << noise;
      EXPECT_LT((m->left_px - test::project_left(ro, c)).norm(), kBallCentreTolPx) << i;
      EXPECT_LT((m->right_px - test::project_right(ro, c)).norm(), kBallCentreTolPx) << i;
    }
  }
}

TEST(Detector, MarkerCentresAreTheImagesOfTheSquaresCentres) {
  RenderedPairOptions ro;
  DetectorOptions o;
  o.marker_ids = {3, 7};
  StereoDetector det(o);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> depth(1.0, 4.0), yaw(-0.6, 0.6);
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    ro.seed = 200 + static_cast<std::uint64_t>(trial);
    const double z1 = depth(rng), z2 = depth(rng);
    std::vector<RenderMarker> markers = {
        {3, Eigen::Vector3d(-0.22 * z1, 0.05 * z1, z1), yaw(rng), 0.10},
        {7, Eigen::Vector3d(0.22 * z2, -0.05 * z2, z2), yaw(rng), 0.10}};
    const auto pair = test::render_pair(ro, {}, markers);
    const PairResult r = det.detect(pair.left, pair.right, pp_of(ro));
    ASSERT_EQ(r.matched.size(), 2u) << "trial " << trial;
    for (const auto& mk : markers) {
      const auto* m = find(r, "aruco/" + std::to_string(mk.id));
      ASSERT_NE(m, nullptr);
      EXPECT_EQ(m->kind, stereo::TargetKind::kMarker);
      const double el = (m->left_px - test::project_left(ro, mk.centre_rig_m)).norm();
      const double er = (m->right_px - test::project_right(ro, mk.centre_rig_m)).norm();
      worst = std::max({worst, el, er});
      EXPECT_LT(el, kMarkerCentreTolPx) << "trial " << trial;
      EXPECT_LT(er, kMarkerCentreTolPx) << "trial " << trial;
    }
  }
  std::printf("markers 1-4 m: worst centre error %.3f px\n", worst);
}

// One adaptive-threshold window (5 px, the default) finds markers from 0.8 m (70 px per side at
// f = 700 px, 12 px per cell) to 3 m (23 px, 4 px per cell), turned up to ±0.8 rad, at 4 DN of
// sensor noise, in both images.
TEST(Detector, MarkersAreFoundFromNearToFarWithOneThresholdWindow) {
  RenderedPairOptions ro;
  ro.noise_sigma_dn = 4.0;
  DetectorOptions o;
  o.marker_ids = {3, 7};
  StereoDetector det(o);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> yaw(-0.8, 0.8);
  for (const double z : {0.8, 1.5, 3.0}) {
    for (int trial = 0; trial < 4; ++trial) {
      ro.seed = 300 + static_cast<std::uint64_t>(trial);
      const std::vector<RenderMarker> markers = {
          {3, Eigen::Vector3d(-0.12 * z - 0.05, 0.05 * z, z), yaw(rng), 0.10},
          {7, Eigen::Vector3d(0.12 * z + 0.05, -0.05 * z, 1.05 * z), yaw(rng), 0.10}};
      const auto pair = test::render_pair(ro, {}, markers);
      const PairResult r = det.detect(pair.left, pair.right, pp_of(ro));
      EXPECT_EQ(r.matched.size(), 2u) << "z " << z << " m, trial " << trial;
      for (const auto& mk : markers) {
        const auto* m = find(r, "aruco/" + std::to_string(mk.id));
        if (m == nullptr) continue;
        EXPECT_LT((m->left_px - test::project_left(ro, mk.centre_rig_m)).norm(), kMarkerCentreTolPx)
            << "z " << z << " m, trial " << trial;
      }
    }
  }
}

// Seed 001's abstract: a single view locates a target within 1 cm at 3 m (the issue's
// single_view_error_at_3m_m: the mean error). A 40 mm ball and a 0.2 m marker (sim_camera's
// default side) 3 m ahead, triangulated from the detected pixels (stereo::triangulate), 40 pairs.
// Measured (f = 700 px, b = 0.2 m, noise 1.5 DN, JPEG 90): mean ball 5.7 mm, marker 4.2 mm,
// worst 13.5 mm.
TEST(Detector, SingleViewErrorAtThreeMetresIsUnderOneCentimetreOnAverage) {
  constexpr int kTrials = 40;
  constexpr double kWorstTolM = 0.02;
  RenderedPairOptions ro;
  StereoDetector det(three_balls());
  double sum_ball = 0.0, sum_marker = 0.0, worst = 0.0;
  for (int trial = 0; trial < kTrials; ++trial) {
    ro.seed = 300 + static_cast<std::uint64_t>(trial);
    const Eigen::Vector3d ball(-0.4 + 0.01 * trial, 0.1, 3.0),
        marker(0.4, -0.1 + 0.01 * trial, 3.0);
    const auto pair = test::render_pair(ro, {{ball, 0.02, kRed}}, {{5, marker, 0.2, 0.20}});
    const PairResult r = det.detect(pair.left, pair.right, pp_of(ro));
    for (const auto& [id, truth, sum] :
         {std::tuple<std::string, Eigen::Vector3d, double*>{"ball/red", ball, &sum_ball},
          {"aruco/5", marker, &sum_marker}}) {
      const auto* m = find(r, id);
      ASSERT_NE(m, nullptr) << id;
      const stereo::StereoPixels px{m->left_px.x() - ro.cx_px, m->right_px.x() - ro.cx_px,
                                    0.5 * (m->left_px.y() + m->right_px.y()) - ro.cy_px};
      const auto q = stereo::triangulate(px, ro.f_px, ro.baseline_m);
      ASSERT_TRUE(q.ok());
      const double e = (q.value - truth).norm();
      *sum += e;
      worst = std::max(worst, e);
      EXPECT_LT(e, kWorstTolM) << id << " trial " << trial;
    }
  }
  std::printf("single view at 3 m: mean error ball %.4f m, marker %.4f m; worst %.4f m\n",
              sum_ball / kTrials, sum_marker / kTrials, worst);
  EXPECT_LT(sum_ball / kTrials, kErrorAt3mTolM);
  EXPECT_LT(sum_marker / kTrials, kErrorAt3mTolM);
}

TEST(Detector, NothingInViewIsAStatusListingEveryConfiguredTarget) {
  RenderedPairOptions ro;
  DetectorOptions o = three_balls();
  o.marker_ids = {1};
  StereoDetector det(o);
  const auto pair = test::render_pair(ro, {});
  const PairResult r = det.detect(pair.left, pair.right, pp_of(ro));
  EXPECT_TRUE(r.matched.empty());
  EXPECT_EQ(r.unmatched, 0);
  EXPECT_EQ(r.not_detected,
            (std::vector<std::string>{"ball/red", "ball/green", "ball/blue", "aruco/1"}));
}

// Correspondence is constrained to the left detection's row: a red ball only in the right image
// on other rows (here: the left image shows it 40 px higher) is no match.
TEST(Detector, ABallOnAnotherRowOfTheRightImageIsNoMatch) {
  RenderedPairOptions ro;
  StereoDetector det(three_balls());
  const auto high = test::render_pair(ro, {{Eigen::Vector3d(0.0, -0.1, 2.0), 0.02, kRed}});
  const auto low = test::render_pair(ro, {{Eigen::Vector3d(0.0, 0.02, 2.0), 0.02, kRed}});
  const PairResult r = det.detect(high.left, low.right, pp_of(ro));
  EXPECT_EQ(find(r, "ball/red"), nullptr);
  EXPECT_EQ(r.unmatched, 1);
  EXPECT_NE(std::find(r.not_detected.begin(), r.not_detected.end(), "ball/red"),
            r.not_detected.end());
}

// A disc of the ball's colour that is not round (an elongated blob) is not taken for the ball.
TEST(Detector, ABlobThatIsNotACircleIsNotABall) {
  RenderedPairOptions ro;
  StereoDetector det(three_balls());
  auto pair = test::render_pair(ro, {});
  for (cv::Mat* img : {&pair.left, &pair.right}) {
    cv::ellipse(*img, cv::Point(320, 240), cv::Size(40, 6), 0, 0, 360, cv::Scalar(40, 40, 210),
                cv::FILLED);
  }
  const PairResult r = det.detect(pair.left, pair.right, pp_of(ro));
  EXPECT_EQ(find(r, "ball/red"), nullptr);
}

TEST(Detector, PairsOfDifferentSizesOrTypesAreInvalidArguments) {
  StereoDetector det(three_balls());
  const cv::Mat a(480, 640, CV_8UC3, cv::Scalar(0)), b(240, 320, CV_8UC3, cv::Scalar(0)),
      g(480, 640, CV_8UC1);
  EXPECT_THROW(det.detect(a, b, {}), InvalidArgument);
  EXPECT_THROW(det.detect(a, g, {}), InvalidArgument);
  EXPECT_THROW(det.detect(cv::Mat(), a, {}), InvalidArgument);
}

TEST(Detector, OptionsNameEveryBrokenRule) {
  DetectorOptions o = three_balls();
  o.balls[1].id = "ball/red";
  o.balls[2].hsv.saturation_low = 300;
  o.marker_dictionary = "DICT_9X9";
  o.max_radius_px = 1.0;
  o.marker_threshold_window_min_px = 7;
  o.marker_threshold_window_max_px = 5;
  try {
    o.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("stereo_target.balls[1].id: must differ from every other ball's id "
                     "(\"ball/red\" is also balls[0].id)"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("stereo_target.balls[2].hsv"), std::string::npos) << m;
    EXPECT_NE(m.find("stereo_target.marker_dictionary"), std::string::npos) << m;
    EXPECT_NE(m.find("stereo_target.max_radius_px"), std::string::npos) << m;
    EXPECT_NE(m.find("stereo_target.marker_threshold_window_max_px"), std::string::npos) << m;
  }
  DetectorOptions window;
  window.marker_threshold_window_min_px = 1;  // adaptiveThreshold needs a 3 px block at least
  EXPECT_THROW(window.validate(), InvalidArgument);
  DetectorOptions ids;
  ids.marker_ids = {50};
  EXPECT_THROW(ids.validate(), InvalidArgument);  // DICT_4X4_50 holds 0..49
}

}  // namespace
}  // namespace encircle::stereo_target
