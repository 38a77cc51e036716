// The rendered stereo rig of issue 11 (sim_stereo_camera's core): seed 001's coloured 40 mm balls
// drawn by the renderer as exact spheres through the room's depth buffer, ArUco markers, and a
// rectified pair from two renderers b apart on one scene — and stereo_target's detector finding
// them in the pixels where the exact projection puts them.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"
#include "encircle/stereo_target/detector.hpp"
#include "test_support.hpp"

using namespace encircle;
using namespace encircle::sim_camera;

namespace {

constexpr double kF = 700.0, kB = 0.20;
const std::array<std::uint8_t, 3> kRed{40, 40, 210}, kGreen{50, 190, 40}, kBlue{200, 80, 30};

// Rig at (0, 0, 0.45) looking along +x (optical frame: x right = -y world, y down = -z world).
Eigen::Isometry3d rig_pose() {
  return encircle::sim_camera::test::look_at({0.0, 0.0, 0.45}, {1.0, 0.0, 0.45});
}

// Balls at 1.5-3.3 m, two markers facing the rig (yaw 180°: they look along -x), and a third
// marker board in front of a fourth ball (hidden from the rig).
SceneOptions stereo_scene() {
  SceneOptions o;
  o.markers.clear();
  ArucoMarker m0;
  m0.id = 0, m0.x_m = 3.2, m0.y_m = 0.65, m0.centre_height_m = 0.45, m0.yaw_rad = kPi,
  m0.side_m = 0.10;
  ArucoMarker m1 = m0;
  m1.id = 1, m1.x_m = 3.1, m1.y_m = -0.65, m1.centre_height_m = 0.35;
  // A board that hides a ball 0.2 m behind it.
  ArucoMarker m2 = m0;
  m2.id = 2, m2.x_m = 2.0, m2.y_m = -0.9, m2.centre_height_m = 0.6, m2.side_m = 0.15;
  o.markers = {m0, m1, m2};
  o.balls = {{{3.0, 0.3, 0.5}, 0.02, kRed},
             {{3.3, -0.3, 0.7}, 0.02, kGreen},
             {{1.5, 0.0, 0.3}, 0.02, kBlue},
             {{2.2, -0.9, 0.6}, 0.02, kRed}};  // behind marker 2
  return o;
}

const Scene& scene() {
  static const Scene s(stereo_scene());
  return s;
}

RendererOptions pair_options(std::uint64_t seed, double noise = 1.5) {
  RendererOptions r;
  r.camera = geometry::CameraModel::pinhole(640, 480, kF, kF, 319.5, 239.5);
  r.noise_sigma_dn = noise;
  r.colour = true;
  r.seed = seed;
  return r;
}

Eigen::Isometry3d side(double x_rig) {
  return rig_pose() * Eigen::Translation3d(x_rig, 0.0, 0.0);
}

cv::Mat jpeg_round_trip(const Renderer& r, const RenderedFrame& f) {
  const auto bytes = r.encode(f);
  return cv::imdecode(bytes, cv::IMREAD_COLOR);
}

}  // namespace

TEST(SimStereoRendering, BallIsAnExactSphereInTheDepthBufferAndLabels) {
  Renderer r(scene(), pair_options(1, 0.0));
  const RenderedFrame f = r.render(rig_pose(), {}, Time{0});
  const Eigen::Vector3d c_world(1.5, 0.0, 0.3);
  const auto p = r.project(f, c_world);
  ASSERT_TRUE(p.in_image);
  const int u = static_cast<int>(std::lround(p.uv_px.x())),
            v = static_cast<int>(std::lround(p.uv_px.y()));
  EXPECT_EQ(f.labels.at<std::uint8_t>(v, u), static_cast<std::uint8_t>(PixelLabel::kBall));
  // The nearest point of the sphere along the pixel's ray: depth ≈ 1.5 − r (within the
  // sub-sample spread of a pixel at 1.5 m).
  EXPECT_NEAR(f.depth_m.at<float>(v, u), 1.5 - 0.02, 2e-3);
  const cv::Vec3b bgr = f.image.at<cv::Vec3b>(v, u);
  EXPECT_GT(bgr[0], 100);  // blue ball, lit: B dominates
  EXPECT_LT(bgr[2], 60);
  // Apparent diameter: 2 f r / z ≈ 18.7 px; the labelled area matches π (9.3 px)² within 15 %.
  const double area = cv::countNonZero(f.labels == static_cast<int>(PixelLabel::kBall));
  const double expected = kPi * std::pow(kF * 0.02 / 1.5, 2) +  // blue
                          kPi * std::pow(kF * 0.02 / 3.0, 2) +  // red
                          kPi * std::pow(kF * 0.02 / 3.3, 2);   // green (the fourth is hidden)
  EXPECT_NEAR(area, expected, 0.15 * expected);
}

