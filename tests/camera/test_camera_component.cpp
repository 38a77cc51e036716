// The camera component end to end in a Container on a unique loopback domain (the harness of
// tests/support), observed by readers: images and the latched camera info, the status counters,
// the folder "unplugged" and plugged back mid-run, fatal configuration errors reported as ERROR
// with their message, the end of a folder ending the run, and deterministic stamps in a lockstep
// run. After a run, the wait for the outputs is bounded by the counts the status reports.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <thread>

#include "camera_test_utils.hpp"
#include "encircle/camera/jpeg.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/test/harness.hpp"

// Defined by ENCIRCLE_REGISTER_COMPONENT(camera, ...) in camera_component.cpp.
void encircle_register_component_camera(encircle::runtime::Registry& r);

using namespace encircle;
using encircle::camera::test::ScratchDir;
using encircle::runtime::Diagnostic;
using encircle::runtime::ParamNode;
using namespace std::chrono_literals;

namespace {

const runtime::Registry& registry() {
  static const runtime::Registry r = test::registry_with({encircle_register_component_camera});
  return r;
}

struct Topics {
  std::string image = test::unique_topic("image");
  std::string info = test::unique_topic("camera_info");
};

/// The component as cam_r1 of robot r1 on the test's topics, with `extra` parameters.
std::string component(const Topics& t, const std::string& extra) {
  return "- type: camera\n  name: cam_r1\n  params: {robot: r1, image_topic: " + t.image +
         ", camera_info_topic: " + t.info + ", " + extra + "}\n";
}

test::HostOptions for_seconds(double seconds) {
  return test::wall_clock(seconds_to_duration(seconds));
}

struct Image {
  std::int64_t stamp_ns;
  std::string format;
  std::string frame_id;
  cv::Mat image;
};

/// Appends every image to `out` (decoded).
auto into(std::vector<Image>& out) {
  return [&out](const auto& x) {
    const auto bytes = dds::as_span(x.data.data);
    out.push_back({dds::from_msg_time(x.data.header.stamp).ns,
                   std::string(dds::view(x.data.format)),
                   std::string(dds::view(x.data.header.frame_id)), camera::decode_image(bytes)});
  };
}

/// After a run: waits for the component's final status, then takes images into `got` until it
/// holds every image the component published (its out.image count).
void take_the_run(test::StatusMonitor& status, dds::Reader<ros_msg::CompressedImage>& images,
                  std::vector<Image>& got) {
  ASSERT_TRUE(status.wait_for_state(encircle_msg_STATE_FINALIZED));
  const auto published = static_cast<std::size_t>(status.last().counter("out.image"));
  ASSERT_GE(published, got.size());
  EXPECT_TRUE(test::take_until(images, published - got.size(), into(got),
                               "images (the status's out.image)"));
}

void write_calibration(const std::string& path, int w, int h) {
  std::ofstream(path) << geometry::calibration_to_yaml(
      geometry::CameraModel::pinhole(w, h, 60.0, 61.0, 32.0, 24.0, "r1_cam"));
}

}  // namespace

