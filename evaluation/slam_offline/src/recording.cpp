#include "recording.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "encircle/bag/types.hpp"
#include "encircle/core/check.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/decode_sample.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"

namespace encircle::slam_offline::detail {
namespace {

std::string image_topic(const std::string& camera) {
  return "rt/" + camera + "/camera/image/compressed";
}
std::string info_topic(const std::string& camera) {
  return "rt/" + camera + "/camera/camera_info";
}
std::string frame_truth_topic(const std::string& camera) {
  return "rt/sim/" + camera + "/frame_truth";
}

std::vector<std::uint8_t> bytes_of(const dds_sequence_uint8& seq) {
  const auto s = dds::as_span(seq);
  return {s.begin(), s.end()};
}

}  // namespace

Recording::Recording(const OfflineSlamOptions& o) : name_(o.recording.string()) {
  std::error_code ec;
  if (!std::filesystem::exists(o.recording, ec)) {
    throw OfflineError("recording '" + name_ + "': no such file");
  }
  if (std::filesystem::is_directory(o.recording, ec)) {
    throw OfflineError("recording '" + name_ + "' is a directory, not an MCAP file");
  }
  try {
    reader_ = std::make_unique<bag::BagReader>(o.recording);
  } catch (const bag::BagError& e) {
    throw OfflineError("recording '" + name_ + "' cannot be read as MCAP: " + e.what());
  }
  sync_tolerance_ = seconds_to_duration(o.sync_tolerance_s);
  find_topics(o);
  first_pass(o);
}

Recording::~Recording() = default;

void Recording::warn_once(const std::string& key, const std::string& what) {
  if (warned_[key]) return;
  warned_[key] = true;
  warnings_.push_back(what);
}

void Recording::find_topics(const OfflineSlamOptions& o) {
  const bag::BagInfo info = reader_->info();
  auto count_of = [&](const std::string& topic) -> std::uint64_t {
    for (const auto& t : info.topics) {
      if (t.topic == topic) return t.message_count;
    }
    return 0;
  };
  std::string topics;
  for (const auto& c : reader_->channels()) topics += (topics.empty() ? "" : ", ") + c.topic;
  if (topics.empty()) topics = "none";

  frame_set_topic_ = o.frame_set_topic;
  // Frame sets when the recording has any; else per-camera images (a frame-set channel without
  // messages — sync was running but produced nothing — falls back to the images too).
  const bag::ChannelInfo* set_channel = reader_->channel_for(o.frame_set_topic);
  if (set_channel != nullptr && count_of(o.frame_set_topic) == 0) {
    bool any_images = false;
    for (const auto& c : reader_->channels()) {
      const std::string suffix = "/camera/image/compressed";
      any_images = any_images ||
                   (c.topic.size() > suffix.size() &&
                    c.topic.compare(c.topic.size() - suffix.size(), suffix.size(), suffix) == 0 &&
                    count_of(c.topic) > 0);
    }
    if (any_images) set_channel = nullptr;
  }
  if (const bag::ChannelInfo* ch = set_channel) {
    const std::string want = dds::TypeSupport<msg::FrameSet>::type_name();
    if (ch->dds_type_name() != want) {
      throw OfflineError("recording '" + name_ + "': " + o.frame_set_topic + " has type '" +
                         ch->dds_type_name() + "', expected '" + want + "'");
    }
    frame_sets_ = true;
    frames_total_ = count_of(o.frame_set_topic);
    cameras_ = o.cameras;
    if (cameras_.empty()) {
      // The cameras of the first decodable frame set.
      bag::MessageFilter f;
      f.topics = {o.frame_set_topic};
      auto cur = reader_->messages(f);
      while (auto m = cur.next()) {
        dds::Sample<msg::FrameSet> s;
        if (!dds::try_decode(m->data, s)) continue;
        for (const auto& fr : dds::as_span(s->frames)) cameras_.emplace_back(dds::view(fr.camera));
        if (!cameras_.empty()) break;
      }
      if (cameras_.empty()) {
        throw OfflineError("recording '" + name_ + "': no readable frame set on " +
                           o.frame_set_topic + " names its cameras (" +
                           std::to_string(frames_total_) +
                           " indexed); pass the cameras explicitly or check the recording");
      }
    }
  } else {
    cameras_ = o.cameras;
    if (cameras_.empty()) {
      const std::string prefix = "rt/", suffix = "/camera/image/compressed";
      std::set<std::string> found;
      for (const auto& c : reader_->channels()) {
        const std::string& t = c.topic;
        if (t.size() > prefix.size() + suffix.size() && t.rfind(prefix, 0) == 0 &&
            t.compare(t.size() - suffix.size(), suffix.size(), suffix) == 0) {
          found.insert(t.substr(prefix.size(), t.size() - prefix.size() - suffix.size()));
        }
      }
      cameras_.assign(found.begin(), found.end());
    }
    if (cameras_.empty()) {
      throw OfflineError("recording '" + name_ + "' has neither " + o.frame_set_topic +
                         " nor any rt/<camera>/camera/image/compressed topic (topics: " + topics +
                         ")");
    }
    std::string missing;
    for (const auto& c : cameras_) {
      const bag::ChannelInfo* image = reader_->channel_for(image_topic(c));
      if (image == nullptr) {
        missing += (missing.empty() ? "" : ", ") + image_topic(c);
        continue;
      }
      const std::string want = dds::TypeSupport<ros_msg::CompressedImage>::type_name();
      if (image->dds_type_name() != want) {
        throw OfflineError("recording '" + name_ + "': " + image_topic(c) + " has type '" +
                           image->dds_type_name() + "', expected '" + want + "'");
      }
    }
    if (!missing.empty()) {
      throw OfflineError("recording '" + name_ + "' has no " + o.frame_set_topic +
                         " and lacks the camera topics " + missing + " (topics: " + topics + ")");
    }
    for (const auto& c : cameras_) image_topics_.push_back(image_topic(c));
    frames_total_ = count_of(image_topics_.front());
    queues_.resize(cameras_.size());
  }
  if (cameras_.size() < 2) {
    throw OfflineError("recording '" + name_ + "': CoSLAM needs at least two cameras, found " +
                       std::to_string(cameras_.size()) +
                       (cameras_.empty() ? std::string() : " (" + cameras_.front() + ")"));
  }
}

void Recording::first_pass(const OfflineSlamOptions& o) {
  calibrations_.assign(cameras_.size(), std::nullopt);
  bag::MessageFilter f;
  std::map<std::string, std::string> expected;  // topic -> DDS type
  auto want = [&](const std::string& topic, const std::string& type) {
    const bag::ChannelInfo* ch = reader_->channel_for(topic);
    if (ch == nullptr) return;
    if (ch->dds_type_name() != type) {
      warn_once(topic, topic + " has type '" + ch->dds_type_name() + "', expected '" + type +
                           "': ignored");
      return;
    }
    f.topics.insert(topic);
    expected[topic] = type;
  };
  want(o.ground_truth_topic, dds::TypeSupport<msg::GroundTruth>::type_name());
  std::map<std::string, std::size_t> info_index, truth_camera;
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    want(info_topic(cameras_[i]), dds::TypeSupport<ros_msg::CameraInfo>::type_name());
    want(frame_truth_topic(cameras_[i]), dds::TypeSupport<msg::FrameTruth>::type_name());
    info_index[info_topic(cameras_[i])] = i;
    truth_camera[frame_truth_topic(cameras_[i])] = i;
  }
  if (f.topics.empty()) return;
  auto cur = reader_->messages(f);
  while (auto m = cur.next()) {
    const bag::ChannelInfo* ch = reader_->channel(m->channel_id);
    if (ch == nullptr) continue;
    const std::string& topic = ch->topic;
    if (topic == o.ground_truth_topic) {
      dds::Sample<msg::GroundTruth> g;
      if (!dds::try_decode(m->data, g)) {
        warn_once(topic, topic + ": a sample that does not decode was skipped");
        continue;
      }
      GroundTruthSample t;
      t.stamp = dds::from_msg_time(g->header.stamp);
      for (const auto& r : dds::as_span(g->robots)) {
        t.robots.emplace_back(dds::view(r.name));
        t.base.push_back({r.pose.position.x, r.pose.position.y, dds::yaw_of(r.pose.orientation)});
        t.T_world_camera.push_back(dds::to_eigen(r.camera_pose));
      }
      t.target = {g->target_pose.position.x, g->target_pose.position.y,
                  dds::yaw_of(g->target_pose.orientation)};
      t.target_height_m = g->target_height_m;
      t.target_radius_m = g->target_radius_m;
      truth_.push_back(std::move(t));
    } else if (auto ii = info_index.find(topic); ii != info_index.end()) {
      if (calibrations_[ii->second]) continue;  // the first one counts
      dds::Sample<ros_msg::CameraInfo> info;
      if (!dds::try_decode(m->data, info)) {
        warn_once(topic, topic + ": a sample that does not decode was skipped");
        continue;
      }
      // An invalid one is skipped like an undecodable one (a later one may be valid).
      try {
        calibrations_[ii->second] = dds::camera_model_from(*info, topic);
      } catch (const InvalidArgument& e) {
        warn_once(topic + "/invalid", std::string(e.what()) + ": camera_info skipped");
      }
    } else if (auto ti = truth_camera.find(topic); ti != truth_camera.end()) {
      dds::Sample<msg::FrameTruth> ft;
      if (!dds::try_decode(m->data, ft)) {
        warn_once(topic, topic + ": a sample that does not decode was skipped");
        continue;
      }
      labels_[{cameras_[ti->second], dds::from_msg_time(ft->header.stamp).ns}] =
          bytes_of(ft->labels_png);
    }
  }
  std::stable_sort(truth_.begin(), truth_.end(),
                   [](const auto& a, const auto& b) { return a.stamp < b.stamp; });
}

