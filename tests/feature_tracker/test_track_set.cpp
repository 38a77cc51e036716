// The packed track set (issue 16): the tracker's descriptors (births and re-checks, equal to a
// BRIEF computed on that frame, which is what CoSLAM computes from the image), the codec's round
// trip and quantisation, its size per track, and every refusal of a bad set.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <set>

#include "encircle/core/check.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/feature_tracker/occlusion_scene.hpp"
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/feature_tracker/tracker.hpp"
#include "encircle/test/errors.hpp"

namespace encircle::feature_tracker {
namespace {

Time stamp_of(int k) {
  return Time::from_seconds(k / 30.0);
}

/// The message of the InvalidArgument `f` throws must name `what` (tests/support's error_of).
void expect_throws_naming(const std::function<void()>& f, const std::string& what) {
  EXPECT_THAT(test::error_of<InvalidArgument>(f), ::testing::HasSubstr(what));
}

TEST(TrackerDescriptors, BirthsAndRechecksCarryTheDescriptorOfThatFrame) {
  // Every birth brings its descriptor in its birth frame; a track's next one comes with the
  // re-check every recheck_interval_frames frames; each equals BRIEF computed on that frame.
  OcclusionSceneOptions so;
  so.max_frames = 40;
  const OcclusionScene scene(so);
  TrackerOptions o;
  FeatureTracker tr(o);
  BriefExtractor brief(o.brief);
  std::map<std::uint64_t, int> last_sent;  // track id -> frame its last descriptor came in
  for (int k = 0; k <= 40; ++k) {
    const cv::Mat img = scene.render(k);
    const TrackerFrame f = tr.process(img, stamp_of(k));
    brief.set_image(img);
    std::map<std::uint64_t, cv::Point2f> pos;
    std::set<std::uint64_t> born;
    for (const auto& t : f.tracks) {
      pos[t.id] = cv::Point2f(t.x_px, t.y_px);
      if (t.status == TrackStatus::kNew) born.insert(t.id);
    }
    std::set<std::uint64_t> sent;
    for (const auto& d : f.descriptors) {
      ASSERT_EQ(pos.count(d.id), 1u) << "descriptor of a track not live, frame " << k;
      ASSERT_TRUE(sent.insert(d.id).second) << "two descriptors of track " << d.id;
      EXPECT_EQ(d.descriptor, brief.compute(pos[d.id])) << "track " << d.id << " frame " << k;
      last_sent[d.id] = k;
    }
    for (std::uint64_t id : born) EXPECT_EQ(sent.count(id), 1u) << "birth " << id << " frame " << k;
    // No live track goes longer than one re-check interval without a descriptor.
    for (const auto& [id, p] : pos) {
      ASSERT_EQ(last_sent.count(id), 1u);
      EXPECT_LE(k - last_sent[id], o.recheck_interval_frames) << "track " << id;
    }
    EXPECT_LT(f.descriptors.size(), f.tracks.size() / 4 + born.size() + 1)
        << "only births and due re-checks, frame " << k;
  }
}

TEST(TrackerDescriptors, NoneWithoutTheRecheck) {
  OcclusionSceneOptions so;
  so.max_frames = 5;
  const OcclusionScene scene(so);
  TrackerOptions o;
  o.recheck_interval_frames = 0;
  FeatureTracker tr(o);
  for (int k = 0; k <= 5; ++k)
    EXPECT_TRUE(tr.process(scene.render(k), stamp_of(k)).descriptors.empty());
}

TrackSetData some_set(int n) {
  TrackSetData d;
  d.stamp = Time::from_seconds(12.5);
  d.camera = "r1";
  d.frame_id = "r1/camera";
  d.width = 640;
  d.height = 480;
  d.image_seq = 77;
  for (int i = 0; i < n; ++i) {
    Track t;
    t.id = 5000000000ull + static_cast<std::uint64_t>(i);  // beyond 32 bits: the low ones go out
    t.x_px = std::fmod(13.37f * static_cast<float>(i), 639.0f);
    t.y_px = std::fmod(7.919f * static_cast<float>(i), 479.0f);
    t.age_frames = static_cast<std::uint32_t>(i % 3 == 0 ? 0 : i * 1000);
    t.status = t.age_frames == 0 ? TrackStatus::kNew : TrackStatus::kTracked;
    d.tracks.push_back(t);
  }
  for (int i = 0; i < n; i += 7) {
    TrackDescriptor td;
    td.id = d.tracks[static_cast<std::size_t>(i)].id;
    for (std::size_t b = 0; b < td.descriptor.size(); ++b)
      td.descriptor[b] = static_cast<std::uint8_t>(i * 31 + static_cast<int>(b));
    d.descriptors.push_back(td);
  }
  d.markers_detected = true;
  d.markers.push_back(MarkerCornersPx{3, {1.5f, 2.25f, 100.f, 2.f, 100.f, 90.f, 1.f, 91.f}});
  return d;
}

TEST(TrackSetCodec, RoundTripKeepsEverythingButRoundsPositionsTo1Over64Px) {
  const TrackSetData d = some_set(500);
  dds::Sample<msg::TrackSet> s;
  to_msg(d, 42, *s);
  EXPECT_EQ(s->position_scale, 64);
  const TrackSetData r = from_msg(*s, "test");
  EXPECT_EQ(r.stamp, d.stamp);
  EXPECT_EQ(r.seq, 42u);
  EXPECT_EQ(r.camera, "r1");
  EXPECT_EQ(r.frame_id, "r1/camera");
  EXPECT_EQ(r.width, 640u);
  EXPECT_EQ(r.height, 480u);
  EXPECT_EQ(r.image_seq, 77u);
  ASSERT_EQ(r.tracks.size(), d.tracks.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < d.tracks.size(); ++i) {
    EXPECT_EQ(r.tracks[i].id, d.tracks[i].id & 0xffffffffull);
    EXPECT_EQ(r.tracks[i].age_frames, std::min<std::uint32_t>(d.tracks[i].age_frames, 65535u));
    EXPECT_EQ(r.tracks[i].status, d.tracks[i].status);
    worst = std::max({worst, std::abs(double(r.tracks[i].x_px) - d.tracks[i].x_px),
                      std::abs(double(r.tracks[i].y_px) - d.tracks[i].y_px)});
  }
  EXPECT_LE(worst, 0.5 / 64 + 1e-6);
  EXPECT_GT(worst, 0.0);  // the positions were rounded, not sent as floats
  ASSERT_EQ(r.descriptors.size(), d.descriptors.size());
  for (std::size_t i = 0; i < d.descriptors.size(); ++i) {
    EXPECT_EQ(r.descriptors[i].id, d.descriptors[i].id & 0xffffffffull);
    EXPECT_EQ(r.descriptors[i].descriptor, d.descriptors[i].descriptor);
  }
  EXPECT_TRUE(r.markers_detected);
  ASSERT_EQ(r.markers.size(), 1u);
  EXPECT_EQ(r.markers[0].id, 3);
  EXPECT_EQ(r.markers[0].corners, d.markers[0].corners);
  // Decoded sets re-encode to the same bytes (sync re-publishes what it received).
  dds::Sample<msg::TrackSet> s2;
  to_msg(r, r.seq, *s2);
  EXPECT_EQ(dds::serialize(dds::TypeSupport<msg::TrackSet>::descriptor(), &*s),
            dds::serialize(dds::TypeSupport<msg::TrackSet>::descriptor(), &*s2));
}

TEST(TrackSetCodec, TenBytesATrackAndThirtySixADescriptor) {
  // XCDR1: 4 (id) + 2 (x) + 2 (y) + 2 (age) per track, 4 + 32 per descriptor; the arrays' four
  // length words and the header are fixed. So 1000 tracks are 10 kB, not FeatureTracks' 24 kB.
  TrackSetData a = some_set(1000), b = some_set(2000);
  a.descriptors.clear();
  b.descriptors.clear();
  a.markers.clear();
  b.markers.clear();
  dds::Sample<msg::TrackSet> sa, sb;
  to_msg(a, 0, *sa);
  to_msg(b, 0, *sb);
  EXPECT_EQ(serialized_size(*sb) - serialized_size(*sa), 10u * 1000u);
  const std::size_t fixed = serialized_size(*sa) - 10u * 1000u;
  EXPECT_LT(fixed, 120u);
  for (int i = 0; i < 10; ++i) a.descriptors.push_back(TrackDescriptor{a.tracks[i].id, {}});
  dds::Sample<msg::TrackSet> sd;
  to_msg(a, 0, *sd);
  EXPECT_EQ(serialized_size(*sd) - serialized_size(*sa), 36u * 10u);
}

TEST(TrackSetCodec, PositionScaleFitsTheImage) {
  EXPECT_EQ(position_scale_for(640, 480), 64);
  EXPECT_EQ(position_scale_for(1024, 768), 64);  // 1023 * 64 = 65472
  EXPECT_EQ(position_scale_for(1025, 768), 32);
  EXPECT_EQ(position_scale_for(8192, 4320), 8);
  EXPECT_EQ(position_scale_for(16, 16), 1024);
  expect_throws_naming([] { position_scale_for(0, 480); }, "0x480");
  expect_throws_naming([] { position_scale_for(70000, 480); }, "[1, 65536]");
}

TEST(TrackSetCodec, EncodingRefusesWhatCannotBeSent) {
  TrackSetData d = some_set(20);
  d.tracks[4].x_px = 640.0f;  // past the last column
  dds::Sample<msg::TrackSet> s;
  expect_throws_naming([&] { to_msg(d, 0, *s); }, "track 5000000004");
  d = some_set(20);
  d.tracks[2].y_px = std::nanf("");
  expect_throws_naming([&] { to_msg(d, 0, *s); }, "outside the 640x480 image");
  d = some_set(20);
  d.descriptors.push_back(TrackDescriptor{99, {}});
  expect_throws_naming([&] { to_msg(d, 0, *s); }, "descriptor of track 99");
}

TEST(TrackSetCodec, DecodingRefusesABadSetNamingTheField) {
  const TrackSetData d = some_set(20);
  const auto broken = [&](const std::function<void(msg::TrackSet&)>& damage,
                          const std::string& what) {
    dds::Sample<msg::TrackSet> s;
    to_msg(d, 0, *s);
    damage(*s);
    expect_throws_naming([&] { from_msg(*s, "robot r1"); }, what);
    expect_throws_naming([&] { from_msg(*s, "robot r1"); }, "robot r1");
  };
  broken([](msg::TrackSet& m) { dds::resize_sequence(m.x, 19); }, "ids, x, y and age have 20, 19");
  broken([](msg::TrackSet& m) { dds::resize_sequence(m.age, 21); }, "must be equal");
  broken([](msg::TrackSet& m) { dds::resize_sequence(m.descriptors, 95); }, "95 descriptor bytes");
  broken([](msg::TrackSet& m) { m.position_scale = 48; }, "position_scale 48");
  broken([](msg::TrackSet& m) { m.position_scale = 0; }, "position_scale 0");
  broken([](msg::TrackSet& m) { m.position_scale = 2048; }, "[1, 1024]");
  broken([](msg::TrackSet& m) { m.width = 0; }, "image size 0x480");
  broken([](msg::TrackSet& m) { m.x._buffer[3] = 640 * 64; }, "track 705032707");
  broken([](msg::TrackSet& m) { m.y._buffer[1] = 65535; }, "outside the 640x480 image");
  broken([](msg::TrackSet& m) { m.ids._buffer[5] = m.ids._buffer[6]; }, "appears twice");
  broken([](msg::TrackSet& m) { m.descriptor_ids._buffer[1] = 12; }, "descriptor of track 12");
  broken([](msg::TrackSet& m) { m.markers._buffer[0].corners[5] = std::nanf(""); },
         "marker 3 corner 2 is not finite");
}

}  // namespace
}  // namespace encircle::feature_tracker
