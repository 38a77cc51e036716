// Bad options and inputs are refused with a message that names the field.
#include <gtest/gtest.h>

#include <limits>

#include "encircle/core/check.hpp"
#include "encircle/sim_camera/encoding.hpp"
#include "encircle/test/errors.hpp"
#include "test_support.hpp"

namespace encircle::sim_camera {
namespace {

using test::test_scene;

TEST(SimCameraOptions, DefaultsAreValid) {
  EXPECT_NO_THROW(SceneOptions{}.validate());
  EXPECT_NO_THROW(RendererOptions{}.validate());
}

TEST(SimCameraOptions, SceneOptionsNameTheBrokenField) {
  SceneOptions o;
  o.room.x_max_m = o.room.x_min_m;
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] {
              o.validate();
            }).find("sim_camera.scene.room.x_max_m"),
            std::string::npos);
  o = SceneOptions{};
  o.target.faces = 2;
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] { o.validate(); }).find("target.faces"),
            std::string::npos);
  o = SceneOptions{};
  o.floor_texels_per_m = 5000;  // 10 m × 5000 = 50 000 texels
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] { o.validate(); }).find("texels_per_m"),
            std::string::npos);
  o = SceneOptions{};
  o.markers[1].id = o.markers[0].id;
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] { o.validate(); }).find("markers[1]"),
            std::string::npos);
  o = SceneOptions{};
  o.markers[0].removed_at = o.markers[0].visible_from;
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] { o.validate(); }).find("removed_at"),
            std::string::npos);
  o = SceneOptions{};
  o.markers[0].id = 50;  // DICT_4X4_50 holds ids 0..49
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] { Scene s(o); }).find("id 50"),
            std::string::npos);
}

TEST(SimCameraOptions, RendererOptionsNameTheBrokenField) {
  const auto check = [](auto mutate, const char* field) {
    RendererOptions o;
    mutate(o);
    EXPECT_NE(
        encircle::test::error_of<InvalidArgument>([&] { Renderer r(test_scene(), o); }).find(field),
        std::string::npos)
        << field;
  };
  check([](RendererOptions& o) { o.jpeg_quality = 0; }, "sim_camera.renderer.jpeg_quality");
  check([](RendererOptions& o) { o.noise_sigma_dn = -1; }, "noise_sigma_dn");
  check([](RendererOptions& o) { o.frame_drop_probability = 1.5; }, "frame_drop_probability");
  check([](RendererOptions& o) { o.near_plane_m = 0; }, "near_plane_m");
  check([](RendererOptions& o) { o.camera.k[0] = std::numeric_limits<double>::quiet_NaN(); },
        "sim_camera.renderer.camera.k[0] = nan: must be finite");
  check([](RendererOptions& o) { o.camera.d[6] = 0.3; }, "sim_camera.renderer.camera.d[6]");
  check([](RendererOptions& o) { o.camera.d[0] = -2.0; },
        "sim_camera.renderer.camera.d: the distortion cannot be inverted");
  check([](RendererOptions& o) { o.exposure_gain_amplitude = 1.0; }, "exposure_gain_amplitude");
}

TEST(SimCameraOptions, RenderRefusesBadPosesAndInputs) {
  Renderer r(test_scene(), RendererOptions{});
  Eigen::Isometry3d scaled = Eigen::Isometry3d::Identity();
  scaled.linear() *= 1.1;
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] {
              r.render(scaled, FrameInputs{}, Time{});
            }).find("T_world_camera"),
            std::string::npos);
  Eigen::Isometry3d nan = Eigen::Isometry3d::Identity();
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] {
              r.render(nan, FrameInputs{}, Time{});
            }).find("T_world_camera"),
            std::string::npos);
  FrameInputs in;
  in.target = geometry::Pose2D{std::numeric_limits<double>::infinity(), 0.0, 0.0};
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] {
              r.render(Eigen::Isometry3d::Identity(), in, Time{});
            }).find("target"),
            std::string::npos);
  FrameInputs robots;
  robots.other_robots = {{0, 0, 0}, {0, 0, std::numeric_limits<double>::quiet_NaN()}};
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] {
              r.render(Eigen::Isometry3d::Identity(), robots, Time{});
            }).find("other_robots[1]"),
            std::string::npos);
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([&] {
              r.pixel_truth(RenderedFrame{}, 640, 0);
            }).find("outside"),
            std::string::npos);
}

TEST(SimCameraOptions, EncodersRefuseBadImages) {
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([] {
              encode_jpeg(cv::Mat(), 90);
            }).find("encode_jpeg"),
            std::string::npos);
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([] {
              encode_jpeg(cv::Mat(4, 4, CV_8UC1), 101);
            }).find("quality"),
            std::string::npos);
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([] {
              encode_depth_png_mm(cv::Mat(4, 4, CV_8UC1));
            }).find("CV_32FC1"),
            std::string::npos);
  EXPECT_NE(encircle::test::error_of<InvalidArgument>([] {
              decode_image({1, 2, 3});
            }).find("not an image"),
            std::string::npos);
}

}  // namespace
}  // namespace encircle::sim_camera
