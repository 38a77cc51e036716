// The camera component end to end in a Container on a unique loopback domain, observed by
// readers: images and the latched camera info, the status counters, the folder "unplugged" and
// plugged back mid-run, fatal configuration errors reported as ERROR with their message, the
// end of a folder ending the run, and deterministic stamps in a lockstep run.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <thread>

#include "camera_test_utils.hpp"
#include "encircle/camera/calibration.hpp"
#include "encircle/camera/jpeg.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/test/dds_test.hpp"

// Defined by ENCIRCLE_REGISTER_COMPONENT(camera, ...) in camera_component.cpp.
void encircle_register_component_camera(encircle::runtime::Registry& r);

using namespace encircle;
using namespace encircle::runtime;
using encircle::camera::test::ScratchDir;
using namespace std::chrono_literals;

namespace {

const Registry& registry() {
  static const Registry r = [] {
    Registry x;
    encircle_register_component_camera(x);
    return x;
  }();
  return r;
}

struct Topics {
  std::string image = encircle::test::unique_topic("image");
  std::string info = encircle::test::unique_topic("camera_info");
};

std::string manifest(int domain, const std::string& params, const std::string& clock = "") {
  return "system: t\ndomain: " + std::to_string(domain) +
         "\ndds_config: " + std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml\n" +
         clock + "hosts:\n  a:\n    components:\n      - type: camera\n        name: cam_r1\n" +
         "        params: {" + params + "}\n";
}

std::string params(const Topics& t, const std::string& extra) {
  return "robot: r1, image_topic: " + t.image + ", camera_info_topic: " + t.info + ", " + extra;
}

RunOptions quiet(double seconds) {
  RunOptions o;
  o.run_dir = ::testing::TempDir();
  o.duration = seconds_to_duration(seconds);
  o.install_signal_handlers = false;
  return o;
}

dds::QosProfile keep_all(dds::Reliability r = dds::Reliability::kBestEffort) {
  dds::QosProfile q;
  q.reliability = r;
  q.history = dds::HistoryKind::kKeepAll;
  return q;
}

dds::QosProfile latched_reader() {
  dds::QosProfile q;
  q.reliability = dds::Reliability::kReliable;
  q.durability = dds::Durability::kTransientLocal;
  q.history = dds::HistoryKind::kKeepLast;
  q.depth = 1;
  return q;
}

struct Image {
  std::int64_t stamp_ns;
  std::string format;
  std::string frame_id;
  cv::Mat image;
};

std::vector<Image> drain_images(dds::Reader<ros_msg::CompressedImage>& r) {
  std::vector<Image> out;
  for (int i = 0; i < 1000; ++i) {
    auto s = r.take();
    if (s.raw_count() == 0) break;
    for (const auto& x : s) {
      const auto bytes = dds::as_span(x.data.data);
      out.push_back({dds::from_msg_time(x.data.header.stamp).ns,
                     std::string(dds::view(x.data.format)),
                     std::string(dds::view(x.data.header.frame_id)), camera::decode_image(bytes)});
    }
  }
  return out;
}

struct Status {
  std::uint8_t state = 255;
  std::string last_error;
  std::map<std::string, double> counters;
};

// The last status of component cam_r1.
Status last_status(dds::Reader<msg::ComponentStatus>& r) {
  Status st;
  for (int i = 0; i < 1000; ++i) {
    auto s = r.take();
    if (s.raw_count() == 0) break;
    for (const auto& x : s) {
      if (dds::view(x.data.component) != "cam_r1") continue;
      st.state = x.data.state;
      st.last_error = std::string(dds::view(x.data.last_error));
      st.counters.clear();
      for (const auto& c : dds::as_span(x.data.counters))
        st.counters[std::string(dds::view(c.name))] = c.value;
    }
  }
  return st;
}

void write_calibration(const std::string& path, int w, int h) {
  std::ofstream(path) << camera::to_yaml(
      camera::pinhole_calibration(w, h, 60.0, 61.0, 32.0, 24.0, "r1_cam"));
}

}  // namespace

