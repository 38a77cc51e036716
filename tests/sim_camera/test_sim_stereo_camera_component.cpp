// The sim_stereo_camera component on topics (issue 11's rendered rig): ground truth in; the left
// and right JPEG images with one stamp per pair (the truth's), the ball where the rig geometry
// puts it in each image (disparity f·b/z), camera_info with R and P carrying the configured
// calibration error, the true targets on the sim-only topic; truth without the rig's robot is
// counted, not rendered; bad options are named errors.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/test/errors.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_sim_stereo_camera(encircle::runtime::Registry&);

using namespace encircle;

namespace {

// Rig at (0, 0, 0.45) looking along +x: optical x = -y world, y = -z world, z = +x world.
Eigen::Isometry3d rig_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(0.0, 0.0, 0.45);
  return T;
}

cv::Mat decode(const ros_msg::CompressedImage& m) {
  const auto d = dds::as_span(m.data);
  return cv::imdecode(
      cv::Mat(1, static_cast<int>(d.size()), CV_8U, const_cast<std::uint8_t*>(d.data())),
      cv::IMREAD_COLOR);
}

// Centroid (px) of the red pixels of a BGR image within 20 px of `near` (the pink wall behind
// has a few dark pixels that pass the threshold too).
Eigen::Vector2d red_centroid(const cv::Mat& bgr, const Eigen::Vector2d& near) {
  const cv::Rect win(static_cast<int>(near.x()) - 20, static_cast<int>(near.y()) - 20, 41, 41);
  cv::Mat hsv, a, b;
  cv::cvtColor(bgr(win), hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(170, 120, 60), cv::Scalar(180, 255, 255), a);
  cv::inRange(hsv, cv::Scalar(0, 120, 60), cv::Scalar(10, 255, 255), b);
  const cv::Moments m = cv::moments(a | b, true);
  if (m.m00 <= 0) return {NAN, NAN};
  return {win.x + m.m10 / m.m00, win.y + m.m01 / m.m00};
}

}  // namespace