// 5 frames at 20 Hz (P = 50 ms) for 1 s: about 20 images, every stamp on the 50 ms schedule of
// the first, the content following the slot (slot k shows frame k mod 5), the camera info once
// with the calibration's numbers, and the status counting what was published.
TEST(CameraComponent, PublishesImagesAndLatchedCameraInfo) {
  ScratchDir dir;
  camera::test::write_folder(dir.path() / "seq", 5);
  write_calibration(dir.str("cal.yaml"), 64, 48);
  const int domain = test::unique_domain();
  const Topics t;
  test::ComponentHost host(registry(), domain,
                           component(t, "source: folder, path: " + dir.str("seq") +
                                            ", fps: 20, calibration_file: " + dir.str("cal.yaml")),
                           for_seconds(1.0));
  dds::Participant obs(test::loopback(domain));
  dds::Reader<ros_msg::CompressedImage> images(obs, t.image, test::observer_of("sensor_stream"));
  dds::Reader<ros_msg::CameraInfo> info(obs, t.info, test::observer_of("latched"));
  test::StatusMonitor status(obs, "cam_r1");
  const auto res = host.run();
  ASSERT_EQ(res.exit_code, 0) << res.reason;

  std::vector<Image> got;
  take_the_run(status, images, got);
  ASSERT_GE(got.size(), 10u);
  const std::int64_t p_ns = 50'000'000;
  for (std::size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(got[i].format, "jpeg");
    EXPECT_EQ(got[i].frame_id, "r1/camera");
    EXPECT_EQ(got[i].image.size(), cv::Size(64, 48));
    const std::int64_t since = got[i].stamp_ns - got[0].stamp_ns;
    EXPECT_EQ(since % p_ns, 0) << "stamp on the schedule";
    EXPECT_EQ(camera::test::identify(got[i].image), static_cast<int>((since / p_ns) % 5));
    if (i > 0) {
      EXPECT_GT(got[i].stamp_ns, got[i - 1].stamp_ns);
    }
  }

  int n_info = 0;
  ASSERT_TRUE(test::take_until(
      info, 1,
      [&](const auto& x) {
        ++n_info;
        EXPECT_EQ(x.data.width, 64u);
        EXPECT_EQ(x.data.height, 48u);
        EXPECT_EQ(dds::view(x.data.distortion_model), "plumb_bob");
        EXPECT_EQ(dds::as_span(x.data.d).size(), 5u);
        EXPECT_DOUBLE_EQ(x.data.k[0], 60.0);
        EXPECT_DOUBLE_EQ(x.data.k[4], 61.0);
        EXPECT_DOUBLE_EQ(x.data.k[2], 32.0);
        EXPECT_DOUBLE_EQ(x.data.p[10], 1.0);
        EXPECT_DOUBLE_EQ(x.data.r[8], 1.0);
        EXPECT_EQ(dds::view(x.data.header.frame_id), "r1/camera");
      },
      "camera_info"));
  EXPECT_EQ(n_info, 1);

  const auto& st = status.last();
  EXPECT_EQ(st.last_error, "");
  EXPECT_EQ(st.counters.at("frames"), static_cast<double>(got.size()));  // loopback: nothing lost
  EXPECT_EQ(st.counters.at("out.image"), static_cast<double>(got.size()));
  EXPECT_EQ(st.counters.at("source_losses"), 0.0);
  EXPECT_GT(st.counters.at("jpeg_bytes"), 0.0);
}

// The folder disappears once 4 images are out and comes back once the component has counted the
// loss and a failed re-open (reconnect every 0.1 s): the component stays ACTIVE, counts one
// loss, failed re-opens and one recovery, and images resume. The outage follows the component's
// own reports, not a schedule, so a slow machine stretches it instead of breaking the test.
TEST(CameraComponent, UnpluggedFolderIsCountedAndRecovers) {
  ScratchDir dir;
  const auto seq = dir.path() / "seq";
  const auto hidden = dir.path() / "hidden";
  camera::test::write_folder(seq, 5);
  const int domain = test::unique_domain();
  const Topics t;
  test::ComponentHost host(
      registry(), domain,
      component(t, "source: folder, path: " + seq.string() + ", fps: 20, reconnect_period_s: 0.1"),
      for_seconds(60.0));
  dds::Participant obs(test::loopback(domain));
  dds::Reader<ros_msg::CompressedImage> images(obs, t.image, test::observer_of("sensor_stream"));
  test::StatusMonitor status(obs, "cam_r1");
  std::vector<Image> got;
  host.start();
  ASSERT_TRUE(test::take_until(images, 4, into(got), "images before the unplug"));
  std::filesystem::rename(seq, hidden);
  ASSERT_TRUE(status.wait_until(
      [](const auto& s) {
        return s.counter("source_losses") >= 1 && s.counter("open_failures") >= 1;
      },
      "to count the loss and a failed re-open"));
  std::filesystem::rename(hidden, seq);
  ASSERT_TRUE(status.wait_for_counter("reopens", 1));
  test::drain(images, into(got));
  const std::size_t at_reopen = got.size();
  ASSERT_TRUE(test::take_until(images, 2, into(got), "images after the folder came back"));
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
  take_the_run(status, images, got);
  ASSERT_GT(got.size(), at_reopen);

  // The outage shows as one gap of several periods (at least the 0.1 s reconnect period and the
  // status round trip); images follow it.
  std::int64_t longest_gap = 0;
  std::size_t after_gap = 0;
  for (std::size_t i = 1; i < got.size(); ++i) {
    const std::int64_t gap = got[i].stamp_ns - got[i - 1].stamp_ns;
    if (gap > longest_gap) longest_gap = gap, after_gap = got.size() - i;
  }
  EXPECT_GE(longest_gap, 200'000'000) << "an outage of several periods";
  EXPECT_GE(after_gap, 2u) << "images resumed after the folder came back";

  const auto& st = status.last();
  EXPECT_EQ(st.state, encircle_msg_STATE_FINALIZED) << st.last_error;
  EXPECT_EQ(st.counters.at("source_losses"), 1.0);
  EXPECT_EQ(st.counters.at("reopens"), 1.0);
  EXPECT_GE(st.counters.at("open_failures"), 1.0);
  EXPECT_GE(st.counters.at("dropped_while_lost"), 2.0);
  EXPECT_GE(st.counters.at("dropped"), st.counters.at("dropped_while_lost"));
  EXPECT_EQ(st.counters.at("connected"), 1.0);
}

