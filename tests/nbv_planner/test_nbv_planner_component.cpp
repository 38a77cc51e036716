// The nbv_planner component on topics (holonomic base): rt/stereo/s1/targets in, rt/cam/goal_pose
// and rt/stereo/s1/fused out. The goal is the core loop's next view realised for the body
// (holonomic_goal), computed here with the same core on the same input; bad input (a NaN
// target, a singular covariance, a NaN rig pose) is counted, listed as rejected, and never gives
// a goal that is not finite. The rig's camera_info gives the planner its intrinsics; a bad one is
// refused by name and counted.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <thread>

#include "encircle/core/angles.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/nbv/planner.hpp"
#include "encircle/nbv/realise.hpp"
#include "encircle/nbv/stereo_rig.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_nbv_planner(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Eigen::Vector3d kBall(3.0, 0.2, 0.6);
const Eigen::Isometry3d kRig = nbv::level_rig_pose({0.0, 0.0, 0.5}, 0.0);

/// The stereo model's covariance (the component's defaults) of kBall seen from kRig, in world.
Eigen::Matrix3d view_covariance() {
  const nbv::StereoRig rig;
  const auto c = stereo::relative_covariance(kRig.inverse() * kBall, rig.f_px, rig.baseline_m,
                                             rig.covariance, {}, rig.pose_covariance());
  return kRig.linear() * c.value.total * kRig.linear().transpose();
}

struct Target {
  std::string id;
  Eigen::Vector3d p;
  Eigen::Matrix3d cov;
};

class NbvPlannerOnTopics : public ::testing::Test {
 protected:
  NbvPlannerOnTopics()
      : reg_(test::registry_with({encircle_register_component_nbv_planner})),
        domain_(test::unique_domain()),
        host_(reg_, domain_,
              "- type: nbv_planner\n"
              "  name: nbv\n"
              "  params: {rig: s1, robot: cam, base: holonomic, end_run: false}\n"),
        p_(test::loopback(domain_)),
        status_(p_, "nbv") {
    host_.start();
  }
  void SetUp() override {
    ASSERT_TRUE(test::readers_matched(targets_));
    ASSERT_TRUE(test::writers_matched(goal_));
    ASSERT_TRUE(test::writers_matched(fused_));
  }
  void view(const std::vector<Target>& targets, const Eigen::Isometry3d& T, double t_s) {
    dds::Sample<msg::StereoTargets> s;
    dds::fill_header(s->header, Time::from_seconds(t_s), seq_++, "world");
    dds::set_string(s->rig, "s1");
    s->rig_pose = dds::to_pose(T);
    auto* out = dds::resize_sequence(s->targets, static_cast<std::uint32_t>(targets.size()));
    for (std::size_t i = 0; i < targets.size(); ++i) {
      dds::set_string(out[i].target_id, targets[i].id);
      out[i].kind = encircle_msg_STEREO_BALL;
      out[i].position = dds::to_point(targets[i].p);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out[i].covariance[3 * r + c] = targets[i].cov(r, c);
    }
    targets_.write(*s);
  }

  runtime::Registry reg_;
  int domain_;
  test::ComponentHost host_;
  dds::Participant p_;
  test::StatusMonitor status_;
  std::uint32_t seq_ = 1;
  dds::Writer<msg::StereoTargets> targets_{p_, "rt/stereo/s1/targets", test::profile("state")};
  dds::Reader<ros_msg::PoseStamped> goal_{p_, "rt/cam/goal_pose", test::observer_of("state")};
  dds::Reader<msg::StereoTargets> fused_{p_, "rt/stereo/s1/fused", test::observer_of("state")};
};

/// The goal the core sends for one view of kBall from kRig (cov) with the rig's intrinsics.
nbv::BodyGoal core_goal(const nbv::StereoRig& rig, const Eigen::Matrix3d& cov) {
  nbv::PlannerOptions o;
  o.nbv.mobility = nbv::Mobility::kHolonomic3D;
  o.nbv.max_yaw_step_rad = deg_to_rad(30.0);
  o.arrive_position_m = 0.02;
  o.arrive_yaw_rad = deg_to_rad(2.0);
  nbv::Planner core(o, nbv::stereo_rig_model(rig));
  const auto it = core.on_view({{"ball/red", 0, kBall, cov}}, kRig, Time::from_seconds(1.0));
  EXPECT_TRUE(it && it->step && !it->step->converged);
  const Eigen::Isometry3d& v = it->step->next_view;
  return nbv::holonomic_goal(v.translation().x(), v.translation().y(), v.translation().z(),
                             nbv::look_yaw(v), kPi / 2, 0.45);
}

