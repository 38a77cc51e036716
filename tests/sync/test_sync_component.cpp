// The sync component on topics: two cameras' images in, frame sets out; one camera going silent
// does not stall the other, and the set says which camera is missing; track sets (issue 16)
// paired the same way.
#include <gtest/gtest.h>

#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_sync(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

void send(dds::Writer<ros_msg::CompressedImage>& w, Time stamp, std::uint8_t marker) {
  dds::Sample<ros_msg::CompressedImage> s;
  dds::fill_header(s->header, stamp, "cam");
  dds::set_string(s->format, "jpeg");
  const std::vector<std::uint8_t> data(100, marker);
  dds::assign_sequence(s->data, std::span<const std::uint8_t>(data));
  w.write(*s);
}

}  // namespace

TEST(SyncComponent, PairsCamerasAndKeepsGoingWhenOneFallsSilent) {
  const auto reg = test::registry_with({encircle_register_component_sync});
  const int domain = test::unique_domain();
  test::ComponentHost host(
      reg, domain,
      "- type: sync\n"
      "  name: sync\n"
      "  params: {cameras: [ca, cb], silence_timeout_s: 0.3, output: rt/test/sets}\n");
  dds::Participant p(test::loopback(domain));
  test::StatusMonitor status(p, "sync");
  host.start();
  dds::Writer<ros_msg::CompressedImage> wa(p, "rt/ca/camera/image/compressed",
                                           test::profile("sensor_stream"));
  dds::Writer<ros_msg::CompressedImage> wb(p, "rt/cb/camera/image/compressed",
                                           test::profile("sensor_stream"));
  dds::Reader<msg::FrameSet> sets(p, "rt/test/sets", test::observer_of("sensor_stream"));
  ASSERT_TRUE(test::readers_matched(wa));
  ASSERT_TRUE(test::readers_matched(wb));
  ASSERT_TRUE(test::writers_matched(sets));

  // 20 frames from both at 30 Hz, camera b 4 ms later than a; then 40 from camera a alone. The
  // sends are paced in wall time: silence is judged on the wall clock.
  const Time t0 = Time::from_seconds(100.0);
  for (int k = 0; k < 20; ++k) {
    const Time ta = t0 + std::chrono::milliseconds(33 * k);
    send(wa, ta, 1);
    send(wb, ta + 4ms, 2);
    std::this_thread::sleep_for(10ms);
  }
  for (int k = 20; k < 60; ++k) {
    send(wa, t0 + std::chrono::milliseconds(33 * k), 1);
    std::this_thread::sleep_for(20ms);
  }
  int complete = 0, without_b = 0;
  const auto count = [&](const auto& s) {
    const auto frames = dds::as_span(s.data.frames);
    if (frames.size() == 2) {
      ++complete;
      EXPECT_EQ(dds::view(frames[0].camera), "ca");
      EXPECT_EQ(dds::view(frames[1].camera), "cb");
      EXPECT_NEAR(s.data.spread_s, 0.004, 1e-6);
      EXPECT_EQ(dds::as_span(frames[1].data)[0], 2);
    } else if (frames.size() == 1) {
      ++without_b;
      const auto silent = dds::as_span(s.data.silent_cameras);
      ASSERT_EQ(silent.size(), 1u);
      EXPECT_EQ(dds::view(silent[0]), "cb");
    }
  };
  // Every pair but possibly the edges (18 of 20), then camera a keeps going alone (10 of 40 at
  // least: the first ones wait out the 0.3 s silence timeout).
  ASSERT_TRUE(test::take_until(sets, 28, count, "frame sets"));
  ASSERT_TRUE(test::wait_until(
      [&] {
        test::drain(sets, count);
        return without_b >= 10;
      },
      "10 sets without camera b", test::kWaitTimeout,
      [&] {
        return std::to_string(complete) + " complete, " + std::to_string(without_b) + " without b";
      }));
  EXPECT_GE(complete, 18);
  // The status counts the sets it published (counters refresh once a second).
  ASSERT_TRUE(status.wait_for_counter("sets", complete + without_b));
  EXPECT_GE(status.last().counter("incomplete_sets"), without_b);
  EXPECT_EQ(status.last().state, encircle_msg_STATE_ACTIVE);
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}