// Fatal configuration errors end in ERROR (exit code 1) with the core's message on the status.
TEST(CameraComponent, FatalErrorsAreReportedOnTheStatus) {
  ScratchDir dir;
  camera::test::write_folder(dir.path() / "seq", 2);
  write_calibration(dir.str("cal640.yaml"), 640, 480);
  std::ofstream(dir.str("bad.yaml")) << "image_width: 64\nimage_height: 48\n";
  struct Case {
    const char* name;
    std::string extra;
    std::string error;
  };
  const Case cases[] = {
      {"bad calibration",
       "source: folder, path: " + dir.str("seq") + ", calibration_file: " + dir.str("bad.yaml"),
       "configure: " + dir.str("bad.yaml") + ": missing key 'camera_matrix'"},
      {"missing calibration",
       "source: folder, path: " + dir.str("seq") + ", calibration_file: " + dir.str("none.yaml"),
       "configure: calibration file '" + dir.str("none.yaml") + "' does not exist"},
      {"calibration for another size",
       "source: folder, path: " + dir.str("seq") + ", calibration_file: " + dir.str("cal640.yaml"),
       "configure: image folder '" + dir.str("seq") +
           "' (2 images) delivers 64x48 frames but the calibration is for 640x480"},
      {"missing device", "source: device, device: /dev/video99",
       "configure: V4L2 device /dev/video99 does not exist (camera unplugged? see ls /dev/video*)"},
      {"missing folder", "source: folder, path: " + dir.str("none"),
       "configure: image folder '" + dir.str("none") + "' does not exist"},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.name);
    const int domain = test::unique_domain();
    const Topics t;
    test::ComponentHost host(registry(), domain, component(t, k.extra), for_seconds(0.3));
    dds::Participant obs(test::loopback(domain));
    test::StatusMonitor status(obs, "cam_r1");
    const auto res = host.run();
    EXPECT_EQ(res.exit_code, 1) << res.reason;
    EXPECT_TRUE(status.wait_for_state(encircle_msg_STATE_ERROR));
    EXPECT_EQ(status.last().last_error, k.error);
  }
}

// Without fail_if_unavailable a missing device is not fatal: ACTIVE, disconnected, retried.
TEST(CameraComponent, MissingDeviceIsRetriedWhenAllowed) {
  const int domain = test::unique_domain();
  const Topics t;
  test::ComponentHost host(
      registry(), domain,
      component(
          t, "source: device, device: '99', fail_if_unavailable: false, reconnect_period_s: 0.05"),
      for_seconds(0.6));
  dds::Participant obs(test::loopback(domain));
  test::StatusMonitor status(obs, "cam_r1");
  const auto res = host.run();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
  ASSERT_TRUE(status.wait_for_state(encircle_msg_STATE_FINALIZED));
  const auto& st = status.last();
  EXPECT_EQ(st.counters.at("connected"), 0.0);
  EXPECT_EQ(st.counters.at("source_losses"), 1.0);
  EXPECT_GE(st.counters.at("open_failures"), 2.0);
  EXPECT_EQ(st.counters.at("frames"), 0.0);
}

// 3 images, no loop, end_run_at_end: the run ends by the component's request long before the
// 30 s duration, after exactly 3 images.
TEST(CameraComponent, EndOfFolderEndsTheRun) {
  ScratchDir dir;
  camera::test::write_folder(dir.path() / "seq", 3);
  const int domain = test::unique_domain();
  const Topics t;
  test::ComponentHost host(registry(), domain,
                           component(t, "source: folder, path: " + dir.str("seq") +
                                            ", fps: 20, loop: false, end_run_at_end: true"),
                           for_seconds(30));
  dds::Participant obs(test::loopback(domain));
  dds::Reader<ros_msg::CompressedImage> images(obs, t.image, test::observer_of("sensor_stream"));
  test::StatusMonitor status(obs, "cam_r1");
  const auto res = host.run();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
  EXPECT_NE(res.reason.find("cam_r1: end of image folder '" + dir.str("seq") + "'"),
            std::string::npos)
      << res.reason;
  EXPECT_LT(res.wall_seconds, 10.0);
  std::vector<Image> got;
  take_the_run(status, images, got);
  ASSERT_EQ(got.size(), 3u);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(camera::test::identify(got[static_cast<std::size_t>(i)].image), i);
}

