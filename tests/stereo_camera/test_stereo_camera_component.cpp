// The stereo_camera component on topics, end to end with stereo_target (issue 11's real-rig
// path): a rendered rectified pair with two balls and a marker, un-rectified through a known
// calibration into two image folders -> stereo_camera (rectifies with the calibration files) ->
// stereo_target (detects, triangulates, world through the rig pose) -> targets within a bound of
// truth. Also: the published camera_info is the rectified pair; a lost side shows DEGRADED and
// recovers; a bad calibration is the component's ERROR naming the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/test/harness.hpp"
#include "encircle/test/stereo_rig.hpp"

void encircle_register_component_stereo_camera(encircle::runtime::Registry&);
void encircle_register_component_stereo_target(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;
using ::testing::HasSubstr;

namespace {

// The rig 1 m above the world origin looking along world +x (rig z -> world x, rig x -> world
// −y, rig y -> world −z), as in stereo_target's tests.
Eigen::Isometry3d rig_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(0, 0, 1);
  return T;
}

struct Truth {
  std::string id;
  Eigen::Vector3d p_rig;
};

class StereoCameraOnTopics : public ::testing::Test {
 protected:
  void SetUp() override {
    pair_ = test::calibrated_stereo_rig();
    test::RenderBall red;
    red.centre_rig_m = {0.15, 0.05, 2.0};
    test::RenderBall green;
    green.centre_rig_m = {-0.3, -0.1, 2.5};
    green.bgr = {40, 200, 40};
    test::RenderMarker m;
    m.id = 4;
    m.centre_rig_m = {0.0, 0.2, 1.8};
    truth_ = {{"ball/red", red.centre_rig_m},
              {"ball/green", green.centre_rig_m},
              {"aruco/4", m.centre_rig_m}};
    const auto rendered = test::render_pair(test::render_options_of(pair_), {red, green}, {m});
    left_dir_ = dir_.folder("left", {test::unrectify(rendered.left, pair_.left)});
    right_dir_ = dir_.folder("right", {test::unrectify(rendered.right, pair_.right)});
    cal_dir_ = dir_.calibration("cal", pair_);
  }

  void start(const std::string& extra = {}) {
    host_.emplace(
        reg_, domain_,
        "- type: stereo_camera\n  name: cam\n  params: {rig: rig1, left_source: folder, "
        "right_source: folder, left_path: '" +
            left_dir_ + "', right_path: '" + right_dir_ + "', fps: 10, calibration_dir: '" +
            cal_dir_ + "', reconnect_period_s: 0.2" + extra +
            "}\n"
            "- type: stereo_target\n  name: st\n  params: {rig: rig1, marker_ids: [4]}\n");
    host_->start();
  }

  void send_pose() {
    dds::Sample<ros_msg::PoseWithCovarianceStamped> s;
    dds::fill_header(s->header, runtime::wall_now(), "world");
    s->pose.pose = dds::to_pose(rig_pose());
    pose_.write(*s);
  }

  geometry::StereoPair pair_;
  std::vector<Truth> truth_;
  test::StereoScratch dir_;
  std::string left_dir_, right_dir_, cal_dir_;
  runtime::Registry reg_ = test::registry_with(
      {encircle_register_component_stereo_camera, encircle_register_component_stereo_target});
  int domain_ = test::unique_domain();
  dds::Participant p_{test::loopback(domain_)};
  test::StatusMonitor cam_status_{p_, "cam"};
  test::StatusMonitor st_status_{p_, "st"};
  std::optional<test::ComponentHost> host_;
  dds::Writer<ros_msg::PoseWithCovarianceStamped> pose_{p_, "rt/rig1/camera/pose",
                                                        test::profile("state")};
  dds::Reader<msg::StereoTargets> targets_{p_, "rt/stereo/rig1/targets",
                                           test::observer_of("state")};
  dds::Reader<ros_msg::CameraInfo> right_info_{p_, "rt/rig1/right/camera_info",
                                               test::observer_of("latched")};
};

}  // namespace

