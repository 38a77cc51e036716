// stereo_projector on topics: ground truth in, observations out (hand-worked rounding, targets not
// in view listed), ground truth without the robot counted; and feeding stereo_target (source:
// observations) in the same container: the triangulated targets land in their quantization cells.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_stereo_projector(encircle::runtime::Registry&);
void encircle_register_component_stereo_target(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

// The rig ("r1"'s camera) 1 m above the origin looking along world +x: rig z -> world x, rig x ->
// world −y, rig y -> world −z.
Eigen::Isometry3d rig_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(0, 0, 1);
  return T;
}

class ProjectorOnTopics : public ::testing::Test {
 protected:
  void start(const std::string& components) {
    host_.emplace(reg_, domain_, components);
    host_->start();
    ASSERT_TRUE(test::readers_matched(truth_));
  }
  void send_truth(Time t, const std::string& robot) {
    dds::Sample<msg::GroundTruth> s;
    dds::fill_header(s->header, t, seq_++, "world");
    auto* r = dds::resize_sequence(s->robots, 1);
    dds::set_string(r[0].name, robot);
    r[0].pose = dds::to_pose(Eigen::Isometry3d::Identity());
    r[0].camera_pose = dds::to_pose(rig_pose());
    truth_.write(*s);
  }

  runtime::Registry reg_ = test::registry_with(
      {encircle_register_component_stereo_projector, encircle_register_component_stereo_target});
  int domain_ = test::unique_domain();
  dds::Participant p_{test::loopback(domain_)};
  std::optional<test::ComponentHost> host_;
  dds::Writer<msg::GroundTruth> truth_{p_, "rt/sim/ground_truth", test::profile("truth")};
  dds::Reader<msg::StereoObservations> obs_{p_, "rt/stereo/r1/observations",
                                            test::observer_of("state")};
  std::uint32_t seq_ = 0;
};

// Target (2.3, −0.1, 0.95) in world is q = (0.1, 0.05, 2.3) in the rig frame (x = −(y_w), y =
// 1 − z_w): x_L = 700·0.2/2.3 + 320 = 380.87 -> 381, x_R = 320, y = 700·0.05/2.3 + 240 = 255.2 ->
// 255. Target (−1, 0, 1) is behind the rig: not seen.
TEST_F(ProjectorOnTopics, GroundTruthGivesRoundedObservations) {
  test::StatusMonitor status(p_, "proj");
  start(
      "- type: stereo_projector\n  name: proj\n  params: {rig: r1, cx_px: 320, cy_px: 240, "
      "targets: [[2.3, -0.1, 0.95], [-1, 0, 1]], target_ids: [ball/red, aruco/2]}\n");
  ASSERT_TRUE(test::writers_matched(obs_));
  send_truth(runtime::wall_now(), "someone_else");
  ASSERT_TRUE(status.wait_for_counter("truth_without_robot", 1));
  const Time t = runtime::wall_now();
  send_truth(t, "r1");
  bool ok = false;
  ASSERT_TRUE(test::wait_until(
      [&] {
        obs_.wait_for_data(50ms);
        test::drain(obs_, [&](const auto& s) {
          const auto& m = s.data;
          if (dds::from_msg_time(m.header.stamp) != t) return;
          ASSERT_EQ(m.observations._length, 1u);
          const auto& o = m.observations._buffer[0];
          EXPECT_EQ(std::string(dds::view(o.target_id)), "ball/red");
          EXPECT_EQ(o.left_px.x, 381.0);
          EXPECT_EQ(o.right_px.x, 320.0);
          EXPECT_EQ(o.left_px.y, 255.0);
          EXPECT_NEAR(m.quantization_sigma_px, std::sqrt(1.0 / 12.0), 1e-15);
          EXPECT_EQ(m.f_px, 700.0);
          EXPECT_EQ(m.baseline_m, 0.2);
          ASSERT_EQ(m.not_detected._length, 1u);
          EXPECT_EQ(std::string(dds::view(m.not_detected._buffer[0])), "aruco/2");
          ok = true;
        });
        return ok;
      },
      "the observations of the truth sample"));
}

// The projector and stereo_target in one container: the triangulated target is within its
// quantization cell of the truth (depth error ≤ z²/(b f − z) = 0.0386 m at z = 2.3).
TEST_F(ProjectorOnTopics, FeedsStereoTargetsTriangulation) {
  start(
      "- type: stereo_projector\n  name: proj\n  params: {rig: r1, targets: [[2.3, -0.1, 0.95]], "
      "target_ids: "
      "[ball/red]}\n"
      "- type: stereo_target\n  name: st\n  params: {rig: r1, source: observations}\n");
  dds::Writer<ros_msg::PoseWithCovarianceStamped> pose(p_, "rt/r1/camera/pose",
                                                       test::profile("state"));
  dds::Reader<msg::StereoTargets> targets(p_, "rt/stereo/r1/targets", test::observer_of("state"));
  ASSERT_TRUE(test::readers_matched(pose));
  ASSERT_TRUE(test::writers_matched(targets));
  std::optional<Eigen::Vector3d> got;
  for (int attempt = 0; attempt < 20 && !got; ++attempt) {
    const Time t = runtime::wall_now();
    dds::Sample<ros_msg::PoseWithCovarianceStamped> ps;
    dds::fill_header(ps->header, t, "world");
    ps->pose.pose = dds::to_pose(rig_pose());
    pose.write(*ps);
    send_truth(t, "r1");
    for (int i = 0; i < 10 && !got; ++i) {
      targets.wait_for_data(50ms);
      test::drain(targets, [&](const auto& s) {
        if (s.data.targets._length == 1) got = dds::to_eigen(s.data.targets._buffer[0].position);
      });
    }
  }
  ASSERT_TRUE(got);
  const Eigen::Vector3d truth(2.3, -0.1, 0.95);
  EXPECT_LE(std::abs(got->x() - truth.x()), 2.3 * 2.3 / (140.0 - 2.3));
  EXPECT_LE(std::abs(got->y() - truth.y()), 0.01);
  EXPECT_LE(std::abs(got->z() - truth.z()), 0.01);
}

}  // namespace