// Lockstep (simulation time from 0, 10 ms ticks) at 10 Hz: stamps are exactly k·100 ms, and two
// runs (each on a domain of its own) publish identical stamps and bytes.
TEST(CameraComponent, LockstepStampsAreExactAndDeterministic) {
  ScratchDir dir;
  cv::imwrite(dir.str("a.png"), camera::test::textured_image({64, 48}, 1));
  cv::imwrite(dir.str("b.png"), camera::test::textured_image({64, 48}, 2));
  auto run_once = [&](int domain) {
    const Topics t;
    test::ComponentHost host(registry(), domain,
                             component(t, "source: folder, path: " + dir.str() + ", fps: 10"),
                             test::lockstep(1s));
    dds::Participant obs(test::loopback(domain));
    dds::Reader<ros_msg::CompressedImage> images(obs, t.image, test::observer_of("sensor_stream"));
    test::StatusMonitor status(obs, "cam_r1");
    const auto res = host.run();
    EXPECT_EQ(res.exit_code, 0) << res.reason;
    std::vector<std::pair<std::int64_t, std::vector<std::uint8_t>>> out;
    EXPECT_TRUE(status.wait_for_state(encircle_msg_STATE_FINALIZED));
    EXPECT_TRUE(test::take_until(
        images, static_cast<std::size_t>(status.last().counter("out.image")),
        [&](const auto& x) {
          const auto b = dds::as_span(x.data.data);
          out.emplace_back(dds::from_msg_time(x.data.header.stamp).ns,
                           std::vector<std::uint8_t>(b.begin(), b.end()));
        },
        "images"));
    return out;
  };
  const auto a = run_once(test::unique_domain(0));
  ASSERT_GE(a.size(), 9u);
  for (std::size_t k = 0; k < a.size(); ++k)
    EXPECT_EQ(a[k].first, static_cast<std::int64_t>(k) * 100'000'000) << k;
  const auto b = run_once(test::unique_domain(1));
  EXPECT_EQ(a, b);
}

TEST(CameraComponent, ManifestRejectsBadParameters) {
  const int domain = test::unique_domain();
  const Topics t;
  auto bad = [&](const std::string& extra) {
    return test::error_of<runtime::ConfigurationError>(
        [&] { test::ComponentHost host(registry(), domain, component(t, extra)); });
  };
  EXPECT_NE(
      bad("source: usb").find("parameter 'source' = 'usb': must be one of device, video, folder"),
      std::string::npos);
  EXPECT_NE(bad("source: folder, path: /x, fps: 0").find("camera.source.fps = 0: must be > 0"),
            std::string::npos);
  EXPECT_NE(bad("source: video").find("camera.source.path: needs the video file"),
            std::string::npos);
  EXPECT_NE(
      bad("source: device, jpeg_quality: 0").find("camera.jpeg_quality = 0: must be in [1, 100]"),
      std::string::npos);
  EXPECT_NE(bad("source: device, fourcc: MJPEG").find("camera.source.fourcc"), std::string::npos);
  EXPECT_EQ(bad("source: device"), "(nothing thrown)");
}

// Without a calibration file there is no camera_info port; with one, it is latched.
TEST(CameraComponent, PortsFollowTheParameters) {
  const auto* type = registry().find("camera");
  ASSERT_NE(type, nullptr);
  std::vector<Diagnostic> errors;
  ParamNode none;
  none.kind = ParamNode::Kind::kMap;
  const auto defaults = type->parse(none, errors);
  ASSERT_TRUE(errors.empty());
  auto ports = type->ports(defaults);
  ASSERT_EQ(ports.size(), 1u);
  EXPECT_EQ(ports[0].topic, "rt/r1/camera/image/compressed");
  EXPECT_EQ(ports[0].profile, "sensor_stream");
  EXPECT_EQ(ports[0].type_name(), "sensor_msgs::msg::dds_::CompressedImage_");

  ParamNode p;
  p.kind = ParamNode::Kind::kMap;
  auto scalar = [](std::string v) {
    ParamNode n;
    n.kind = ParamNode::Kind::kScalar;
    n.scalar = std::move(v);
    return n;
  };
  p.entries = {{"robot", scalar("r7")}, {"calibration_file", scalar("/robot/cal.yaml")}};
  p.key_lines = {1, 2};
  const auto o = type->parse(p, errors);
  ASSERT_TRUE(errors.empty());
  ports = type->ports(o);
  ASSERT_EQ(ports.size(), 2u);
  EXPECT_EQ(ports[0].topic, "rt/r7/camera/image/compressed");
  EXPECT_EQ(ports[1].topic, "rt/r7/camera/camera_info");
  EXPECT_EQ(ports[1].profile, "latched");
  EXPECT_EQ(ports[1].type_name(), "sensor_msgs::msg::dds_::CameraInfo_");
}