/// camera_info of one side of a rectified pair (ROS: the right P[3] = -f b).
dds::Sample<ros_msg::CameraInfo> camera_info(const nbv::StereoRig& r, bool right) {
  geometry::CameraModel m =
      geometry::CameraModel::pinhole(r.width_px, r.height_px, r.f_px, r.f_px, r.cx_px, r.cy_px);
  m.p = {r.f_px, 0.0, r.cx_px, right ? -r.f_px * r.baseline_m : 0.0, 0.0, r.f_px, r.cy_px, 0.0, 0.0,
         0.0,    1.0, 0.0};
  dds::Sample<ros_msg::CameraInfo> s;
  dds::fill_header(s->header, Time::from_seconds(0.5), right ? "s1/right" : "s1/left");
  dds::to_camera_info(m, *s);
  return s;
}

class NbvPlannerWithCameraInfo : public NbvPlannerOnTopics {
 protected:
  void SetUp() override {
    NbvPlannerOnTopics::SetUp();
    ASSERT_TRUE(test::readers_matched(left_info_));
    ASSERT_TRUE(test::readers_matched(right_info_));
  }
  void publish(const nbv::StereoRig& r) {
    left_info_.write(*camera_info(r, false));
    right_info_.write(*camera_info(r, true));
  }
  std::optional<ros_msg::PoseStamped> wait_goal() {
    std::optional<ros_msg::PoseStamped> goal;
    EXPECT_TRUE(test::wait_until(
        [&] {
          test::drain(goal_, [&](const auto& s) { goal = s.data; });
          return goal.has_value();
        },
        "a goal"));
    return goal;
  }
  dds::Writer<ros_msg::CameraInfo> left_info_{p_, "rt/s1/left/camera_info",
                                              test::profile("latched")};
  dds::Writer<ros_msg::CameraInfo> right_info_{p_, "rt/s1/right/camera_info",
                                               test::profile("latched")};
};

}  // namespace

// One view of a ball 3 m ahead: the goal is the core's next view realised for the body (mount
// 90° to the left of the heading, rig 0.45 m above the floor at lift 0); the fused topic carries
// the estimate (the observation itself, first view) as iteration 1.
TEST_F(NbvPlannerOnTopics, SendsTheCoresNextViewAndTheFusedEstimate) {
  const Eigen::Matrix3d cov = view_covariance();
  view({{"ball/red", kBall, cov}}, kRig, 1.0);

  nbv::PlannerOptions o;
  o.nbv.mobility = nbv::Mobility::kHolonomic3D;
  o.nbv.max_yaw_step_rad = deg_to_rad(30.0);
  o.arrive_position_m = 0.02;
  o.arrive_yaw_rad = deg_to_rad(2.0);
  nbv::Planner core(o, nbv::stereo_rig_model(nbv::StereoRig{}));
  const auto it = core.on_view({{"ball/red", 0, kBall, cov}}, kRig, Time::from_seconds(1.0));
  ASSERT_TRUE(it && it->step && !it->step->converged);
  const Eigen::Isometry3d& v = it->step->next_view;
  const nbv::BodyGoal expected =
      nbv::holonomic_goal(v.translation().x(), v.translation().y(), v.translation().z(),
                          nbv::look_yaw(v), kPi / 2, 0.45);
  std::optional<ros_msg::PoseStamped> goal;
  ASSERT_TRUE(test::wait_until(
      [&] {
        test::drain(goal_, [&](const auto& s) { goal = s.data; });
        return goal.has_value();
      },
      "a goal"));
  EXPECT_NEAR(goal->pose.position.x, expected.x_m, 1e-9);
  EXPECT_NEAR(goal->pose.position.y, expected.y_m, 1e-9);
  EXPECT_NEAR(goal->pose.position.z, expected.lift_m, 1e-9);
  EXPECT_NEAR(angle_diff(dds::yaw_of(goal->pose.orientation), expected.yaw_rad), 0.0, 1e-9);

  std::optional<std::pair<std::uint32_t, Eigen::Vector3d>> fused;
  ASSERT_TRUE(test::wait_until(
      [&] {
        test::drain(fused_, [&](const auto& s) {
          ASSERT_EQ(s.data.targets._length, 1u);
          fused = {s.data.header.seq, dds::to_eigen(s.data.targets._buffer[0].position)};
        });
        return fused.has_value();
      },
      "a fused estimate"));
  EXPECT_EQ(fused->first, 1u);
  EXPECT_NEAR((fused->second - kBall).norm(), 0.0, 1e-12);
  EXPECT_TRUE(status_.wait_for_counter("goals", 1));
}

