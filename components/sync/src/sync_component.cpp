// sync component: approximate-time frame sets of N camera streams for CoSLAM (seed 000 §III-A.1,
// ROS message_filters' ApproximateTime policy plus a silence timeout).
//   reads  rt/<camera>/camera/image/compressed  sensor_msgs/CompressedImage (sensor_stream), per
//   camera writes rt/slam/frame_set                    encircle::msg::FrameSet (sensor_stream)
// With input: tracks (issue 16, the front-end on the robots), the same policy pairs track sets:
//   reads  rt/<camera>/camera/track_set         encircle::msg::TrackSet (sensor_stream), per camera
//   writes rt/slam/track_set                    encircle::msg::TrackFrameSet (sensor_stream)
// A track set that does not decode (feature_tracker::from_msg) is counted and dropped.
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "encircle/feature_tracker/track_set.hpp"

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/sync/approximate_time_sync.hpp"

namespace encircle::sync {
namespace {

/// The manifest's view of the synchroniser: queue_size and age_penalty bind straight into the
/// core's SyncOptions; the durations are given in seconds with 0 meaning "off" and become the
/// core's Duration fields in options().
struct Params {
  std::vector<std::string> cameras{"r1", "r2"};
  std::string input = "images";  // or "tracks": track sets from feature_tracker (issue 16)
  std::string output;            // default rt/slam/frame_set (images), rt/slam/track_set (tracks)
  SyncOptions core;
  double max_interval_s = 0.0;  // 0: unbounded
  double inter_message_lower_bound_s = 0.0;
  double silence_timeout_s = 1.0;  // 0: wait for ever (message_filters)
  double tick_period_s = 0.01;

