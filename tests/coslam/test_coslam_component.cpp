// The coslam component on topics, fed bad input: an invalid camera_info is refused and CoSLAM
// waits for a valid one; an image whose size disagrees with its camera_info, or that does not
// decode, leaves that camera out of the set; a set with no usable image is dropped. Each is
// counted on rt/encircle/status and none of them puts the component into ERROR.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/running_host.hpp"

void encircle_register_component_coslam(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

struct Status {
  int state = -1;
  std::string last_error;
  std::map<std::string, double> counters;
};

double counter(const Status& s, const std::string& name) {
  const auto it = s.counters.find(name);
  return it == s.counters.end() ? 0.0 : it->second;
}

void send_info(dds::Writer<ros_msg::CameraInfo>& w, const std::string& cam, double fx) {
  dds::Sample<ros_msg::CameraInfo> s;
  dds::fill_header(s->header, Time::from_seconds(1.0), cam + "/camera");
  s->width = 640;
  s->height = 480;
  dds::set_string(s->distortion_model, "plumb_bob");
  s->k[0] = fx;
  s->k[2] = 320.0;
  s->k[4] = 643.0;
  s->k[5] = 240.0;
  s->k[8] = 1.0;
  w.write(*s);
}

std::vector<std::uint8_t> jpeg(int w, int h, int seed) {
  cv::Mat img(h, w, CV_8UC1);
  cv::theRNG().state = static_cast<std::uint64_t>(seed);
  cv::randu(img, 0, 255);
  std::vector<std::uint8_t> out;
  cv::imencode(".jpg", img, out, {cv::IMWRITE_JPEG_QUALITY, 90});
  return out;
}

void send_set(dds::Writer<msg::FrameSet>& w, const std::vector<std::uint8_t>& a,
              const std::vector<std::uint8_t>& b, Time stamp, std::uint32_t seq) {
  dds::Sample<msg::FrameSet> s;
  dds::fill_header(s->header, stamp, seq, "");
  auto* f = dds::resize_sequence(s->frames, 2);
  const std::vector<std::uint8_t>* data[2] = {&a, &b};
  for (int i = 0; i < 2; ++i) {
    dds::set_string(f[i].camera, i == 0 ? "a" : "b");
    dds::fill_header(f[i].header, stamp, i == 0 ? "a/camera" : "b/camera");
    dds::set_string(f[i].format, "jpeg");
    dds::assign_sequence(f[i].data, std::span<const std::uint8_t>(*data[i]));
  }
  w.write(*s);
}

}  // namespace

TEST(CoSlamComponent, BadInputsAreCountedAndSkippedNeverFatal) {
  runtime::Registry reg;
  encircle_register_component_coslam(reg);
  const int domain = test::unique_domain();
  test::RunningHost host(reg, domain,
                         "      - type: coslam\n"
                         "        name: coslam\n"
                         "        params: {cameras: [a, b], synchronous_ba: true}\n",
                         std::chrono::seconds(60));

  dds::Participant p(test::loopback(domain));
  dds::QosProfile latched;
  latched.reliability = dds::Reliability::kReliable;
  latched.durability = dds::Durability::kTransientLocal;
  dds::QosProfile reliable;
  reliable.reliability = dds::Reliability::kReliable;
  reliable.depth = 8;
  dds::QosProfile keep_all;
  keep_all.reliability = dds::Reliability::kReliable;
  keep_all.history = dds::HistoryKind::kKeepAll;
  dds::QosProfile any;
  any.history = dds::HistoryKind::kKeepAll;
  dds::Writer<ros_msg::CameraInfo> info_a(p, "rt/a/camera/camera_info", latched);
  dds::Writer<ros_msg::CameraInfo> info_b(p, "rt/b/camera/camera_info", latched);
  dds::Writer<msg::FrameSet> sets(p, "rt/slam/frame_set", reliable);
  dds::Reader<msg::ComponentStatus> status(p, "rt/encircle/status", keep_all);
  dds::Reader<msg::SlamStatus> slam_status(p, "rt/slam/status", any);
  ASSERT_TRUE(sets.wait_for_readers(1, 10s));
  ASSERT_TRUE(info_a.wait_for_readers(1, 10s));
  ASSERT_TRUE(info_b.wait_for_readers(1, 10s));

  Status last;
  auto poll_status = [&] {
    for (const auto& x : status.take()) {
      if (dds::view(x.data.component) != "coslam") continue;
      last.state = x.data.state;
      last.last_error = std::string(dds::view(x.data.last_error));
      last.counters.clear();
      for (const auto& c : dds::as_span(x.data.counters))
        last.counters[std::string(dds::view(c.name))] = c.value;
    }
  };
  // Waits (bounded) until the component's status satisfies `ok`.
  auto wait_for = [&](auto ok, const char* what) {
    const auto deadline = std::chrono::steady_clock::now() + 15s;
    while (std::chrono::steady_clock::now() < deadline) {
      status.wait_for_data(200ms);
      poll_status();
      if (ok()) return true;
    }
    ADD_FAILURE() << "timed out waiting for " << what;
    return false;
  };

  const auto good_a = jpeg(640, 480, 1), good_b = jpeg(640, 480, 2);
  std::uint32_t seq = 0;
  double t = 10.0;

  // 1. camera a's calibration is invalid (fx NaN): refused, so sets wait for a valid one.
  send_info(info_a, "a", std::nan(""));
  send_info(info_b, "b", 643.0);
  ASSERT_TRUE(wait_for([&] { return counter(last, "bad_camera_info") >= 1.0; }, "bad_camera_info"));
  send_set(sets, good_a, good_b, Time::from_seconds(t), seq++);
  ASSERT_TRUE(wait_for([&] { return counter(last, "sets_before_calibration") >= 1.0; },
                       "sets_before_calibration"));

  // 2. a valid calibration for a: CoSLAM starts. A set whose second image is 320x240 (its
  // camera_info says 640x480) is processed with camera b left out.
  send_info(info_a, "a", 643.0);
  const auto small_b = jpeg(320, 240, 3);
  bool processed = false;
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (!processed && std::chrono::steady_clock::now() < deadline) {
    t += 1.0 / 30.0;
    send_set(sets, good_a, small_b, Time::from_seconds(t), seq++);
    slam_status.wait_for_data(300ms);
    processed = slam_status.take().raw_count() > 0;
  }
  ASSERT_TRUE(processed) << "no rt/slam/status after a valid calibration";
  ASSERT_TRUE(wait_for([&] { return counter(last, "image_size_mismatches") >= 1.0; },
                       "image_size_mismatches"));

  // 3. Neither image decodes: both counted, the set dropped.
  const std::vector<std::uint8_t> garbage = {0xff, 0xd8, 0x00, 0x01, 0x02};
  const double undecodable_before = counter(last, "undecodable_images");
  t += 1.0 / 30.0;
  send_set(sets, garbage, {}, Time::from_seconds(t), seq++);
  ASSERT_TRUE(
      wait_for([&] { return counter(last, "sets_without_images") >= 1.0; }, "sets_without_images"));
  EXPECT_GE(counter(last, "undecodable_images"), undecodable_before + 2.0);

  // Still running, no error.
  EXPECT_EQ(last.state, encircle_msg_STATE_ACTIVE);
  EXPECT_EQ(last.last_error, "");
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}
