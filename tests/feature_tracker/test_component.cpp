// The feature_tracker component on topics: JPEG images of a translating texture in, tracks out;
// a track keeps its id and moves with the image; an undecodable image is counted, not fatal;
// packed track sets with descriptors and AR-tag corners (distributed CoSLAM, issue 16).
#include <gtest/gtest.h>

#include <map>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_feature_tracker(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

cv::Mat texture(int w, int h) {
  cv::Mat img(h, w, CV_8UC1);
  std::mt19937 rng(7);
  cv::randu(img, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  return img;
}

void send(dds::Writer<ros_msg::CompressedImage>& w, const cv::Mat& img, Time stamp) {
  std::vector<std::uint8_t> jpeg;
  if (!img.empty())
    cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95});
  else
    jpeg = {1, 2, 3};  // not an image
  dds::Sample<ros_msg::CompressedImage> s;
  dds::fill_header(s->header, stamp, "cam/camera");
  dds::set_string(s->format, "jpeg");
  dds::assign_sequence(s->data, std::span<const std::uint8_t>(jpeg));
  w.write(*s);
}

}  // namespace

TEST(FeatureTrackerComponent, TracksFollowTheImageAndKeepTheirIds) {
  const auto reg = test::registry_with({encircle_register_component_feature_tracker});
  const int domain = test::unique_domain();
  test::ComponentHost host(reg, domain,
                           "- type: feature_tracker\n"
                           "  name: tracker\n"
                           "  params: {camera: cam, max_features: 300}\n");
  dds::Participant p(test::loopback(domain));
  test::StatusMonitor status(p, "tracker");
  host.start();
  dds::Writer<ros_msg::CompressedImage> w(p, "rt/cam/camera/image/compressed",
                                          test::profile("sensor_stream"));
  dds::Reader<msg::FeatureTracks> tracks(p, "rt/cam/camera/tracks",
                                         test::observer_of("sensor_stream"));
  ASSERT_TRUE(test::readers_matched(w));
  ASSERT_TRUE(test::writers_matched(tracks));

  // Frame k shows the texture shifted right by 2k px (a 480x360 window of a larger texture).
  const cv::Mat big = texture(700, 400);
  std::vector<std::map<std::uint64_t, cv::Point2f>> frames;
  const auto keep = [&](const auto& s) {
    EXPECT_EQ(dds::view(s.data.camera), "cam");
    EXPECT_EQ(s.data.width, 480u);
    std::map<std::uint64_t, cv::Point2f> m;
    for (const auto& f : dds::as_span(s.data.features)) m[f.id] = {f.x, f.y};
    frames.push_back(std::move(m));
  };
  for (int k = 0; k < 6; ++k) {
    send(w, big(cv::Rect(100 - 2 * k, 20, 480, 360)).clone(), Time::from_seconds(10.0 + k / 30.0));
    // frames are processed one by one: wait for this frame's tracks before sending the next
    ASSERT_TRUE(test::take_until(tracks, 1, keep, "tracks of frame " + std::to_string(k)));
  }
  ASSERT_EQ(frames.size(), 6u);
  EXPECT_GE(frames[0].size(), 200u);
  // Tracks born in frame 0 and alive in frame 5 moved by +10 px in x and 0 in y.
  int checked = 0;
  for (const auto& [id, p0] : frames[0]) {
    auto it = frames[5].find(id);
    if (it == frames[5].end()) continue;
    EXPECT_NEAR(it->second.x - p0.x, 10.0, 0.5) << "track " << id;
    EXPECT_NEAR(it->second.y - p0.y, 0.0, 0.5) << "track " << id;
    ++checked;
  }
  EXPECT_GE(checked, 150);
  // Garbage bytes: counted and skipped, the component stays up and keeps tracking.
  send(w, cv::Mat(), Time::from_seconds(11.0));
  send(w, big(cv::Rect(88, 20, 480, 360)).clone(), Time::from_seconds(11.1));
  ASSERT_TRUE(test::take_until(tracks, 1, keep, "tracks after the undecodable image"));
  ASSERT_TRUE(status.wait_for_counter("undecodable_images", 1));
  EXPECT_EQ(status.last().counter("undecodable_images"), 1.0);
  ASSERT_TRUE(status.wait_for_counter("frames", 7));
  EXPECT_EQ(status.last().state, encircle_msg_STATE_ACTIVE);
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}

