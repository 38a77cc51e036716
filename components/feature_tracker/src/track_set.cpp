#include "encircle/feature_tracker/track_set.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_set>

#include "encircle/core/check.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/serialized.hpp"

namespace encircle::feature_tracker {

namespace {
constexpr std::size_t kDescriptorBytes = std::tuple_size_v<BriefDescriptor>;
constexpr std::uint32_t kMaxScale = 1024;

bool power_of_two(std::uint32_t v) {
  return v != 0 && (v & (v - 1)) == 0;
}
}  // namespace

std::uint16_t position_scale_for(std::uint32_t width, std::uint32_t height) {
  const std::uint32_t side = std::max(width, height);
  if (std::min(width, height) < 1 || side > 65536) {
    throw InvalidArgument("feature_tracker.track_set: image " + std::to_string(width) + "x" +
                          std::to_string(height) + ": each side must be in [1, 65536] px");
  }
  std::uint32_t s = kMaxScale;
  while (s > 1 && static_cast<std::uint64_t>(side - 1) * s > 65535) s /= 2;
  return static_cast<std::uint16_t>(s);
}

TrackSetData make_track_set(const TrackerFrame& frame, std::string_view camera,
                            std::string_view frame_id) {
  TrackSetData d;
  d.stamp = frame.stamp;
  d.camera = std::string(camera);
  d.frame_id = std::string(frame_id);
  d.width = static_cast<std::uint32_t>(frame.width_px);
  d.height = static_cast<std::uint32_t>(frame.height_px);
  d.image_seq = static_cast<std::uint32_t>(frame.frame_index);
  d.tracks = frame.tracks;
  d.descriptors = frame.descriptors;
  return d;
}

void to_msg(const TrackSetData& d, std::uint32_t seq, msg::TrackSet& out) {
  const std::uint16_t scale = position_scale_for(d.width, d.height);
  const std::string where = "feature_tracker.to_msg(TrackSet) camera " + d.camera;
  dds::fill_header(out.header, d.stamp, seq, d.frame_id);
  dds::set_string(out.camera, d.camera);
  out.width = d.width;
  out.height = d.height;
  out.image_seq = d.image_seq;
  out.position_scale = scale;
  const auto n = static_cast<std::uint32_t>(d.tracks.size());
  auto* ids = dds::resize_sequence(out.ids, n);
  auto* xs = dds::resize_sequence(out.x, n);
  auto* ys = dds::resize_sequence(out.y, n);
  auto* ages = dds::resize_sequence(out.age, n);
  const float w_max = static_cast<float>(d.width - 1), h_max = static_cast<float>(d.height - 1);
  std::unordered_set<std::uint64_t> live;
  live.reserve(d.tracks.size() * 2);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Track& t = d.tracks[i];
    if (!(t.x_px >= 0.0f && t.x_px <= w_max && t.y_px >= 0.0f && t.y_px <= h_max)) {
      throw InvalidArgument(where + ": track " + std::to_string(t.id) + " at (" +
                            std::to_string(t.x_px) + ", " + std::to_string(t.y_px) +
                            ") is outside the " + std::to_string(d.width) + "x" +
                            std::to_string(d.height) + " image");
    }
    ids[i] = static_cast<std::uint32_t>(t.id);
    xs[i] = static_cast<std::uint16_t>(std::lround(t.x_px * scale));
    ys[i] = static_cast<std::uint16_t>(std::lround(t.y_px * scale));
    ages[i] = static_cast<std::uint16_t>(std::min<std::uint32_t>(t.age_frames, 65535u));
    live.insert(t.id);
  }
  const auto nd = static_cast<std::uint32_t>(d.descriptors.size());
  auto* dids = dds::resize_sequence(out.descriptor_ids, nd);
  auto* bytes =
      dds::resize_sequence(out.descriptors, static_cast<std::uint32_t>(nd * kDescriptorBytes));
  for (std::uint32_t i = 0; i < nd; ++i) {
    const TrackDescriptor& td = d.descriptors[i];
    if (live.find(td.id) == live.end()) {
      throw InvalidArgument(where + ": descriptor of track " + std::to_string(td.id) +
                            ", which is not in the set");
    }
    dids[i] = static_cast<std::uint32_t>(td.id);
    std::memcpy(bytes + i * kDescriptorBytes, td.descriptor.data(), kDescriptorBytes);
  }
  out.markers_detected = d.markers_detected;
  auto* mk = dds::resize_sequence(out.markers, static_cast<std::uint32_t>(d.markers.size()));
  for (std::size_t i = 0; i < d.markers.size(); ++i) {
    mk[i].id = d.markers[i].id;
    for (std::size_t k = 0; k < 8; ++k) mk[i].corners[k] = d.markers[i].corners[k];
  }
}

