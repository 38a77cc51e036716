// The sim_camera component on topics, on the wall clock: ground truth in, images and frame truth
// out. markers_removed_at_s counts from the run's start on the component's clock (0 in lockstep,
// the wall time at start in wall mode), as world_sim's times do: with the wall clock the tags are
// in view before the removal time and gone after it (they were never drawn when the removal time
// was taken as absolute: 1 s after the UNIX epoch).
//
// The component's start is somewhere between the test's host.start() and its first ACTIVE status
// (building the renderer took 4-9 s on a loaded 2-core machine), so the removal time R lies in
// [started + 1.5 s, active + 1.5 s]. A frame is rendered for the stamp of the ground truth it is
// drawn from, so the test stamps ground truth before the first bound (tags must show) and after
// the second (tags must be gone): the verdict does not depend on how long the start-up took.
#include <gtest/gtest.h>

#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_sim_camera(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

TEST(SimCameraComponent, WallClockTagsAreRemovedRelativeToTheStart) {
  const auto reg = test::registry_with({encircle_register_component_sim_camera});
  const int domain = test::unique_domain();
  test::ComponentHost host(reg, domain,
                           "- type: sim_camera\n"
                           "  name: cam\n"
                           "  params: {robot: r1, markers_removed_at_s: 1.5, frame_truth: true,\n"
                           "           frame_truth_period_s: 0, fps: 10}\n");
  constexpr auto kRemovedAt = std::chrono::milliseconds(1500);
  dds::Participant p(test::loopback(domain));
  test::StatusMonitor status(p, "cam");
  const Time started = runtime::wall_now();
  host.start();
  dds::Writer<msg::GroundTruth> truth(p, "rt/sim/ground_truth", test::profile("truth"));
  dds::Reader<msg::FrameTruth> frames(p, "rt/sim/r1/frame_truth", test::observer_of("truth"));
  ASSERT_TRUE(test::readers_matched(truth));
  ASSERT_TRUE(test::writers_matched(frames));
  ASSERT_TRUE(status.wait_for_state(encircle_msg_STATE_ACTIVE));
  const Time active = status.last().entered.at(encircle_msg_STATE_ACTIVE);

  // The robot 2 m in front of the tags, its camera (90° left of the heading) facing them.
  const geometry::Pose2D base{0.95, -1.5, 0.0};
  const Eigen::Isometry3d T_world_camera =
      geometry::camera_pose_in_world(base, geometry::CameraMount{});
  std::uint32_t seq = 0;
  const auto send_truth = [&](Time stamp) {
    dds::Sample<msg::GroundTruth> g;
    dds::fill_header(g->header, stamp, seq++, "world");
    auto* r = dds::resize_sequence(g->robots, 1);
    dds::set_string(r[0].name, "r1");
    r[0].pose = dds::to_pose(Eigen::Isometry3d(Eigen::Translation3d(base.x_m, base.y_m, 0.0)));
    r[0].camera_pose = dds::to_pose(T_world_camera);
    g->target_pose =
        dds::to_pose(Eigen::Isometry3d(Eigen::Translation3d(5.0, 3.5, 0.0)));  // out of view
    g->target_height_m = 0.86;
    g->target_radius_m = 0.2;
    truth.write(*g);
  };
  // Marker pixels of each frame, by the frame's stamp.
  std::vector<std::pair<Time, int>> seen;
  const auto keep = [&](const auto& f) {
    const auto png = dds::as_span(f.data.labels_png);
    const cv::Mat labels = cv::imdecode(
        cv::Mat(1, static_cast<int>(png.size()), CV_8U, const_cast<std::uint8_t*>(png.data())),
        cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(labels.empty());
    seen.emplace_back(dds::from_msg_time(f.data.header.stamp), cv::countNonZero(labels == 2));
  };
  // Three frames 0.1 s apart (the 10 Hz schedule) ending 0.1 s before the earliest R, then three
  // starting 0.1 s after the latest R; each frame is awaited before the next truth is sent.
  std::vector<Time> stamps;
  for (int k = 3; k >= 1; --k)
    stamps.push_back(started + kRemovedAt - std::chrono::milliseconds(100 * k));
  for (int k = 1; k <= 3; ++k)
    stamps.push_back(active + kRemovedAt + std::chrono::milliseconds(100 * k));
  for (const Time t : stamps) {
    send_truth(t);
    ASSERT_TRUE(test::take_until(frames, 1, keep,
                                 "the frame of the truth stamped " + std::to_string(t.seconds())));
  }
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
  ASSERT_EQ(seen.size(), 6u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(seen[i].first, stamps[i]);
    EXPECT_GT(seen[i].second, 1000)
        << "tags missing " << to_seconds(stamps[i] - started) << " s after the start";
  }
  for (std::size_t i = 3; i < 6; ++i) {
    EXPECT_EQ(seen[i].first, stamps[i]);
    EXPECT_EQ(seen[i].second, 0) << "tags still drawn " << to_seconds(stamps[i] - active)
                                 << " s after ACTIVE";
  }
}
