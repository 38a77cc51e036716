#pragma once
/// @file
/// The packed track set (encircle::msg::TrackSet, issue 16): what the CoSLAM back-end needs per
/// frame from a front-end on the robot, ~10 bytes a track (docs/tracking.md §6).
///
/// Layout: per track a 32-bit id, x and y as 16-bit fixed point in 1/position_scale px and a
/// 16-bit age (0 = born in this frame: the status); the BRIEF descriptors the tracker computed
/// in this frame (births and re-checks passed, 32 bytes each); the AR-tag corners while the
/// base needs them for initialisation. Positions are quantised to 1/64 px at 640 x 480
/// (position_scale_for): a uniform error of σ = 0.0045 px, a sixth of the tracker's own median
/// error on raw frames (0.027 px, docs/tracking.md §6).
///
/// One codec for both ends: the feature_tracker component encodes, sync re-encodes, coslam
/// decodes, and decode(encode(x)) is x with the positions rounded.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/feature_tracker/tracker.hpp"

namespace encircle::feature_tracker {

/// An AR tag's four corners as detected on the robot, image (distorted) pixels, ArUco order.
struct MarkerCornersPx {
  int id = 0;
  std::array<float, 8> corners{};  ///< x0 y0 x1 y1 x2 y2 x3 y3
};

/// A track set as the back-end reads it (decoded), or as the robot builds it (to encode).
struct TrackSetData {
  Time stamp;  ///< capture time of the image
  std::string camera;
  std::string frame_id;
  std::uint32_t seq = 0;  ///< the writer's header seq (decoded; encode takes it as an argument)
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t image_seq = 0;  ///< the tracker's frame index
  std::vector<Track> tracks;    ///< ids' low 32 bits; status from age (0 = kNew)
  std::vector<TrackDescriptor> descriptors;
  bool markers_detected = false;  ///< marker detection ran on this frame (markers may be empty)
  std::vector<MarkerCornersPx> markers;
};

/// Fixed-point scale for an image: the largest power of two s ≤ 1024 with (max side − 1)·s ≤
/// 65535 (64 at 640 × 480, 8 at 8192). Throws InvalidArgument for a side < 1 or > 65536.
std::uint16_t position_scale_for(std::uint32_t width, std::uint32_t height);

/// The set a tracker frame gives: its tracks and descriptors, with the markers given.
TrackSetData make_track_set(const TrackerFrame& frame, std::string_view camera,
                            std::string_view frame_id);

/// Fills `out` (header: d.stamp, `seq`, d.frame_id). Throws InvalidArgument naming the track when
/// a position is outside the image or not finite, or a descriptor names no track of the set.
void to_msg(const TrackSetData& d, std::uint32_t seq, msg::TrackSet& out);

/// Decodes and checks a received set; throws InvalidArgument starting with `where` and naming the
/// field: arrays of different lengths, descriptors not 32 bytes each, a position_scale that is
/// not a power of two in [1, 1024], an empty image size, a position outside the image, a
/// duplicate track id, a descriptor of no track in the set, a marker corner not finite.
TrackSetData from_msg(const msg::TrackSet& m, std::string_view where);

/// Serialized size of a set (XCDR1 with its 4-byte header, as Cyclone sends it), bytes.
std::size_t serialized_size(const msg::TrackSet& m);

}  // namespace encircle::feature_tracker