TEST(SimStereoRendering, BallBehindAMarkerBoardIsHidden) {
  Renderer r(scene(), pair_options(1, 0.0));
  const RenderedFrame f = r.render(rig_pose(), {}, Time{0});
  const auto p = r.project(f, {2.2, -0.9, 0.6});
  ASSERT_TRUE(p.in_image);
  const int u = static_cast<int>(std::lround(p.uv_px.x())),
            v = static_cast<int>(std::lround(p.uv_px.y()));
  EXPECT_EQ(f.labels.at<std::uint8_t>(v, u), static_cast<std::uint8_t>(PixelLabel::kMarker));
  EXPECT_FALSE(p.visible);
}

TEST(SimStereoRendering, DetectorFindsBallsAndMarkersWhereTheyProjectInBothImages) {
  Renderer left(scene(), pair_options(2)), right(scene(), pair_options(3));
  const RenderedFrame fl = left.render(side(-0.5 * kB), {}, Time{0});
  const RenderedFrame fr = right.render(side(0.5 * kB), {}, Time{0});
  const cv::Mat L = jpeg_round_trip(left, fl), R = jpeg_round_trip(right, fr);

  stereo_target::DetectorOptions o;
  o.balls = {{"ball/red", {170, 10, 120, 255, 60, 255}, 0.04},
             {"ball/green", {45, 80, 120, 255, 60, 255}, 0.04},
             {"ball/blue", {105, 130, 120, 255, 60, 255}, 0.04}};
  o.marker_ids = {0, 1};
  o.marker_side_m = 0.10;
  stereo_target::StereoDetector det(o);
  const auto res = det.detect(L, R, {kF, 319.5, 239.5});

  // Where each target's point projects (exact, from the rendering geometry).
  const std::map<std::string, Eigen::Vector3d> truth = {{"ball/red", {3.0, 0.3, 0.5}},
                                                        {"ball/green", {3.3, -0.3, 0.7}},
                                                        {"ball/blue", {1.5, 0.0, 0.3}},
                                                        {"aruco/0", {3.2, 0.65, 0.45}},
                                                        {"aruco/1", {3.1, -0.65, 0.35}}};
  std::set<std::string> found;
  for (const auto& m : res.matched) {
    const auto it = truth.find(m.id);
    if (it == truth.end()) continue;  // marker 2 is not expected
    found.insert(m.id);
    const Eigen::Vector3d ql = fl.T_world_camera.inverse() * it->second;
    const Eigen::Vector3d qr = fr.T_world_camera.inverse() * it->second;
    const Eigen::Vector2d el = *left.project_camera_point(ql) - m.left_px;
    const Eigen::Vector2d er = *right.project_camera_point(qr) - m.right_px;
    EXPECT_LT(el.norm(), 0.5) << m.id << " left";
    EXPECT_LT(er.norm(), 0.5) << m.id << " right";
    // Same rectified row (the rig is rectified by construction).
    EXPECT_LT(std::abs(m.left_px.y() - m.right_px.y()), 0.5) << m.id;
  }
  EXPECT_EQ(found.size(), truth.size()) << "not detected: " << res.not_detected.size();
  // The hidden red ball (the fourth) is not found as a second red one: the visible one is.
  for (const auto& m : res.matched) {
    if (m.id == "ball/red") {
      EXPECT_GT(m.left_px.x() - m.right_px.x(), kF * kB / 3.5);
    }
  }
}

TEST(SimStereoRendering, PairIsDeterministicAndTheTwoViewsDiffer) {
  Renderer a(scene(), pair_options(2)), b(scene(), pair_options(2));
  const RenderedFrame fa = a.render(side(-0.1), {}, Time::from_seconds(1.0));
  const RenderedFrame fb = b.render(side(-0.1), {}, Time::from_seconds(1.0));
  EXPECT_EQ(cv::norm(fa.image, fb.image, cv::NORM_INF), 0.0);
  Renderer c(scene(), pair_options(3));
  const RenderedFrame fc = c.render(side(0.1), {}, Time::from_seconds(1.0));
  EXPECT_GT(cv::norm(fa.image, fc.image, cv::NORM_L1), 0.0);
}

TEST(SimStereoRendering, BadBallIsANamedError) {
  SceneOptions o = stereo_scene();
  o.balls[1].radius_m = 0.0;
  EXPECT_THROW(
      {
        try {
          o.validate();
        } catch (const InvalidArgument& e) {
          EXPECT_NE(std::string(e.what()).find("balls[1].radius_m"), std::string::npos) << e.what();
          throw;
        }
      },
      InvalidArgument);
  o = stereo_scene();
  o.balls[0].centre_world.x() = std::nan("");
  EXPECT_THROW(o.validate(), InvalidArgument);
}