TEST_F(StereoCameraOnTopics, FoldersThroughStereoTargetToTargetsNearTruth) {
  start();
  ASSERT_TRUE(test::readers_matched(pose_));
  // The published right camera_info: the rectified model, P[3] = -f b of the calibration.
  std::optional<std::array<double, 12>> right_p;
  ASSERT_TRUE(test::wait_until(
      [&] {
        right_info_.wait_for_data(50ms);
        test::drain(right_info_, [&](const auto& s) {
          std::array<double, 12> p{};
          for (int i = 0; i < 12; ++i) p[static_cast<std::size_t>(i)] = s.data.p[i];
          right_p = p;
        });
        return right_p.has_value();
      },
      "the right camera_info"));
  EXPECT_EQ(*right_p, pair_.right.p);

  // Poses keep coming (the pairs wait for one at or after their stamp); take the first targets
  // with all three.
  std::optional<std::vector<std::pair<std::string, Eigen::Vector3d>>> found;
  ASSERT_TRUE(test::wait_until(
      [&] {
        send_pose();
        targets_.wait_for_data(30ms);
        test::drain(targets_, [&](const auto& s) {
          std::vector<std::pair<std::string, Eigen::Vector3d>> v;
          for (const auto& t : dds::as_span(s.data.targets))
            v.emplace_back(std::string(dds::view(t.target_id)), dds::to_eigen(t.position));
          if (!found && v.size() == truth_.size()) found = v;
        });
        return found.has_value();
      },
      "targets of all three from the real-rig path"));
  const Eigen::Isometry3d T = rig_pose();
  for (const auto& t : truth_) {
    const auto it =
        std::find_if(found->begin(), found->end(), [&](const auto& f) { return f.first == t.id; });
    ASSERT_NE(it, found->end()) << t.id;
    const double err = (it->second - T * t.p_rig).norm();
    std::printf(
        "%s at %.2f m: error %.1f mm through un-rectify -> stereo_camera -> stereo_target\n",
        t.id.c_str(), t.p_rig.norm(), err * 1e3);
    EXPECT_LT(err, 0.03) << t.id;  // 3 cm at 2-2.5 m (single view, two resamplings)
  }
  EXPECT_TRUE(cam_status_.wait_for_counter("pairs", 2));
  EXPECT_EQ(cam_status_.last().state, encircle_msg_STATE_ACTIVE);
  EXPECT_EQ(cam_status_.last().counter("unpaired_left"), 0.0);
  EXPECT_EQ(st_status_.last().counter("camera_info_invalid"), 0.0);
}

TEST_F(StereoCameraOnTopics, ALostSideIsDegradedThenRecovers) {
  start();
  ASSERT_TRUE(cam_status_.wait_for_counter("pairs", 1));
  std::filesystem::rename(left_dir_, left_dir_ + ".away");
  ASSERT_TRUE(cam_status_.wait_until(
      [](const auto& s) {
        return s.state == encircle_msg_STATE_DEGRADED &&
               s.last_error == "left camera lost (re-opening)";
      },
      "DEGRADED: left camera lost"));
  EXPECT_EQ(cam_status_.last().counter("left_connected"), 0.0);
  const double pairs = cam_status_.last().counter("pairs");
  std::filesystem::rename(left_dir_ + ".away", left_dir_);
  ASSERT_TRUE(cam_status_.wait_until(
      [&](const auto& s) {
        return s.state == encircle_msg_STATE_ACTIVE && s.counter("pairs") > pairs;
      },
      "ACTIVE again with new pairs"));
  EXPECT_GE(cam_status_.last().counter("left_reopens"), 1.0);
}

TEST_F(StereoCameraOnTopics, ABadCalibrationIsAnErrorNamingTheFile) {
  std::ofstream(cal_dir_ + "/right.yaml") << "image_width: 640\n";
  start();
  ASSERT_TRUE(cam_status_.wait_for_state(encircle_msg_STATE_ERROR));
  EXPECT_THAT(cam_status_.last().last_error, HasSubstr("right.yaml"));
  EXPECT_THAT(cam_status_.last().last_error, HasSubstr("missing key 'image_height'"));
}
