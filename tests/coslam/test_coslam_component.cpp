// The coslam component on topics, fed bad input: an invalid camera_info is refused and CoSLAM
// waits for a valid one; an image whose size disagrees with its camera_info, or that does not
// decode, leaves that camera out of the set; a set with no usable image is dropped. Each is
// counted on rt/encircle/status and none of them puts the component into ERROR. The same for
// track sets (input: track_sets, issue 16).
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
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_coslam(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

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
  const auto reg = test::registry_with({encircle_register_component_coslam});
  const int domain = test::unique_domain();
  test::ComponentHost host(reg, domain,
                           "- type: coslam\n"
                           "  name: coslam\n"
                           "  params: {cameras: [a, b], synchronous_ba: true}\n",
                           test::wall_clock(60s));
  dds::Participant p(test::loopback(domain));
  test::StatusMonitor status(p, "coslam");
  host.start();
  dds::Writer<ros_msg::CameraInfo> info_a(p, "rt/a/camera/camera_info", test::profile("latched"));
  dds::Writer<ros_msg::CameraInfo> info_b(p, "rt/b/camera/camera_info", test::profile("latched"));
  dds::Writer<msg::FrameSet> sets(p, "rt/slam/frame_set", test::profile("sensor_stream"));
  dds::Reader<msg::SlamStatus> slam_status(p, "rt/slam/status", test::observer_of("state"));
  ASSERT_TRUE(test::readers_matched(sets));
  ASSERT_TRUE(test::readers_matched(info_a));
  ASSERT_TRUE(test::readers_matched(info_b));

  const auto good_a = jpeg(640, 480, 1), good_b = jpeg(640, 480, 2);
  std::uint32_t seq = 0;
  double t = 10.0;

  // 1. camera a's calibration is invalid (fx NaN): refused, so sets wait for a valid one.
  send_info(info_a, "a", std::nan(""));
  send_info(info_b, "b", 643.0);
  ASSERT_TRUE(status.wait_for_counter("bad_camera_info", 1));
  send_set(sets, good_a, good_b, Time::from_seconds(t), seq++);
  ASSERT_TRUE(status.wait_for_counter("sets_before_calibration", 1));

  // 2. a valid calibration for a: CoSLAM starts. A set whose second image is 320x240 (its
  // camera_info says 640x480) is processed with camera b left out.
  send_info(info_a, "a", 643.0);
  const auto small_b = jpeg(320, 240, 3);
  // The calibration is latched and arrives on its own writer: resend the set until CoSLAM
  // processes one (each send is one attempt; the wait is bounded).
  ASSERT_TRUE(test::wait_until(
      [&] {
        t += 1.0 / 30.0;
        send_set(sets, good_a, small_b, Time::from_seconds(t), seq++);
        slam_status.wait_for_data(300ms);
        return slam_status.take().raw_count() > 0;
      },
      "rt/slam/status after a valid calibration"));
  ASSERT_TRUE(status.wait_for_counter("image_size_mismatches", 1));

  // 3. Neither image decodes: both counted, the set dropped.
  const std::vector<std::uint8_t> garbage = {0xff, 0xd8, 0x00, 0x01, 0x02};
  const double undecodable_before = status.last().counter("undecodable_images");
  t += 1.0 / 30.0;
  send_set(sets, garbage, {}, Time::from_seconds(t), seq++);
  ASSERT_TRUE(status.wait_for_counter("sets_without_images", 1));
  EXPECT_GE(status.last().counter("undecodable_images"), undecodable_before + 2.0);

  // Still running, no error.
  EXPECT_EQ(status.last().state, encircle_msg_STATE_ACTIVE);
  EXPECT_EQ(status.last().last_error, "");
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}

