// ArUco markers: detectable by cv::aruco in rendered frames at about 2 m with the right ids and
// corners where their world corners project; gone after their removal time (seed 000 §III-A.1).
#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <set>

#include "test_support.hpp"

namespace encircle::sim_camera {
namespace {

using test::look_at;
using test::test_scene;

struct Detection {
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
};

Detection detect(const cv::Mat& image) {
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  Detection d;
  cv::aruco::detectMarkers(test::to_grey(image),
                           cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), d.corners,
                           d.ids, params);
  return d;
}

// Robots start around y ≈ -1.9 looking +y (seed 000 §IV-B start); markers stand at y 0.35–0.7.
Eigen::Isometry3d start_view(double x) {
  return look_at({x, -1.5, 0.45}, {x, 0.5, 0.45});
}

TEST(SimCameraMarkers, DetectedAtTwoMetresWithTheirIdsAndCornersWithinOnePixel) {
  // Default renderer (colour, mild noise). Distance 1.85–2.2 m, 0.2 m markers ≈ 60 px.
  constexpr double kCornerTolPx = 1.0;
  Renderer r(test_scene(), RendererOptions{});
  for (double x : {0.95, 0.5, 1.4}) {
    const RenderedFrame f = r.render(start_view(x), FrameInputs{}, Time::from_seconds(1.0));
    const Detection d = detect(f.image);
    const std::set<int> ids(d.ids.begin(), d.ids.end());
    EXPECT_EQ(ids, (std::set<int>{0, 1, 2, 3})) << "camera x = " << x;
    for (std::size_t i = 0; i < d.ids.size(); ++i) {
      const auto& markers = test_scene().options().markers;
      const auto it = std::find_if(markers.begin(), markers.end(),
                                   [&](const ArucoMarker& m) { return m.id == d.ids[i]; });
      ASSERT_NE(it, markers.end());
      const auto world = marker_corners_in_world(*it);
      for (int c = 0; c < 4; ++c) {
        const ProjectedPoint p = r.project(f, world[c]);
        EXPECT_TRUE(p.in_image);
        EXPECT_NEAR(d.corners[i][c].x, p.uv_px.x(), kCornerTolPx)
            << "id " << d.ids[i] << " corner " << c;
        EXPECT_NEAR(d.corners[i][c].y, p.uv_px.y(), kCornerTolPx)
            << "id " << d.ids[i] << " corner " << c;
      }
    }
  }
}

TEST(SimCameraMarkers, PoseFromDetectedCornersMatchesTheMarkerPlacement) {
  // What CoSLAM's initialisation does with them: solvePnP on the detected corners of marker 1
  // (0.2 m) recovers its centre (0.95, 0.70, 0.65) in world: across the view within 1 cm
  // (2.2 m · 1 px / 643 px = 3 mm per pixel of corner error), along it (y) within 3 cm
  // (2.2 m · 1 px / 58 px marker size = 3.8 cm per pixel of size error).
  Renderer r(test_scene(), test::clean_options(true));
  const Eigen::Isometry3d T = start_view(0.95);
  const RenderedFrame f = r.render(T, FrameInputs{}, Time::from_seconds(1.0));
  const Detection d = detect(f.image);
  const auto it = std::find(d.ids.begin(), d.ids.end(), 1);
  ASSERT_NE(it, d.ids.end());
  constexpr float h = 0.1f;
  const std::vector<cv::Point3f> object = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  cv::Vec3d rvec, tvec;
  ASSERT_TRUE(cv::solvePnP(object, d.corners[it - d.ids.begin()], r.camera_matrix(), cv::noArray(),
                           rvec, tvec, false, cv::SOLVEPNP_IPPE_SQUARE));
  const Eigen::Vector3d centre_world = T * Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  EXPECT_NEAR(centre_world.x(), 0.95, 0.01);
  EXPECT_NEAR(centre_world.y(), 0.70, 0.03);
  EXPECT_NEAR(centre_world.z(), 0.65, 0.01);
}

TEST(SimCameraMarkers, RemovedAfterTheirRemovalTime) {
  // The test scene takes every marker away at t = 100 s: detected just before, absent (no
  // detection, no marker label) from then on.
  Renderer r(test_scene(), RendererOptions{});
  const RenderedFrame before =
      r.render(start_view(0.95), FrameInputs{}, Time::from_seconds(test::kMarkerRemovalS - 0.01));
  EXPECT_EQ(detect(before.image).ids.size(), 4u);
  EXPECT_GT(cv::countNonZero(before.labels == static_cast<int>(PixelLabel::kMarker)), 1000);
  const RenderedFrame after =
      r.render(start_view(0.95), FrameInputs{}, Time::from_seconds(test::kMarkerRemovalS));
  EXPECT_TRUE(detect(after.image).ids.empty());
  EXPECT_EQ(cv::countNonZero(after.labels == static_cast<int>(PixelLabel::kMarker)), 0);
}

TEST(SimCameraMarkers, NotVisibleBeforeTheyArePutUp) {
  SceneOptions o;
  o.markers.resize(1);
  o.markers[0].visible_from = Time::from_seconds(5.0);
  const Scene scene(o);
  EXPECT_FALSE(o.markers[0].visible_at(Time::from_seconds(4.999)));
  EXPECT_TRUE(o.markers[0].visible_at(Time::from_seconds(5.0)));
  std::vector<Surface> at4, at5;
  scene.append_dynamic_surfaces(FrameInputs{}, Time::from_seconds(4.0), at4);
  scene.append_dynamic_surfaces(FrameInputs{}, Time::from_seconds(5.0), at5);
  EXPECT_TRUE(at4.empty());
  EXPECT_EQ(at5.size(), 2u);  // front and back of the board
}

TEST(SimCameraMarkers, CornersFollowTheArucoOrderSeenFromTheFront) {
  // Marker facing -y (yaw -90°) at (0, 0), centre height 0.5, side 0.2: seen from the front
  // (from -y looking +y) image right is +x, so top-left = (-0.1, 0, 0.6), top-right = (0.1, 0,
  // 0.6), bottom-right = (0.1, 0, 0.4), bottom-left = (-0.1, 0, 0.4).
  ArucoMarker m;
  m.x_m = 0.0;
  m.y_m = 0.0;
  m.centre_height_m = 0.5;
  const auto c = marker_corners_in_world(m);
  constexpr double kTol = 1e-12;
  EXPECT_TRUE(c[0].isApprox(Eigen::Vector3d(-0.1, 0.0, 0.6), kTol));
  EXPECT_TRUE(c[1].isApprox(Eigen::Vector3d(0.1, 0.0, 0.6), kTol));
  EXPECT_TRUE(c[2].isApprox(Eigen::Vector3d(0.1, 0.0, 0.4), kTol));
  EXPECT_TRUE(c[3].isApprox(Eigen::Vector3d(-0.1, 0.0, 0.4), kTol));
}

}  // namespace
}  // namespace encircle::sim_camera
