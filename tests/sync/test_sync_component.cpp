// The sync component on topics: two cameras' images in, frame sets out; one camera going silent
// does not stall the other, and the set says which camera is missing.
#include <gtest/gtest.h>

#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/running_host.hpp"

void encircle_register_component_sync(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

dds::QosProfile sensor() {
  dds::QosProfile q;  // as qos/profiles.yaml sensor_stream: reliable, keep last 2
  q.reliability = dds::Reliability::kReliable;
  q.depth = 2;
  return q;
}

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
  runtime::Registry reg;
  encircle_register_component_sync(reg);
  const int domain = test::unique_domain();
  test::RunningHost host(reg, domain,
                         "      - type: sync\n"
                         "        params: {cameras: [ca, cb], silence_timeout_s: 0.3, output: rt/test/sets}\n");

  dds::Participant p(test::loopback(domain));
  dds::Writer<ros_msg::CompressedImage> wa(p, "rt/ca/camera/image/compressed", sensor());
  dds::Writer<ros_msg::CompressedImage> wb(p, "rt/cb/camera/image/compressed", sensor());
  dds::QosProfile q = sensor();
  q.depth = 100;
  dds::Reader<msg::FrameSet> sets(p, "rt/test/sets", q);
  ASSERT_TRUE(wa.wait_for_readers(1, 10s));
  ASSERT_TRUE(wb.wait_for_readers(1, 10s));
  ASSERT_TRUE(sets.wait_for_writers(1, 10s));

  // 20 frames from both at 30 Hz, camera b 4 ms later than a; then only camera a.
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
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < deadline && without_b < 10) {
    sets.wait_for_data(100ms);
    for (const auto& s : sets.take()) {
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
    }
  }
  EXPECT_GE(complete, 18);   // every pair but possibly the edges
  EXPECT_GE(without_b, 10);  // camera a keeps going alone
}