const std::vector<std::uint8_t>* Recording::labels_png(const std::string& camera,
                                                       Time stamp) const {
  const auto it = labels_.find({camera, stamp.ns});
  return it == labels_.end() ? nullptr : &it->second;
}

std::vector<std::string> Recording::damage() const {
  std::vector<std::string> out;
  std::set<std::pair<std::uint64_t, std::string>> seen;
  for (const auto& d : reader_->damage()) {
    if (!seen.insert({d.offset, d.what}).second) continue;
    out.push_back("offset " + std::to_string(d.offset) + ": " + d.what);
  }
  return out;
}

std::optional<RawFrameSet> Recording::next() {
  if (!cursor_) {
    bag::MessageFilter f;
    if (frame_sets_) {
      f.topics = {frame_set_topic_};
    } else {
      f.topics.insert(image_topics_.begin(), image_topics_.end());
    }
    cursor_.emplace(reader_->messages(f));
  }
  return frame_sets_ ? next_frame_set() : next_synchronised();
}

std::optional<RawFrameSet> Recording::next_frame_set() {
  while (auto m = cursor_->next()) {
    dds::Sample<msg::FrameSet> s;
    if (!dds::try_decode(m->data, s)) {
      warn_once("frame_set_decode",
                frame_set_topic_ + ": samples that do not decode were skipped (first at log time " +
                    std::to_string(m->log_time.seconds()) + " s)");
      continue;
    }
    RawFrameSet out;
    out.stamp = dds::from_msg_time(s->header.stamp);
    out.frames.resize(cameras_.size());
    for (const auto& fr : dds::as_span(s->frames)) {
      const std::string_view name = dds::view(fr.camera);
      bool known = false;
      for (std::size_t i = 0; i < cameras_.size(); ++i) {
        if (cameras_[i] != name) continue;
        known = true;
        out.frames[i].present = true;
        out.frames[i].stamp = dds::from_msg_time(fr.header.stamp);
        out.frames[i].data = bytes_of(fr.data);
      }
      if (!known) {
        warn_once("camera " + std::string(name),
                  "frame sets carry camera '" + std::string(name) + "', not configured: ignored");
      }
    }
    return out;
  }
  return std::nullopt;
}