namespace {

// A track set of camera `cam`: 60 tracks on a 640 x 480 (or w x h) image, one descriptor.
void add_track_set(msg::TrackSet& out, const std::string& cam, Time stamp, std::uint32_t w,
                   std::uint32_t h) {
  feature_tracker::TrackSetData d;
  d.stamp = stamp;
  d.camera = cam;
  d.frame_id = cam + "/camera";
  d.width = w;
  d.height = h;
  for (std::uint64_t i = 1; i <= 60; ++i) {
    feature_tracker::Track t;
    t.id = i;
    t.x_px = static_cast<float>(5 * i);
    t.y_px = static_cast<float>(3 * i);
    d.tracks.push_back(t);
  }
  d.descriptors.push_back(feature_tracker::TrackDescriptor{1, {}});
  feature_tracker::to_msg(d, 0, out);
}

void send_track_set(dds::Writer<msg::TrackFrameSet>& w, Time stamp, std::uint32_t seq,
                    std::uint32_t width_b, bool break_a) {
  dds::Sample<msg::TrackFrameSet> s;
  dds::fill_header(s->header, stamp, seq, "");
  auto* sets = dds::resize_sequence(s->sets, 2);
  add_track_set(sets[0], "a", stamp, 640, 480);
  add_track_set(sets[1], "b", stamp, width_b, 480);
  if (break_a) dds::resize_sequence(sets[0].age, 3);  // arrays of different lengths
  w.write(*s);
}

}  // namespace

TEST(CoSlamComponent, TrackSetInputCountsBadSetsAndNeverDecodesAnImage) {
  // input: track_sets (distributed CoSLAM, issue 16): sets are read from rt/slam/track_set; a
  // camera's set that does not decode, or is for another image size than its camera_info, leaves
  // that camera out; a set with neither camera usable is dropped. Never fatal.
  const auto reg = test::registry_with({encircle_register_component_coslam});
  const int domain = test::unique_domain();
  test::ComponentHost host(reg, domain,
                           "- type: coslam\n"
                           "  name: coslam\n"
                           "  params: {cameras: [a, b], synchronous_ba: true, input: track_sets}\n",
                           test::wall_clock(60s));
  dds::Participant p(test::loopback(domain));
  test::StatusMonitor status(p, "coslam");
  host.start();
  dds::Writer<ros_msg::CameraInfo> info_a(p, "rt/a/camera/camera_info", test::profile("latched"));
  dds::Writer<ros_msg::CameraInfo> info_b(p, "rt/b/camera/camera_info", test::profile("latched"));
  dds::Writer<msg::TrackFrameSet> sets(p, "rt/slam/track_set", test::profile("sensor_stream"));
  dds::Reader<msg::SlamStatus> slam_status(p, "rt/slam/status", test::observer_of("state"));
  ASSERT_TRUE(test::readers_matched(sets));
  ASSERT_TRUE(test::readers_matched(info_a));
  ASSERT_TRUE(test::readers_matched(info_b));
  send_info(info_a, "a", 643.0);
  send_info(info_b, "b", 643.0);
  std::uint32_t seq = 0;
  double t = 10.0;
  // Camera b's set says 320 px wide: b is left out, a's set is processed (not initialised: no
  // tags, no second camera).
  ASSERT_TRUE(test::wait_until(
      [&] {
        t += 1.0 / 30.0;
        send_track_set(sets, Time::from_seconds(t), seq++, 320, false);
        slam_status.wait_for_data(300ms);
        return slam_status.take().raw_count() > 0;
      },
      "rt/slam/status after the calibrations"));
  ASSERT_TRUE(status.wait_for_counter("image_size_mismatches", 1));
  // Camera a's set is damaged and b's is for the wrong size: nothing usable, dropped.
  t += 1.0 / 30.0;
  send_track_set(sets, Time::from_seconds(t), seq++, 320, true);
  ASSERT_TRUE(status.wait_for_counter("bad_track_sets", 1));
  ASSERT_TRUE(status.wait_for_counter("sets_without_tracks", 1));
  EXPECT_EQ(status.last().state, encircle_msg_STATE_ACTIVE);
  EXPECT_EQ(status.last().last_error, "");
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}