// 5 frames at 20 Hz (P = 50 ms) for 1 s: about 20 images, every stamp on the 50 ms schedule of
// the first, the content following the slot (slot k shows frame k mod 5), the camera info once
// with the calibration's numbers, and the status counting what was published.
TEST(CameraComponent, PublishesImagesAndLatchedCameraInfo) {
  ScratchDir dir;
  camera::test::write_folder(dir.path() / "seq", 5);
  write_calibration(dir.str("cal.yaml"), 64, 48);
  const int domain = encircle::test::unique_domain();
  const Topics t;
  auto dep = validate(
      load_manifest_string(
          manifest(domain, params(t, "source: folder, path: " + dir.str("seq") +
                                         ", fps: 20, calibration_file: " + dir.str("cal.yaml"))),
          "inline.yaml"),
      registry());
  dds::Participant obs(encircle::test::loopback(domain));
  dds::Reader<ros_msg::CompressedImage> images(obs, t.image, keep_all());
  dds::Reader<ros_msg::CameraInfo> info(obs, t.info, latched_reader());
  dds::Reader<msg::ComponentStatus> status(obs, "rt/encircle/status",
                                           keep_all(dds::Reliability::kReliable));
  Container c(dep, "a", quiet(1.0));
  const auto res = c.run();
  ASSERT_EQ(res.exit_code, 0) << res.reason;
  std::this_thread::sleep_for(100ms);

  const auto got = drain_images(images);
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

  auto ci = info.take();
  int n_info = 0;
  for (const auto& x : ci) {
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
  }
  EXPECT_EQ(n_info, 1);

  const auto st = last_status(status);
  EXPECT_EQ(st.state, encircle_msg_STATE_FINALIZED);
  EXPECT_EQ(st.last_error, "");
  EXPECT_EQ(st.counters.at("frames"), static_cast<double>(got.size()));  // loopback: nothing lost
  EXPECT_EQ(st.counters.at("out.image"), static_cast<double>(got.size()));
  EXPECT_EQ(st.counters.at("source_losses"), 0.0);
  EXPECT_GT(st.counters.at("jpeg_bytes"), 0.0);
}

// The folder disappears 0.4 s into the run and comes back at 0.9 s (reconnect 0.1 s): the
// component stays ACTIVE, counts one loss, failed re-opens and one recovery, and images resume.
TEST(CameraComponent, UnpluggedFolderIsCountedAndRecovers) {
  ScratchDir dir;
  const auto seq = dir.path() / "seq";
  const auto hidden = dir.path() / "hidden";
  camera::test::write_folder(seq, 5);
  const int domain = encircle::test::unique_domain();
  const Topics t;
  auto dep = validate(
      load_manifest_string(manifest(domain, params(t, "source: folder, path: " + seq.string() +
                                                          ", fps: 20, reconnect_period_s: 0.1")),
                           "inline.yaml"),
      registry());
  dds::Participant obs(encircle::test::loopback(domain));
  dds::Reader<ros_msg::CompressedImage> images(obs, t.image, keep_all());
  dds::Reader<msg::ComponentStatus> status(obs, "rt/encircle/status",
                                           keep_all(dds::Reliability::kReliable));
  Container c(dep, "a", quiet(1.5));
  std::thread unplug([&] {
    std::this_thread::sleep_for(400ms);
    std::filesystem::rename(seq, hidden);
    std::this_thread::sleep_for(500ms);
    std::filesystem::rename(hidden, seq);
  });
  const auto res = c.run();
  unplug.join();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
  std::this_thread::sleep_for(100ms);

  const auto got = drain_images(images);
  ASSERT_GE(got.size(), 4u);
  // The outage shows as one gap of several periods; images follow it.
  std::int64_t longest_gap = 0;
  std::size_t after_gap = 0;
  for (std::size_t i = 1; i < got.size(); ++i) {
    const std::int64_t gap = got[i].stamp_ns - got[i - 1].stamp_ns;
    if (gap > longest_gap) longest_gap = gap, after_gap = got.size() - i;
  }
  EXPECT_GE(longest_gap, 200'000'000) << "an outage of about 0.5 s";
  EXPECT_GE(after_gap, 2u) << "images resumed after the folder came back";

  const auto st = last_status(status);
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
    const int domain = encircle::test::unique_domain();
    const Topics t;
    auto dep = validate(load_manifest_string(manifest(domain, params(t, k.extra)), "inline.yaml"),
                        registry());
    dds::Participant obs(encircle::test::loopback(domain));
    dds::Reader<msg::ComponentStatus> status(obs, "rt/encircle/status",
                                             keep_all(dds::Reliability::kReliable));
    Container c(dep, "a", quiet(0.3));
    const auto res = c.run();
    EXPECT_EQ(res.exit_code, 1) << res.reason;
    std::this_thread::sleep_for(50ms);
    const auto st = last_status(status);
    EXPECT_EQ(st.state, encircle_msg_STATE_ERROR);
    EXPECT_EQ(st.last_error, k.error);
  }
}