TEST(SyncComponent, TrackSetsArePairedLikeFrames) {
  // input: tracks (distributed CoSLAM, issue 16): two robots' TrackSets in, TrackFrameSets out on
  // rt/slam/track_set, each set as its robot sent it; a set that does not decode is counted and
  // dropped, and the other camera's sets go on.
  const auto reg = test::registry_with({encircle_register_component_sync});
  const int domain = test::unique_domain();
  test::ComponentHost host(
      reg, domain,
      "- type: sync\n"
      "  name: sync\n"
      "  params: {cameras: [ca, cb], input: tracks, silence_timeout_s: 0.3}\n");
  dds::Participant p(test::loopback(domain));
  test::StatusMonitor status(p, "sync");
  host.start();
  dds::Writer<msg::TrackSet> wa(p, "rt/ca/camera/track_set", test::profile("sensor_stream"));
  dds::Writer<msg::TrackSet> wb(p, "rt/cb/camera/track_set", test::profile("sensor_stream"));
  dds::Reader<msg::TrackFrameSet> sets(p, "rt/slam/track_set", test::observer_of("sensor_stream"));
  ASSERT_TRUE(test::readers_matched(wa));
  ASSERT_TRUE(test::readers_matched(wb));
  ASSERT_TRUE(test::writers_matched(sets));
  const auto send_set = [](dds::Writer<msg::TrackSet>& w, const std::string& cam, Time stamp,
                           std::uint32_t seq, bool broken) {
    feature_tracker::TrackSetData d;
    d.stamp = stamp;
    d.camera = cam;
    d.frame_id = cam + "/camera";
    d.width = 640;
    d.height = 480;
    d.image_seq = seq;
    for (std::uint64_t i = 1; i <= 50; ++i) {
      feature_tracker::Track t;
      t.id = i;
      t.x_px = 10.0f + static_cast<float>(i) + 0.25f;
      t.y_px = 20.0f;
      t.age_frames = seq;
      d.tracks.push_back(t);
    }
    d.descriptors.push_back(feature_tracker::TrackDescriptor{3, {}});
    dds::Sample<msg::TrackSet> s;
    feature_tracker::to_msg(d, seq, *s);
    if (broken) s->position_scale = 3;
    w.write(*s);
  };
  const Time t0 = Time::from_seconds(100.0);
  for (std::uint32_t k = 0; k < 20; ++k) {
    const Time ta = t0 + std::chrono::milliseconds(33 * k);
    send_set(wa, "ca", ta, k, false);
    send_set(wb, "cb", ta + 4ms, k, k >= 10 && k < 13);  // three of b's sets do not decode
    std::this_thread::sleep_for(10ms);
  }
  int complete = 0, without_b = 0;
  const auto count = [&](const auto& s) {
    const auto ts = dds::as_span(s.data.sets);
    ASSERT_GE(ts.size(), 1u);
    const auto a = feature_tracker::from_msg(ts[0], "test");
    EXPECT_EQ(a.camera, "ca");
    EXPECT_EQ(a.seq, a.image_seq);
    ASSERT_EQ(a.tracks.size(), 50u);
    EXPECT_EQ(a.tracks[4].x_px, 15.25f);
    ASSERT_EQ(a.descriptors.size(), 1u);
    if (ts.size() == 2) {
      ++complete;
      EXPECT_EQ(feature_tracker::from_msg(ts[1], "test").camera, "cb");
      EXPECT_NEAR(s.data.spread_s, 0.004, 1e-6);
    } else {
      ++without_b;
      EXPECT_GE(a.image_seq, 9u);
      EXPECT_LE(a.image_seq, 13u);
    }
  };
  // 17 pairs decode (the edges may be cut): at least 15 complete sets, in camera order.
  ASSERT_TRUE(test::take_until(sets, 15, count, "track frame sets"));
  EXPECT_GE(complete, 14);
  ASSERT_TRUE(status.wait_for_counter("bad_track_sets", 3));
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}