TrackSetData from_msg(const msg::TrackSet& m, std::string_view where_) {
  const std::string where(where_);
  TrackSetData d;
  d.stamp = dds::from_msg_time(m.header.stamp);
  d.seq = m.header.seq;
  d.frame_id = std::string(dds::view(m.header.frame_id));
  d.camera = std::string(dds::view(m.camera));
  d.width = m.width;
  d.height = m.height;
  d.image_seq = m.image_seq;
  const auto ids = dds::as_span(m.ids);
  const auto xs = dds::as_span(m.x);
  const auto ys = dds::as_span(m.y);
  const auto ages = dds::as_span(m.age);
  if (xs.size() != ids.size() || ys.size() != ids.size() || ages.size() != ids.size()) {
    throw InvalidArgument(where + ": ids, x, y and age have " + std::to_string(ids.size()) + ", " +
                          std::to_string(xs.size()) + ", " + std::to_string(ys.size()) + " and " +
                          std::to_string(ages.size()) + " entries: must be equal");
  }
  if (m.width < 1 || m.height < 1) {
    throw InvalidArgument(where + ": image size " + std::to_string(m.width) + "x" +
                          std::to_string(m.height) + ": must be at least 1x1");
  }
  if (!power_of_two(m.position_scale) || m.position_scale > kMaxScale) {
    throw InvalidArgument(where + ": position_scale " + std::to_string(m.position_scale) +
                          ": must be a power of two in [1, 1024]");
  }
  const float inv = 1.0f / static_cast<float>(m.position_scale);
  const float w_max = static_cast<float>(m.width - 1), h_max = static_cast<float>(m.height - 1);
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(ids.size() * 2);
  d.tracks.resize(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    Track& t = d.tracks[i];
    t.id = ids[i];
    t.x_px = static_cast<float>(xs[i]) * inv;  // exact: a 16-bit integer over a power of two
    t.y_px = static_cast<float>(ys[i]) * inv;
    t.age_frames = ages[i];
    t.status = ages[i] == 0 ? TrackStatus::kNew : TrackStatus::kTracked;
    if (t.x_px > w_max || t.y_px > h_max) {
      throw InvalidArgument(where + ": track " + std::to_string(t.id) + " at (" +
                            std::to_string(t.x_px) + ", " + std::to_string(t.y_px) +
                            ") is outside the " + std::to_string(m.width) + "x" +
                            std::to_string(m.height) + " image");
    }
    if (!seen.insert(t.id).second)
      throw InvalidArgument(where + ": track " + std::to_string(t.id) + " appears twice");
  }
  const auto dids = dds::as_span(m.descriptor_ids);
  const auto bytes = dds::as_span(m.descriptors);
  if (bytes.size() != dids.size() * kDescriptorBytes) {
    throw InvalidArgument(where + ": " + std::to_string(bytes.size()) + " descriptor bytes for " +
                          std::to_string(dids.size()) + " descriptor_ids: must be 32 each");
  }
  d.descriptors.resize(dids.size());
  for (std::size_t i = 0; i < dids.size(); ++i) {
    if (seen.find(dids[i]) == seen.end()) {
      throw InvalidArgument(where + ": descriptor of track " + std::to_string(dids[i]) +
                            ", which is not in the set");
    }
    d.descriptors[i].id = dids[i];
    std::memcpy(d.descriptors[i].descriptor.data(), bytes.data() + i * kDescriptorBytes,
                kDescriptorBytes);
  }
  d.markers_detected = m.markers_detected;
  for (const auto& mk : dds::as_span(m.markers)) {
    MarkerCornersPx c;
    c.id = mk.id;
    for (std::size_t k = 0; k < 8; ++k) {
      if (!std::isfinite(mk.corners[k])) {
        throw InvalidArgument(where + ": marker " + std::to_string(mk.id) + " corner " +
                              std::to_string(k / 2) + " is not finite");
      }
      c.corners[k] = mk.corners[k];
    }
    d.markers.push_back(c);
  }
  return d;
}

std::size_t serialized_size(const msg::TrackSet& m) {
  return dds::serialize(dds::TypeSupport<msg::TrackSet>::descriptor(), &m).size();
}

}  // namespace encircle::feature_tracker