std::optional<RawFrameSet> Recording::next_synchronised() {
  const std::size_t n = cameras_.size();
  auto read_one = [&]() {
    while (true) {
      auto m = cursor_->next();
      if (!m) {
        stream_ended_ = true;
        return;
      }
      const bag::ChannelInfo* ch = reader_->channel(m->channel_id);
      if (ch == nullptr) continue;
      std::size_t i = n;
      for (std::size_t k = 0; k < n; ++k) {
        if (image_topics_[k] == ch->topic) i = k;
      }
      if (i == n) continue;
      dds::Sample<ros_msg::CompressedImage> img;
      if (!dds::try_decode(m->data, img)) {
        warn_once(ch->topic, ch->topic + ": samples that do not decode were skipped");
        continue;
      }
      RawFrame f;
      f.present = true;
      f.stamp = dds::from_msg_time(img->header.stamp);
      f.data = bytes_of(img->data);
      queues_[i].push_back(std::move(f));
      return;
    }
  };
  while (true) {
    if (queues_[0].empty()) {
      if (stream_ended_) return std::nullopt;
      read_one();
      continue;
    }
    const Time ref = queues_[0].front().stamp;
    bool need_more = false;
    for (std::size_t c = 1; c < n; ++c) {
      auto& q = queues_[c];
      while (!q.empty() && q.front().stamp < ref - sync_tolerance_) q.pop_front();
      if (!stream_ended_ && (q.empty() || q.back().stamp <= ref + sync_tolerance_))
        need_more = true;
    }
    if (need_more) {
      read_one();
      continue;
    }
    RawFrameSet out;
    out.frames.resize(n);
    out.frames[0] = std::move(queues_[0].front());
    queues_[0].pop_front();
    out.stamp = ref;
    for (std::size_t c = 1; c < n; ++c) {
      auto& q = queues_[c];
      std::size_t best = q.size();
      Duration best_d = sync_tolerance_ + Duration(1);
      for (std::size_t k = 0; k < q.size() && q[k].stamp <= ref + sync_tolerance_; ++k) {
        const Duration d = q[k].stamp > ref ? q[k].stamp - ref : ref - q[k].stamp;
        if (d < best_d) best_d = d, best = k;
      }
      if (best == q.size()) continue;  // no frame of this camera near the reference
      out.frames[c] = std::move(q[best]);
      out.stamp = std::max(out.stamp, out.frames[c].stamp);
      q.erase(q.begin(), q.begin() + static_cast<std::ptrdiff_t>(best) + 1);
    }
    return out;
  }
}

}  // namespace encircle::slam_offline::detail