// Without fail_if_unavailable a missing device is not fatal: ACTIVE, disconnected, retried.
TEST(CameraComponent, MissingDeviceIsRetriedWhenAllowed) {
  const int domain = encircle::test::unique_domain();
  const Topics t;
  auto dep = validate(
      load_manifest_string(
          manifest(domain, params(t,
                                  "source: device, device: '99', fail_if_unavailable: false, "
                                  "reconnect_period_s: 0.05")),
          "inline.yaml"),
      registry());
  dds::Participant obs(encircle::test::loopback(domain));
  dds::Reader<msg::ComponentStatus> status(obs, "rt/encircle/status",
                                           keep_all(dds::Reliability::kReliable));
  Container c(dep, "a", quiet(0.6));
  const auto res = c.run();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
  std::this_thread::sleep_for(50ms);
  const auto st = last_status(status);
  EXPECT_EQ(st.state, encircle_msg_STATE_FINALIZED);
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
  const int domain = encircle::test::unique_domain();
  const Topics t;
  auto dep =
      validate(load_manifest_string(
                   manifest(domain, params(t, "source: folder, path: " + dir.str("seq") +
                                                  ", fps: 20, loop: false, end_run_at_end: true")),
                   "inline.yaml"),
               registry());
  dds::Participant obs(encircle::test::loopback(domain));
  dds::Reader<ros_msg::CompressedImage> images(obs, t.image, keep_all());
  Container c(dep, "a", quiet(30));
  const auto res = c.run();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
  EXPECT_NE(res.reason.find("cam_r1: end of image folder '" + dir.str("seq") + "'"),
            std::string::npos)
      << res.reason;
  EXPECT_LT(res.wall_seconds, 10.0);
  std::this_thread::sleep_for(100ms);
  const auto got = drain_images(images);
  ASSERT_EQ(got.size(), 3u);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(camera::test::identify(got[static_cast<std::size_t>(i)].image), i);
}

// Lockstep (simulation time from 0, 10 ms ticks) at 10 Hz: stamps are exactly k·100 ms, and two
// runs publish identical stamps and bytes.
TEST(CameraComponent, LockstepStampsAreExactAndDeterministic) {
  ScratchDir dir;
  cv::imwrite(dir.str("a.png"), camera::test::textured_image({64, 48}, 1));
  cv::imwrite(dir.str("b.png"), camera::test::textured_image({64, 48}, 2));
  auto run_once = [&](int domain) {
    const Topics t;
    auto dep = validate(
        load_manifest_string(
            manifest(domain, params(t, "source: folder, path: " + dir.str() + ", fps: 10"),
                     "clock: {mode: lockstep, step: 10ms, master: a, join_timeout: 20s}\n"),
            "inline.yaml"),
        registry());
    dds::Participant obs(encircle::test::loopback(domain));
    dds::Reader<ros_msg::CompressedImage> images(obs, t.image,
                                                 keep_all(dds::Reliability::kReliable));
    Container c(dep, "a", quiet(1.0));
    const auto res = c.run();
    EXPECT_EQ(res.exit_code, 0) << res.reason;
    std::this_thread::sleep_for(100ms);
    std::vector<std::pair<std::int64_t, std::vector<std::uint8_t>>> out;
    for (int i = 0; i < 100; ++i) {
      auto s = images.take();
      if (s.raw_count() == 0) break;
      for (const auto& x : s) {
        const auto b = dds::as_span(x.data.data);
        out.emplace_back(dds::from_msg_time(x.data.header.stamp).ns,
                         std::vector<std::uint8_t>(b.begin(), b.end()));
      }
    }
    return out;
  };
  const auto a = run_once(encircle::test::unique_domain());
  ASSERT_GE(a.size(), 9u);
  for (std::size_t k = 0; k < a.size(); ++k)
    EXPECT_EQ(a[k].first, static_cast<std::int64_t>(k) * 100'000'000) << k;
  const auto b = run_once(encircle::test::unique_domain() + 1);
  EXPECT_EQ(a, b);
}

TEST(CameraComponent, ManifestRejectsBadParameters) {
  const int domain = encircle::test::unique_domain();
  const Topics t;
  auto bad = [&](const std::string& extra) -> std::string {
    try {
      validate(load_manifest_string(manifest(domain, params(t, extra)), "inline.yaml"), registry());
    } catch (const ConfigurationError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_NE(
      bad("source: usb").find("parameter 'source' = 'usb': must be one of device, video, folder"),
      std::string::npos);
  EXPECT_NE(
      bad("source: folder, path: /x, fps: 0").find("an image folder needs a playback rate > 0"),
      std::string::npos);
  EXPECT_NE(bad("source: video").find("camera.source.path: needs the video file"),
            std::string::npos);
  EXPECT_NE(bad("source: device, jpeg_quality: 0")
                .find("parameter 'jpeg_quality' = 0: must be in [1, 100]"),
            std::string::npos);
  EXPECT_NE(bad("source: device, fourcc: MJPEG").find("camera.source.fourcc"), std::string::npos);
  EXPECT_EQ(bad("source: device"), "(no error)");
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
