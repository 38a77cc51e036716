// The sim_camera component on topics, on the wall clock: ground truth in, images and frame truth
// out. markers_removed_at_s counts from the run's start on the component's clock (0 in lockstep,
// the wall time at start in wall mode), as world_sim's times do: with the wall clock the tags are
// in view at first and gone after the removal time (they were never drawn when the removal time
// was taken as absolute: 1 s after the UNIX epoch).
#include <gtest/gtest.h>

#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/sim/geometry.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/running_host.hpp"

void encircle_register_component_sim_camera(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

TEST(SimCameraComponent, WallClockTagsAreRemovedRelativeToTheStart) {
  runtime::Registry reg;
  encircle_register_component_sim_camera(reg);
  const int domain = test::unique_domain();
  const Time started = runtime::wall_now();
  test::RunningHost host(
      reg, domain,
      "      - type: sim_camera\n"
      "        name: cam\n"
      "        params: {robot: r1, markers_removed_at_s: 1.5, frame_truth: true,\n"
      "                 frame_truth_period_s: 0, fps: 10}\n");
  dds::Participant p(test::loopback(domain));
  dds::QosProfile reliable;
  reliable.reliability = dds::Reliability::kReliable;
  reliable.depth = 50;
  dds::Writer<msg::GroundTruth> truth(p, "rt/sim/ground_truth", reliable);
  dds::Reader<msg::FrameTruth> frames(p, "rt/sim/r1/frame_truth", reliable);
  ASSERT_TRUE(truth.wait_for_readers(1, 10s));
  ASSERT_TRUE(frames.wait_for_writers(1, 10s));

  // The robot 2 m in front of the tags, its camera (90° left of the heading) facing them.
  const sim::Pose2D base{0.95, -1.5, 0.0};
  const Eigen::Isometry3d T_world_camera = sim::camera_pose_in_world(base, sim::CameraMount{});
  // Marker pixels per frame against the frame's stamp relative to the start.
  std::vector<std::pair<double, int>> seen;
  std::uint32_t seq = 0;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline) {
    const Time now = runtime::wall_now();
    if ((now - started) > std::chrono::milliseconds(3500)) break;
    dds::Sample<msg::GroundTruth> g;
    dds::fill_header(g->header, now, seq++, "world");
    auto* r = dds::resize_sequence(g->robots, 1);
    dds::set_string(r[0].name, "r1");
    r[0].pose = dds::to_pose(Eigen::Isometry3d(Eigen::Translation3d(base.x_m, base.y_m, 0.0)));
    r[0].camera_pose = dds::to_pose(T_world_camera);
    g->target_pose =
        dds::to_pose(Eigen::Isometry3d(Eigen::Translation3d(5.0, 3.5, 0.0)));  // out of view
    g->target_height_m = 0.86;
    g->target_radius_m = 0.2;
    truth.write(*g);
    std::this_thread::sleep_for(100ms);
    for (const auto& f : frames.take()) {
      const auto png = dds::as_span(f.data.labels_png);
      const cv::Mat labels = cv::imdecode(
          cv::Mat(1, static_cast<int>(png.size()), CV_8U, const_cast<std::uint8_t*>(png.data())),
          cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(labels.empty());
      seen.emplace_back(to_seconds(dds::from_msg_time(f.data.header.stamp) - started),
                        cv::countNonZero(labels == 2));
    }
  }
  host.stop();
  // Removal at 1.5 s after the component started (which is after `started`): frames before
  // 1.4 s show the tags, frames after 2.0 s (start + margin for the host's set-up) do not.
  int before = 0, after = 0;
  for (const auto& [t, n] : seen) {
    if (t < 1.4) {
      ++before;
      EXPECT_GT(n, 1000) << "tags missing at t = " << t << " s";
    } else if (t > 2.5) {
      ++after;
      EXPECT_EQ(n, 0) << "tags still drawn at t = " << t << " s";
    }
  }
  EXPECT_GE(before, 3);
  EXPECT_GE(after, 3);
}
