// Sample sizes of the two streams a robot can send (tracker_eval/bandwidth.hpp), against the CDR
// layout counted by hand (XCDR1: 8-byte alignment for 64-bit members, offsets from the start of
// the data, which follows the 4-byte encapsulation header; dds::serialize pads the data to a
// multiple of 4 bytes).
#include <gtest/gtest.h>

#include <vector>

#include "encircle/tracker_eval/bandwidth.hpp"

namespace encircle::tracker_eval {
namespace {

feature_tracker::TrackerFrame frame_with(std::size_t n) {
  feature_tracker::TrackerFrame f;
  f.stamp = Time::from_seconds(12.5);
  f.frame_index = 7;
  f.width_px = 640;
  f.height_px = 480;
  for (std::size_t i = 0; i < n; ++i) {
    feature_tracker::Track t;
    t.id = 1000 + i;
    t.x_px = 1.5f * static_cast<float>(i % 640);
    t.y_px = 0.25f * static_cast<float>(i % 480);
    t.age_frames = static_cast<std::uint32_t>(i % 50);
    t.status =
        i % 3 == 0 ? feature_tracker::TrackStatus::kNew : feature_tracker::TrackStatus::kTracked;
    f.tracks.push_back(t);
  }
  return f;
}

// FeatureTracks with camera "r1", frame_id "r1/camera":
//   stamp sec, nanosec 0–8 | seq 8–12 | frame_id length 12–16, "r1/camera\0" 16–26 |
//   camera (aligned to 28) length 28–32, "r1\0" 32–35 | width 36–40 | height 40–44 |
//   image_seq 44–48 | features length 48–52                       -> 52 bytes with no feature.
//   Feature: id (uint64, aligned to 8) +0–8, x 8–12, y 12–16, age 16–20, status 20–21, so each
//   feature starts 24 bytes after the previous one; the first at 56.
//   n >= 1: data = 56 + 24 (n - 1) + 21 = 24 n + 53, padded to 24 n + 56, + 4 header.
constexpr std::size_t kEmptyTracksBytes = 4 + 52;
std::size_t expected_tracks_bytes(std::size_t n) {
  return n == 0 ? kEmptyTracksBytes : 24 * n + 60;
}

TEST(Bandwidth, FeatureTracksSizeIsTheHandCountedCdrLayout) {
  for (const std::size_t n : {0u, 1u, 2u, 500u, 1000u}) {
    EXPECT_EQ(feature_tracks_bytes(frame_with(n), "r1", "r1/camera", 3), expected_tracks_bytes(n))
        << n << " features";
  }
}

// CompressedImage, frame_id "r1/camera", format "jpeg":
//   stamp 0–8 | frame_id length 8–12, "r1/camera\0" 12–22 | format (aligned to 24) length
//   24–28, "jpeg\0" 28–33 | data (aligned to 36) length 36–40, bytes 40–(40 + N) |
//   padded to 4, + 4 header.
std::size_t expected_image_bytes(std::size_t n) {
  return 4 + 40 + (n + 3) / 4 * 4;
}

TEST(Bandwidth, CompressedImageSizeIsTheJpegPlus44Bytes) {
  for (const std::size_t n : {0u, 1u, 1000u, 1001u, 50000u}) {
    const std::vector<std::uint8_t> jpeg(n, 0xAB);
    EXPECT_EQ(compressed_image_bytes(jpeg, Time::from_seconds(3.0), "r1/camera"),
              expected_image_bytes(n))
        << n << " bytes";
  }
}

TEST(Bandwidth, MbitPerSecondCountsEveryStream) {
  // 24060 B (1000 features) · 8 bit · 30 Hz · 3 robots = 17 323 200 bit/s.
  EXPECT_DOUBLE_EQ(mbit_per_s(24060.0, 30.0, 3), 17.3232);
  EXPECT_DOUBLE_EQ(mbit_per_s(0.0, 30.0, 3), 0.0);
}

}  // namespace
}  // namespace encircle::tracker_eval
