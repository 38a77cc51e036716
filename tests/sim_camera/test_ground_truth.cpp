// Ground-truth outputs: pixel -> world point, world point -> pixel with visibility, the PNG
// encodings of FrameTruth, the CameraInfo intrinsics, and the distorted camera.
#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <random>

#include "encircle/sim_camera/encoding.hpp"
#include "test_support.hpp"

namespace encircle::sim_camera {
namespace {

using test::clean_options;
using test::look_at;
using test::test_scene;

const geometry::Pose2D kTarget{1.5, 0.0, 0.3};
FrameInputs with_target() {
  FrameInputs in;
  in.target = kTarget;
  return in;
}
Eigen::Isometry3d typical_view() {
  return geometry::camera_pose_in_world(test::orbit_robot(kTarget, 1.92, -kPi / 2 - 0.2),
                                        geometry::CameraMount{});
}

TEST(SimCameraGroundTruth, PixelTruthRoundTripsThroughProjection) {
  // 1000 seeded random pixels: the world point of pixel (u, v) projects back onto (u, v)
  // (float depth: within 1e-3 px) with the same depth and label, and is visible.
  Renderer r(test_scene(), clean_options());
  const RenderedFrame f = r.render(typical_view(), with_target(), Time::from_seconds(1.0));
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> U(0, 639), V(0, 479);
  for (int i = 0; i < 1000; ++i) {
    const int u = U(rng), v = V(rng);
    const PixelTruth t = r.pixel_truth(f, u, v);
    ASSERT_TRUE(t.hit);
    const ProjectedPoint p = r.project(f, t.p_world);
    EXPECT_NEAR(p.uv_px.x(), u, 1e-3);
    EXPECT_NEAR(p.uv_px.y(), v, 1e-3);
    EXPECT_NEAR(p.depth_m, t.depth_m, 1e-6 * t.depth_m);
    EXPECT_TRUE(p.visible);
    EXPECT_EQ(p.label, t.label);
  }
}

TEST(SimCameraGroundTruth, ProjectTellsHiddenBehindAndOutsidePointsApart) {
  Renderer r(test_scene(), clean_options());
  const Eigen::Isometry3d T = look_at({1.5, -1.9, 0.45}, {1.5, 0.0, 0.45});
  const RenderedFrame f = r.render(T, with_target(), Time::from_seconds(1.0));
  const ProjectedPoint behind_target =
      r.project(f, {1.5, 1.0, 0.45});  // floor-height point hidden by the target
  EXPECT_TRUE(behind_target.in_image);
  EXPECT_FALSE(behind_target.visible);
  EXPECT_EQ(behind_target.label, PixelLabel::kTarget);
  const ProjectedPoint behind_camera = r.project(f, {1.5, -3.0, 0.45});
  EXPECT_FALSE(behind_camera.in_front);
  EXPECT_FALSE(behind_camera.visible);
  const ProjectedPoint outside = r.project(f, {6.0, -1.0, 0.45});  // 85° to the right
  EXPECT_TRUE(outside.in_front);
  EXPECT_FALSE(outside.in_image);
  EXPECT_FALSE(outside.visible);
  // A point on the far floor at a grazing angle (depth changes ~0.09 m per pixel row there) is
  // visible: the test uses the deepest of the 2×2 pixels around it.
  EXPECT_TRUE(r.project(f, {2.7, 3.5, 0.0}).visible);
}

TEST(SimCameraGroundTruth, DepthPngHoldsMillimetresAndLabelsPngTheLabels) {
  Renderer r(test_scene(), clean_options());
  const RenderedFrame f = r.render(typical_view(), with_target(), Time::from_seconds(1.0));
  const cv::Mat mm = decode_image(encode_depth_png_mm(f.depth_m));
  ASSERT_EQ(mm.type(), CV_16UC1);
  for (int v = 0; v < 480; v += 7) {
    for (int u = 0; u < 640; u += 7) {
      EXPECT_NEAR(mm.at<std::uint16_t>(v, u), f.depth_m.at<float>(v, u) * 1000.0, 0.5 + 1e-3);
    }
  }
  const cv::Mat labels = decode_image(encode_labels_png(f.labels));
  EXPECT_EQ(cv::norm(labels, f.labels, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(labels == static_cast<int>(PixelLabel::kTarget)), 5000);
  // 0 and non-finite stay 0, beyond 65.535 m saturates.
  cv::Mat d =
      (cv::Mat_<float>(1, 4) << 0.0f, std::numeric_limits<float>::quiet_NaN(), 70.0f, 1.2344f);
  const cv::Mat e = depth_to_mm(d);
  EXPECT_EQ(e.at<std::uint16_t>(0, 0), 0);
  EXPECT_EQ(e.at<std::uint16_t>(0, 1), 0);
  EXPECT_EQ(e.at<std::uint16_t>(0, 2), 65535);
  EXPECT_EQ(e.at<std::uint16_t>(0, 3), 1234);
}

TEST(SimCameraGroundTruth, IntrinsicsDescribeTheCameraForCameraInfo) {
  RendererOptions o;
  o.camera.set_distortion(geometry::DistortionModel::kPlumbBob,
                          std::vector<double>{-0.1, 0.02, 0.0, 0.0});
  Renderer r(test_scene(), o);
  const geometry::CameraModel& k = r.camera();
  EXPECT_EQ(k.width_px, 640);
  EXPECT_EQ(k.height_px, 480);
  EXPECT_EQ(k.distortion_model, geometry::DistortionModel::kPlumbBob);
  EXPECT_EQ(std::vector<double>(k.distortion().begin(), k.distortion().end()),
            (std::vector<double>{-0.1, 0.02, 0.0, 0.0, 0.0}));
  EXPECT_EQ(k.k, (std::array<double, 9>{643, 0, 319.5, 0, 643, 239.5, 0, 0, 1}));
  EXPECT_EQ(k.p, (std::array<double, 12>{643, 0, 319.5, 0, 0, 643, 239.5, 0, 0, 0, 1, 0}));
  EXPECT_EQ(k.r, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
}

TEST(SimCameraGroundTruth, DistortedProjectionMatchesOpenCv) {
  // 1000 seeded random points in front of the camera: project_camera_point equals
  // cv::projectPoints with the same K and D within 1e-6 px, and pixel_ray inverts it.
  RendererOptions o;
  const std::vector<double> d{-0.28, 0.09, 0.0012, -0.0007, -0.01};
  o.camera.set_distortion(geometry::DistortionModel::kPlumbBob, d);
  Renderer r(test_scene(), o);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> xy(-0.45, 0.45), z(0.3, 8.0);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 1000; ++i) {
    const double zz = z(rng);
    pts.emplace_back(xy(rng) * zz, 0.75 * xy(rng) * zz, zz);
  }
  std::vector<cv::Point2d> cv_uv;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), r.camera_matrix(), d, cv_uv);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto uv = r.project_camera_point({pts[i].x, pts[i].y, pts[i].z});
    ASSERT_TRUE(uv);
    EXPECT_NEAR(uv->x(), cv_uv[i].x, 1e-6);
    EXPECT_NEAR(uv->y(), cv_uv[i].y, 1e-6);
    const Eigen::Vector3d ray = r.pixel_ray(uv->x(), uv->y());
    EXPECT_NEAR(ray.x(), pts[i].x / pts[i].z, 1e-9);
    EXPECT_NEAR(ray.y(), pts[i].y / pts[i].z, 1e-9);
  }
}