// A NaN target and a singular one beside a good one: both refused by name, listed as rejected,
// the goal finite. Then a view with a NaN rig pose: skipped, no goal.
TEST_F(NbvPlannerOnTopics, BadInputIsCountedAndNeverCommanded) {
  const Eigen::Matrix3d cov = view_covariance();
  view({{"ball/red", kBall, cov},
        {"ball/blue", Eigen::Vector3d(kNaN, 0.0, 0.5), cov},
        {"ball/green", kBall, Eigen::Matrix3d::Zero()}},
       kRig, 1.0);
  std::vector<std::string> rejected;
  ASSERT_TRUE(test::wait_until(
      [&] {
        test::drain(fused_, [&](const auto& s) {
          for (const auto* r : dds::as_span(s.data.rejected)) rejected.emplace_back(r);
        });
        return rejected.size() == 2;
      },
      "two rejected observations"));
  EXPECT_EQ(rejected[0], "ball/blue: not_finite");
  EXPECT_EQ(rejected[1], "ball/green: singular_covariance");
  ASSERT_TRUE(status_.wait_for_counter("refused_not_finite", 1));
  ASSERT_TRUE(status_.wait_for_counter("refused_singular_covariance", 1));
  int goals = 0;
  ASSERT_TRUE(test::wait_until(
      [&] {
        test::drain(goal_, [&](const auto& s) {
          ++goals;
          const auto& q = s.data.pose;
          EXPECT_TRUE(std::isfinite(q.position.x) && std::isfinite(q.position.y) &&
                      std::isfinite(q.position.z) && std::isfinite(dds::yaw_of(q.orientation)));
        });
        return goals == 1;
      },
      "one goal"));

  Eigen::Isometry3d bad = kRig;
  bad.translation().x() = kNaN;
  view({{"ball/red", kBall, cov}}, bad, 2.0);
  ASSERT_TRUE(status_.wait_for_counter("views_skipped", 1));
  std::this_thread::sleep_for(200ms);
  test::drain(goal_, [&](const auto&) { ++goals; });
  EXPECT_EQ(goals, 1);
  EXPECT_EQ(status_.last().last_error, "");
}

// The rig's camera_info (f 650 px, cx 310, cy 245, b 0.25 m) replaces the parameters' 700 px /
// 0.20 m: the goal is the core's with those intrinsics, not with the parameters'.
TEST_F(NbvPlannerWithCameraInfo, PlansWithTheRigsCameraInfo) {
  nbv::StereoRig info;
  info.f_px = 650.0;
  info.cx_px = 310.0;
  info.cy_px = 245.0;
  info.baseline_m = 0.25;
  publish(info);
  ASSERT_TRUE(status_.wait_for_counter("camera_info_applied", 1));
  EXPECT_NEAR(status_.last().counter("intrinsics_f_px"), 650.0, 1e-9);
  EXPECT_NEAR(status_.last().counter("intrinsics_baseline_m"), 0.25, 1e-12);
  const Eigen::Matrix3d cov = view_covariance();
  view({{"ball/red", kBall, cov}}, kRig, 1.0);
  const nbv::BodyGoal expected = core_goal(info, cov);
  const nbv::BodyGoal with_parameters = core_goal(nbv::StereoRig{}, cov);
  ASSERT_GT(std::hypot(expected.x_m - with_parameters.x_m, expected.y_m - with_parameters.y_m),
            1e-4);  // the intrinsics change the plan: the test can tell them apart
  const auto goal = wait_goal();
  ASSERT_TRUE(goal);
  EXPECT_NEAR(goal->pose.position.x, expected.x_m, 1e-9);
  EXPECT_NEAR(goal->pose.position.y, expected.y_m, 1e-9);
  EXPECT_NEAR(goal->pose.position.z, expected.lift_m, 1e-9);
  EXPECT_EQ(status_.last().counter("camera_info_invalid"), 0.0);
}

// A camera_info pair without a baseline (right P[3] = 0), then a right side with a NaN focal
// length, then a left side with f = 0: each refused and counted, none applied; the planner keeps
// the parameters' intrinsics (the goal is the core's with the default rig).
TEST_F(NbvPlannerWithCameraInfo, BadCameraInfoIsRefusedByNameAndCounted) {
  nbv::StereoRig no_baseline;
  no_baseline.baseline_m = 0.0;
  publish(no_baseline);
  ASSERT_TRUE(status_.wait_for_counter("camera_info_invalid", 1));
  nbv::StereoRig nan_f;
  nan_f.f_px = kNaN;
  right_info_.write(*camera_info(nan_f, true));
  ASSERT_TRUE(status_.wait_for_counter("camera_info_invalid", 2));
  nbv::StereoRig zero_f;
  zero_f.f_px = 0.0;
  left_info_.write(*camera_info(zero_f, false));
  ASSERT_TRUE(status_.wait_for_counter("camera_info_invalid", 3));
  const Eigen::Matrix3d cov = view_covariance();
  view({{"ball/red", kBall, cov}}, kRig, 1.0);
  const nbv::BodyGoal expected = core_goal(nbv::StereoRig{}, cov);
  const auto goal = wait_goal();
  ASSERT_TRUE(goal);
  EXPECT_NEAR(goal->pose.position.x, expected.x_m, 1e-9);
  EXPECT_NEAR(goal->pose.position.y, expected.y_m, 1e-9);
  EXPECT_EQ(status_.last().counter("camera_info_applied"), 0.0);
  EXPECT_EQ(status_.last().last_error, "");
}