TEST(FeatureTrackerComponent, PackedTrackSetsCarryDescriptorsAndTagsUntilTheBaseIsInitialised) {
  // packed: true, markers: true (distributed CoSLAM, issue 16): TrackSets on
  // rt/cam/camera/track_set, each birth with its descriptor, the AR tag in view sent with its
  // corners; once rt/slam/status says initialised, no more marker detection.
  const auto reg = test::registry_with({encircle_register_component_feature_tracker});
  const int domain = test::unique_domain();
  test::ComponentHost host(
      reg, domain,
      "- type: feature_tracker\n"
      "  name: tracker\n"
      "  params: {camera: cam, max_features: 300, packed: true, markers: true}\n");
  dds::Participant p(test::loopback(domain));
  host.start();
  dds::Writer<ros_msg::CompressedImage> w(p, "rt/cam/camera/image/compressed",
                                          test::profile("sensor_stream"));
  dds::Writer<msg::SlamStatus> status_w(p, "rt/slam/status", test::profile("state"));
  dds::Reader<msg::TrackSet> sets(p, "rt/cam/camera/track_set", test::observer_of("sensor_stream"));
  ASSERT_TRUE(test::readers_matched(w));
  ASSERT_TRUE(test::readers_matched(status_w));
  ASSERT_TRUE(test::writers_matched(sets));

  // The texture with ArUco 4x4 marker 7 (120 px, white border) at (300, 120).
  cv::Mat big = texture(700, 400);
  cv::Mat tag;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), 7, 120, tag, 1);
  cv::rectangle(big, cv::Rect(280, 100, 160, 160), cv::Scalar(255), cv::FILLED);
  tag.copyTo(big(cv::Rect(300, 120, 120, 120)));
  std::vector<feature_tracker::TrackSetData> got;
  const auto keep = [&](const auto& s) {
    got.push_back(feature_tracker::from_msg(s.data, "test"));
  };
  for (int k = 0; k < 3; ++k) {
    send(w, big(cv::Rect(100 - 2 * k, 20, 480, 360)).clone(), Time::from_seconds(10.0 + k / 30.0));
    ASSERT_TRUE(test::take_until(sets, 1, keep, "track set of frame " + std::to_string(k)));
  }
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].camera, "cam");
  EXPECT_GE(got[0].tracks.size(), 200u);
  EXPECT_EQ(got[0].descriptors.size(), got[0].tracks.size());  // every track is born in frame 0
  for (const auto& t : got[0].tracks) EXPECT_EQ(t.status, feature_tracker::TrackStatus::kNew);
  for (const auto& d : got) {
    EXPECT_TRUE(d.markers_detected);
    ASSERT_EQ(d.markers.size(), 1u);
    EXPECT_EQ(d.markers[0].id, 7);
    // Corner 0 is the tag's top-left, at (200 + 2k, 100) in the 480x360 window.
    EXPECT_NEAR(d.markers[0].corners[0], 200.0 + 2.0 * static_cast<double>(d.image_seq), 1.5);
    EXPECT_NEAR(d.markers[0].corners[1], 100.0, 1.5);
  }
  // Later frames: only the births and the due re-checks carry descriptors.
  EXPECT_LT(got[2].descriptors.size(), got[2].tracks.size() / 2);

  dds::Sample<msg::SlamStatus> st;
  dds::fill_header(st->header, Time::from_seconds(10.1), 0, "world");
  st->initialized = 1;
  bool stopped = false;
  for (int k = 3; k < 40 && !stopped; ++k) {
    status_w.write(*st);
    send(w, big(cv::Rect(100 - 2 * (k % 20), 20, 480, 360)).clone(),
         Time::from_seconds(10.0 + k / 30.0));
    ASSERT_TRUE(test::take_until(sets, 1, keep, "track set of frame " + std::to_string(k)));
    stopped = !got.back().markers_detected;
  }
  EXPECT_TRUE(stopped) << "marker detection went on after the base reported initialised";
  EXPECT_TRUE(got.back().markers.empty());
  const auto& res = host.stop();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}