TEST(SimCameraGroundTruth, DistortedFramesKeepExactGeometry) {
  // With barrel distortion the raster (resampled through the distortion map) agrees with the
  // exact ray cast through distorted pixels, and ArUco corners land on the distorted
  // projections of the marker corners within 1 px.
  RendererOptions o = clean_options(true);
  o.camera.set_distortion(geometry::DistortionModel::kPlumbBob,
                          std::vector<double>{-0.25, 0.07, 0.0, 0.0, 0.0});
  Renderer r(test_scene(), o);
  const Eigen::Isometry3d T = look_at({0.95, -1.5, 0.45}, {0.95, 0.5, 0.45});
  FrameInputs in;
  in.target = geometry::Pose2D{2.0, -0.2, 0.0};  // at the right edge, clear of the markers
  const RenderedFrame f = r.render(T, in, Time::from_seconds(1.0));
  int checked = 0, mismatches = 0;
  for (int v = 2; v < 480; v += 6) {
    for (int u = 2; u < 640; u += 6) {
      const auto hit = r.raycast(f, u, v);
      if (!hit) continue;
      bool interior = true;
      for (const auto& d : {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1), Eigen::Vector2d(-1, 1),
                            Eigen::Vector2d(1, 1)}) {
        const auto h = r.raycast(f, u + d.x(), v + d.y());
        interior = interior && h && h->surface_index == hit->surface_index;
      }
      if (!interior) continue;
      ++checked;
      const PixelTruth t = r.pixel_truth(f, u, v);
      if (t.surface_index != hit->surface_index ||
          std::abs(t.depth_m - hit->distance_m) > 1e-5 * hit->distance_m) {
        ++mismatches;
      }
    }
  }
  EXPECT_GT(checked, 5000);
  EXPECT_EQ(mismatches, 0);

  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::aruco::detectMarkers(f.image, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50),
                           corners, ids, params);
  EXPECT_EQ(ids.size(), 4u);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto world = marker_corners_in_world(test_scene().options().markers[ids[i]]);
    for (int c = 0; c < 4; ++c) {
      const auto p = r.project(f, world[c]).uv_px;
      EXPECT_NEAR(corners[i][c].x, p.x(), 1.0);
      EXPECT_NEAR(corners[i][c].y, p.y(), 1.0);
    }
  }
}

}  // namespace
}  // namespace encircle::sim_camera
