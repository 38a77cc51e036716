// feature_tracker component: the CoSLAM front-end on topics, so tracking can run on the robot
// (the SFU system sent features, not images, over WiFi; seed 000 §III-A.2) or at the base.
//   reads  rt/<camera>/camera/image/compressed  sensor_msgs/CompressedImage (sensor_stream)
//   writes rt/<camera>/camera/tracks            encircle::msg::FeatureTracks (state)
// Counters report the bytes in (JPEG) and out (tracks) per frame: the bandwidth of each option.
// With packed: true (issue 16, distributed CoSLAM) it writes instead the packed track set the
// back-end maps from (track_set.hpp: ~10 B a track plus the descriptors of births and re-checks):
//   writes rt/<camera>/camera/track_set         encircle::msg::TrackSet (sensor_stream)
// and with markers: true it also detects the AR tags on every frame and sends their corners until
//   reads  rt/slam/status                       encircle::msg::SlamStatus (state)
// reports the back-end initialised (it needs them only to fix the world frame).

#include <chrono>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/feature_tracker/marker_corners.hpp"
#include "encircle/feature_tracker/markers.hpp"
#include "encircle/feature_tracker/to_msg.hpp"
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/feature_tracker/tracker.hpp"
#include "encircle/io/image_decode.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::feature_tracker {
namespace {

struct Params {
  std::string camera;
  std::string input;     // default rt/<camera>/camera/image/compressed
  std::string output;    // default rt/<camera>/camera/tracks (packed: rt/<camera>/camera/track_set)
  bool packed = false;   // the packed TrackSet for distributed CoSLAM instead of FeatureTracks
  bool markers = false;  // packed: AR-tag corners until rt/slam/status says initialised
  std::string status = "rt/slam/status";
  TrackerOptions tracker;
  std::string input_topic() const {
    return input.empty() ? "rt/" + camera + "/camera/image/compressed" : input;
  }
  std::string output_topic() const {
    if (!output.empty()) return output;
    return "rt/" + camera + (packed ? "/camera/track_set" : "/camera/tracks");
  }
  void validate() const {
    OptionChecker c("feature_tracker");
    c.require(!camera.empty(), "camera", "must name the camera (robot)");
    // The back-end matches tracks by the descriptors the re-checks compute (births included).
    c.require(!packed || tracker.recheck_interval_frames > 0, "recheck_interval_frames",
              "must be > 0 with packed: the track set carries the re-check descriptors");
    c.require(!markers || packed, "markers", "needs packed: true");
    c.nested([&] { tracker.validate(); });
    c.throw_if_any();
  }
};

using T = TrackerOptions;

/// Larger than any camera the tracker is meant for (the SFU robots' were 640x480; 8K is 7680):
/// a bigger declared size is a damaged or hostile image, not a frame.
constexpr int kMaxImageSidePx = 8192;

class FeatureTrackerComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "FAST + pyramidal KLT tracking with BRIEF re-check of false tracks (seed 000 §III-A.2); "
        "images in, "
        "per-frame feature tracks out");
    d.param("camera", &Params::camera, "", "camera (robot) name").required();
    d.param("input", &Params::input, "",
            "image topic (default rt/<camera>/camera/image/compressed)");
    d.param(
        "output", &Params::output, "",
        "tracks topic (default rt/<camera>/camera/tracks; packed: rt/<camera>/camera/track_set)");
    d.param("packed", &Params::packed, "",
            "publish the packed TrackSet (ids, 1/64 px positions, ages, new descriptors) for "
            "distributed CoSLAM instead of FeatureTracks");
    d.param("markers", &Params::markers, "",
            "packed: detect AR tags and send their corners until the back-end is initialised");
    d.param("status", &Params::status, "", "CoSLAM status topic (markers: stop once initialised)");
    // Ranges: TrackerOptions::validate(), not here.
    d.param("max_features", &Params::tracker, &T::max_features, "1",
            "tracks kept alive (paper: ~1000)");
    d.param("fast_threshold", &Params::tracker, &T::fast_threshold, "grey levels",
            "FAST threshold (SFU: 20)");
    d.param("lk_window_px", &Params::tracker, &T::lk_window_px, "px", "LK window side (SFU: 15)");
    d.param("lk_max_level", &Params::tracker, &T::lk_max_level, "1",
            "LK pyramid levels above the base (SFU: 3)");
    d.param("max_displacement_px", &Params::tracker, &T::max_displacement_px, "px",
            "motion gate (SFU: 40)");
    d.param("forward_backward_check", &Params::tracker, &T::forward_backward_check, "",
            "track back and compare");
    d.param("recheck_interval_frames", &Params::tracker, &T::recheck_interval_frames, "frames",
            "BRIEF re-check period (paper: 10; 0 = off)");
    d.param("brief_max_hamming", &Params::tracker, &T::brief_max_hamming, "bits",
            "re-check threshold (SFU: 30)");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<ros_msg::CompressedImage>("image", o.input_topic(), "sensor_stream", "camera images");
      // sensor_stream, not state: a 1000-feature set is 24 KB, ~19 WiFi-sized datagrams, and a
      // best-effort reader loses it if any one is lost (docs/qos.md, "Feature tracks").
      if (o.packed) {
        p.writes<msg::TrackSet>("track_set", o.output_topic(), "sensor_stream",
                                "packed track sets per frame (distributed CoSLAM)");
      } else {
        p.writes<msg::FeatureTracks>("tracks", o.output_topic(), "sensor_stream",
                                     "live feature tracks per frame");
      }
      if (o.markers) p.reads<msg::SlamStatus>("status", o.status, "state", "CoSLAM status");
    });
  }

  explicit FeatureTrackerComponent(runtime::Context& ctx)
      : ctx_(ctx), p_(ctx.options<Options>()), tracker_(p_.tracker) {
    if (p_.packed) {
      set_pub_ = &ctx.publisher<msg::TrackSet>("track_set");
    } else {
      pub_ = &ctx.publisher<msg::FeatureTracks>("tracks");
    }
    if (p_.markers) {
      ctx.subscribe<msg::SlamStatus>(
          "status", [this](const msg::SlamStatus& m, const runtime::SampleMeta&) {
            if (m.initialized && !base_initialized_) {
              base_initialized_ = true;
              ctx_.log().info("CoSLAM reports initialised: marker detection stops");
            }
          });
    }
    ctx.subscribe<ros_msg::CompressedImage>(
        "image",
        [this](const ros_msg::CompressedImage& m, const runtime::SampleMeta&) { on_image(m); });
  }

 private:
  void on_image(const ros_msg::CompressedImage& m) {
    const auto data = dds::as_span(m.data);
    // The declared size is read before decoding (issue 14): an image that claims more than any
    // camera this tracker serves is refused without allocating it.
    io::DecodedImage d = io::decode_compressed_image(
        data, io::ImageExpectation{0, 0, kMaxImageSidePx}, io::ImageColour::grey);
    if (d.refusal == io::ImageRefusal::too_large) {
      ++ctx_.counter("oversized_images");
      ctx_.log().warn("image ({}) {}: skipped", dds::view(m.format), d.why);
      return;
    }
    if (!d.ok()) {
      ++ctx_.counter("undecodable_images");
      ctx_.log().warn("image ({}) could not be decoded ({}): skipped", dds::view(m.format), d.why);
      return;
    }
    const cv::Mat& grey = d.image;
    const Time stamp = dds::from_msg_time(m.header.stamp);
    const TrackerFrame f = tracker_.process(grey, stamp);
    double bytes = 0.0;
    if (p_.packed) {
      TrackSetData ts = make_track_set(f, p_.camera, dds::view(m.header.frame_id));
      if (p_.markers && !base_initialized_) {
        const auto t0 = std::chrono::steady_clock::now();
        ts.markers_detected = true;
        append_markers(detect_markers(grey), ts);
        ctx_.counter("marker_ms") =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
      }
      dds::Sample<msg::TrackSet> s;
      to_msg(ts, set_pub_->next_seq(), *s);
      set_pub_->publish(*s);
      bytes = static_cast<double>(serialized_size(*s));
      ctx_.counter("descriptors") = static_cast<double>(ts.descriptors.size());
    } else {
      dds::Sample<msg::FeatureTracks> s;
      to_msg(f, p_.camera, dds::view(m.header.frame_id), pub_->next_seq(), *s);
      pub_->publish(*s);
      bytes = static_cast<double>(
          dds::serialize(dds::TypeSupport<msg::FeatureTracks>::descriptor(), &*s).size());
    }
    ++ctx_.counter("frames");
    ctx_.counter("tracks") = static_cast<double>(f.tracks.size());
    ctx_.counter("track_ms") = f.times.total_ms;
    ctx_.counter("image_bytes_per_frame") = static_cast<double>(data.size());
    ctx_.counter("tracks_bytes_per_frame") = bytes;
    // Totals (a run's means: total / frames), for the bandwidth and robot-side cost figures.
    ctx_.counter("image_bytes_total") += static_cast<double>(data.size());
    ctx_.counter("tracks_bytes_total") += bytes;
    ctx_.counter("track_ms_total") += f.times.total_ms;
  }

  runtime::Context& ctx_;
  const Options& p_;
  FeatureTracker tracker_;
  runtime::Publisher<msg::FeatureTracks>* pub_ = nullptr;
  runtime::Publisher<msg::TrackSet>* set_pub_ = nullptr;
  bool base_initialized_ = false;
};

}  // namespace
}  // namespace encircle::feature_tracker

ENCIRCLE_REGISTER_COMPONENT(feature_tracker, encircle::feature_tracker::FeatureTrackerComponent)