  bool tracks() const { return input == "tracks"; }
  std::string output_topic() const {
    return !output.empty() ? output : tracks() ? "rt/slam/track_set" : "rt/slam/frame_set";
  }
  SyncOptions options() const {
    SyncOptions o = core;
    if (max_interval_s > 0) o.max_interval_duration = seconds_to_duration(max_interval_s);
    if (inter_message_lower_bound_s > 0)
      o.inter_message_lower_bounds = {seconds_to_duration(inter_message_lower_bound_s)};
    o.silence_timeout =
        silence_timeout_s > 0 ? seconds_to_duration(silence_timeout_s) : Duration::max();
    return o;
  }
  void validate() const {
    OptionChecker c("sync");
    c.require(input == "images" || input == "tracks", "input", "must be images or tracks");
    c.ge("max_interval_s", max_interval_s, 0.0);
    c.in("inter_message_lower_bound_s", inter_message_lower_bound_s, 0.0,
         3600.0);  // the core's [0, 1 h]
    c.ge("silence_timeout_s", silence_timeout_s, 0.0);
    c.gt("tick_period_s", tick_period_s, 0.0);
    c.throw_if_any();  // the durations below need these
    c.nested([&] { options().validate(cameras.size()); });
    c.throw_if_any();
  }
};

struct Image {
  std::string frame_id, format;
  std::vector<std::uint8_t> data;
};

class SyncComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "approximate-time synchronisation of N camera streams into frame sets (ROS "
        "message_filters' "
        "ApproximateTime policy, plus a silence timeout so one silent camera does not stall the "
        "others)");
    d.param("cameras", &Params::cameras, "", "camera (robot) names, in frame-set order");
    d.param("input", &Params::input, "",
            "what is paired: camera images, or track sets (feature_tracker on the robots)")
        .choices({"images", "tracks"});
    d.param("output", &Params::output, "",
            "set topic (default rt/slam/frame_set; tracks: rt/slam/track_set)");
    d.param("queue_size", &Params::core, &SyncOptions::queue_size, "1", "messages held per stream");
    d.param("age_penalty", &Params::core, &SyncOptions::age_penalty, "1",
            "penalty on later candidate sets (code default 0.1)");
    d.param("max_interval_s", &Params::max_interval_s, "s",
            "largest spread of a set (0: unbounded)");
    d.param("inter_message_lower_bound_s", &Params::inter_message_lower_bound_s, "s",
            "lower bound of the gap between frames of a stream (~0.8 frame period) for early "
            "publication");
    d.param("silence_timeout_s", &Params::silence_timeout_s, "s",
            "a camera silent this long is left out of sets (0: wait for ever)");
    d.param("tick_period_s", &Params::tick_period_s, "s", "period of the timeout check");
    d.ports([](const Options& o, runtime::PortSet& p) {
      for (const auto& c : o.cameras) {
        if (o.tracks()) {
          p.reads<msg::TrackSet>("tracks_" + c, "rt/" + c + "/camera/track_set", "sensor_stream",
                                 "track sets of camera " + c);
        } else {
          p.reads<ros_msg::CompressedImage>("image_" + c, "rt/" + c + "/camera/image/compressed",
                                            "sensor_stream", "images of camera " + c);
        }
      }
      if (o.tracks()) {
        p.writes<msg::TrackFrameSet>("track_set", o.output_topic(), "sensor_stream",
                                     "synchronised track sets");
      } else {
        p.writes<msg::FrameSet>("frame_set", o.output_topic(), "sensor_stream",
                                "synchronised frame sets");
      }
    });
  }

  explicit SyncComponent(runtime::Context& ctx)
      : ctx_(ctx), cameras_(ctx.options<Options>().cameras) {
    const Params& p = ctx.options<Options>();
    if (p.tracks()) {
      tracks_.emplace(p.options(), cameras_);
      track_pub_ = &ctx.publisher<msg::TrackFrameSet>("track_set");
      for (std::size_t i = 0; i < cameras_.size(); ++i) {
        ctx.subscribe<msg::TrackSet>(
            "tracks_" + cameras_[i], [this, i](const msg::TrackSet& m, const runtime::SampleMeta&) {
              feature_tracker::TrackSetData d;
              try {
                d = feature_tracker::from_msg(m, "sync: track set of " + cameras_[i]);
              } catch (const InvalidArgument& e) {
                ++ctx_.counter("bad_track_sets");
                if (warned_bad_.insert(i).second) ctx_.log().warn("{} (dropped)", e.what());
                return;
              }
              const Time stamp = d.stamp;
              tracks_->add(i, stamp, std::move(d), ctx_.clock().now());
              drain(*tracks_);
            });
      }
    } else {
      images_.emplace(p.options(), cameras_);
      frame_pub_ = &ctx.publisher<msg::FrameSet>("frame_set");
      for (std::size_t i = 0; i < cameras_.size(); ++i) {
        ctx.subscribe<ros_msg::CompressedImage>(
            "image_" + cameras_[i],
            [this, i](const ros_msg::CompressedImage& m, const runtime::SampleMeta&) {
              const auto data = dds::as_span(m.data);
              Image img{std::string(dds::view(m.header.frame_id)), std::string(dds::view(m.format)),
                        std::vector<std::uint8_t>(data.begin(), data.end())};
              images_->add(i, dds::from_msg_time(m.header.stamp), std::move(img),
                           ctx_.clock().now());
              drain(*images_);
            });
      }
    }
    ctx.every(
        seconds_to_duration(p.tick_period_s),
        [this] {
          if (images_) {
            images_->tick(ctx_.clock().now());
            drain(*images_);
          } else {
            tracks_->tick(ctx_.clock().now());
            drain(*tracks_);
          }
        },
        "silence check");
  }

 private:
  template <class Payload>
  void drain(ApproximateTimeSync<Payload>& sync) {
    for (auto& set : sync.poll()) publish(set);
    for (const auto& e : sync.poll_events()) {
      if (e.kind == SyncEventKind::kStreamSilent) {
        ctx_.log().warn("camera {} is silent: frame sets continue without it", cameras_[e.stream]);
      } else if (e.kind == SyncEventKind::kStreamResumed) {
        ctx_.log().info("camera {} resumed", cameras_[e.stream]);
      }
    }
    const auto st = sync.stats();
    ctx_.counter("sets") = static_cast<double>(st.sets_emitted);
    ctx_.counter("incomplete_sets") = static_cast<double>(st.incomplete_sets);
    for (const auto& s : st.streams) {
      ctx_.counter(s.name + ".dropped") =
          static_cast<double>(s.dropped_queue_overflow + s.dropped_unmatched +
                              s.rejected_out_of_order + s.dropped_late);
    }
  }

  // The silent cameras' names of a set, in configured order.
  template <class Payload>
  void fill_silent(const SyncedSet<Payload>& set, decltype(msg::FrameSet::silent_cameras)& out) {
    std::vector<std::string> silent;
    for (std::size_t i = 0; i < set.messages.size(); ++i) {
      if (!set.messages[i]) silent.push_back(cameras_[i]);
    }
    auto* names = dds::resize_sequence(out, static_cast<std::uint32_t>(silent.size()));
    for (std::size_t i = 0; i < silent.size(); ++i) dds::set_string(names[i], silent[i]);
  }

  // One set on the wire: header stamped with the set's latest stamp, one entry per present
  // message in configured camera order (fill_entry(camera index, message, entry)), the silent
  // cameras and the spread.
  template <class Msg, class Payload, class Entries, class Fill>
  void publish_set(SyncedSet<Payload>& set, runtime::Publisher<Msg>& pub, Entries Msg::*entries,
                   Fill&& fill_entry) {
    dds::Sample<Msg> s;
    dds::fill_header(s->header, set.max_stamp, pub.next_seq(), "");
    std::uint32_t present = 0;
    for (const auto& m : set.messages) present += m ? 1 : 0;
    auto* out = dds::resize_sequence((*s).*entries, present);
    std::uint32_t k = 0;
    for (std::size_t i = 0; i < set.messages.size(); ++i) {
      if (set.messages[i]) fill_entry(i, *set.messages[i], out[k++]);
    }
    fill_silent(set, s->silent_cameras);
    s->spread_s = to_seconds(set.spread());
    pub.publish(*s);
  }

  void publish(SyncedSet<Image>& set) {
    publish_set(set, *frame_pub_, &msg::FrameSet::frames,
                [this](std::size_t i, const auto& m, auto& frame) {
                  dds::set_string(frame.camera, cameras_[i]);
                  dds::fill_header(frame.header, m.stamp, m.payload.frame_id);
                  dds::set_string(frame.format, m.payload.format);
                  dds::borrow_sequence(frame.data, std::span<const std::uint8_t>(m.payload.data));
                });
  }

  // Each track set re-encoded as it was received (the codec is exact for decoded sets), with its
  // writer's seq.
  void publish(SyncedSet<feature_tracker::TrackSetData>& set) {
    publish_set(set, *track_pub_, &msg::TrackFrameSet::sets,
                [](std::size_t, const auto& m, auto& entry) {
                  feature_tracker::to_msg(m.payload, m.payload.seq, entry);
                });
  }

  runtime::Context& ctx_;
  std::vector<std::string> cameras_;
  std::optional<ApproximateTimeSync<Image>> images_;
  std::optional<ApproximateTimeSync<feature_tracker::TrackSetData>> tracks_;
  runtime::Publisher<msg::FrameSet>* frame_pub_ = nullptr;
  runtime::Publisher<msg::TrackFrameSet>* track_pub_ = nullptr;
  std::set<std::size_t> warned_bad_;
};

}  // namespace
}  // namespace encircle::sync

ENCIRCLE_REGISTER_COMPONENT(sync, encircle::sync::SyncComponent)