TEST(SimStereoCameraComponent, PairWithOneStampCalibrationAndTruthOnTopics) {
  const auto reg = test::registry_with({encircle_register_component_sim_stereo_camera});
  const int domain = test::unique_domain();
  test::ComponentHost host(
      reg, domain,
      "- type: sim_stereo_camera\n"
      "  name: rig\n"
      "  params: {rig: r1, fps: 10, balls: [[1.5, 0.0, 0.45]], ball_ids: [ball/red],\n"
      "           ball_bgr: [[40, 40, 210]], posts: false,\n"
      "           markers: [[3, 3.0, 0.6, 0.45, 180, 0.1]],\n"
      "           info_focal_error_px: 0.5, info_baseline_error_m: 0.001,\n"
      "           info_cx_error_px: 0.25}\n");
  dds::Participant p(test::loopback(domain));
  test::StatusMonitor status(p, "rig");
  dds::Writer<msg::GroundTruth> truth(p, "rt/sim/ground_truth", test::profile("truth"));
  dds::Reader<ros_msg::CompressedImage> left(p, "rt/r1/left/image/compressed",
                                             test::observer_of("sensor_stream"));
  dds::Reader<ros_msg::CompressedImage> right(p, "rt/r1/right/image/compressed",
                                              test::observer_of("sensor_stream"));
  dds::Reader<ros_msg::CameraInfo> left_info(p, "rt/r1/left/camera_info",
                                             test::observer_of("latched"));
  dds::Reader<ros_msg::CameraInfo> right_info(p, "rt/r1/right/camera_info",
                                              test::observer_of("latched"));
  dds::Reader<msg::StereoTargets> targets(p, "rt/sim/r1/targets_truth",
                                          test::observer_of("latched"));
  host.start();
  ASSERT_TRUE(test::readers_matched(truth));
  ASSERT_TRUE(status.wait_for_state(encircle_msg_STATE_ACTIVE));

  // Camera info: K, R = I, P with the calibration error; right P[3] = -f (b + error).
  std::vector<double> lp, rp;
  ASSERT_TRUE(test::take_until(
      left_info, 1,
      [&](const auto& s) {
        lp.assign(std::begin(s.data.p), std::end(s.data.p));
        EXPECT_DOUBLE_EQ(s.data.r[0], 1.0);
        EXPECT_DOUBLE_EQ(s.data.r[4], 1.0);
        EXPECT_EQ(s.data.width, 640u);
      },
      "left camera_info"));
  ASSERT_TRUE(test::take_until(
      right_info, 1, [&](const auto& s) { rp.assign(std::begin(s.data.p), std::end(s.data.p)); },
      "right camera_info"));
  EXPECT_DOUBLE_EQ(lp[0], 700.5);
  EXPECT_DOUBLE_EQ(lp[2], 319.75);
  EXPECT_DOUBLE_EQ(lp[3], 0.0);
  EXPECT_DOUBLE_EQ(rp[0], 700.5);
  EXPECT_NEAR(rp[3], -700.5 * 0.201, 1e-9);
  ASSERT_TRUE(test::take_until(
      targets, 1,
      [&](const auto& s) {
        const auto t = dds::as_span(s.data.targets);
        ASSERT_EQ(t.size(), 2u);
        EXPECT_EQ(dds::view(t[0].target_id), "ball/red");
        EXPECT_EQ(t[0].kind, encircle_msg_STEREO_BALL);
        EXPECT_DOUBLE_EQ(t[0].position.x, 1.5);
        EXPECT_EQ(dds::view(t[1].target_id), "aruco/3");
        EXPECT_EQ(t[1].kind, encircle_msg_STEREO_MARKER);
        EXPECT_DOUBLE_EQ(t[1].position.y, 0.6);
      },
      "true targets"));

  // Truth without r1: counted, nothing rendered.
  const Time t0 = Time::from_seconds(5.0);
  {
    dds::Sample<msg::GroundTruth> g;
    dds::fill_header(g->header, t0, 0, "world");
    auto* r = dds::resize_sequence(g->robots, 1);
    dds::set_string(r[0].name, "r2");
    r[0].camera_pose = dds::to_pose(rig_pose());
    truth.write(*g);
  }
  ASSERT_TRUE(status.wait_for_counter("truth_without_robot", 1));
  // The rig's truth: one pair, both stamped with the truth's stamp.
  const Time t1 = Time::from_seconds(6.0);
  {
    dds::Sample<msg::GroundTruth> g;
    dds::fill_header(g->header, t1, 1, "world");
    auto* r = dds::resize_sequence(g->robots, 1);
    dds::set_string(r[0].name, "r1");
    r[0].camera_pose = dds::to_pose(rig_pose());
    truth.write(*g);
  }
  cv::Mat L, R;
  ASSERT_TRUE(test::take_until(
      left, 1,
      [&](const auto& s) {
        EXPECT_EQ(dds::from_msg_time(s.data.header.stamp), t1);
        L = decode(s.data);
      },
      "left image"));
  ASSERT_TRUE(test::take_until(
      right, 1,
      [&](const auto& s) {
        EXPECT_EQ(dds::from_msg_time(s.data.header.stamp), t1);
        R = decode(s.data);
      },
      "right image"));
  ASSERT_EQ(L.size(), cv::Size(640, 480));
  ASSERT_EQ(R.size(), cv::Size(640, 480));
  // The ball 1.5 m ahead on the rig's axis: left camera b/2 to the left sees it right of centre,
  // at cx + f (b/2) / z, the right one at cx − f (b/2) / z (the rendering geometry, not the
  // perturbed camera_info); same row.
  const Eigen::Vector2d el(319.5 + 700.0 * 0.1 / 1.5, 239.5), er(319.5 - 700.0 * 0.1 / 1.5, 239.5);
  const Eigen::Vector2d cl = red_centroid(L, el), cr = red_centroid(R, er);
  EXPECT_NEAR(cl.x(), el.x(), 0.5);
  EXPECT_NEAR(cr.x(), er.x(), 0.5);
  EXPECT_NEAR(cl.y(), 239.5, 0.5);
  EXPECT_NEAR(cr.y(), 239.5, 0.5);
  ASSERT_TRUE(status.wait_for_counter("pairs", 1));
  EXPECT_EQ(status.last().counter("pairs"), 1.0);
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}

TEST(SimStereoCameraComponent, BadOptionsAreNamed) {
  const auto reg = test::registry_with({encircle_register_component_sim_stereo_camera});
  const auto err = [&](const std::string& params) {
    return test::error_of([&] {
      test::ComponentHost host(
          reg, test::unique_domain(),
          "- type: sim_stereo_camera\n  name: rig\n  params: " + params + "\n");
    });
  };
  EXPECT_NE(err("{rig: r1, balls: [[1, 0, 0.5], [2, 0, 0.5]], ball_ids: [a], ball_bgr: [[1, 2, 3], "
                "[1, 2, 3]]}")
                .find("ball_ids"),
            std::string::npos);
  EXPECT_NE(err("{rig: r1, balls: [[1, 0]]}").find("balls"), std::string::npos);
  EXPECT_NE(err("{rig: r1, balls: [[1, 0, 0.5]], ball_bgr: [[300, 0, 0]]}").find("ball_bgr"),
            std::string::npos);
  EXPECT_NE(err("{rig: r1, markers: [[1, 2, 3]]}").find("markers"), std::string::npos);
  EXPECT_NE(err("{rig: r1, balls: [[1, 0, 0.5]], info_baseline_error_m: -0.5}")
                .find("info_baseline_error_m"),
            std::string::npos);
  EXPECT_NE(err("{rig: r1}").find("balls"), std::string::npos);
}
