#pragma once
/// @file
/// Bytes on the network for the two ways a robot can feed the base station's CoSLAM: the camera
/// image (sensor_msgs CompressedImage, JPEG, as the sim_camera / camera components publish it)
/// or the tracked features (encircle::msg::FeatureTracks, as the feature_tracker component
/// publishes it). Sizes are the serialized samples (XCDR1 with the 4-byte encapsulation header,
/// what dds::serialize and Cyclone put in a DATA submessage), without RTPS / UDP / IP headers.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "encircle/core/time.hpp"
#include "encircle/feature_tracker/tracker.hpp"

namespace encircle::tracker_eval {

/// Serialized size of the FeatureTracks sample that the feature_tracker component builds for
/// this frame (feature_tracker::to_msg, the conversion the component uses).
std::size_t feature_tracks_bytes(const feature_tracker::TrackerFrame& frame,
                                 const std::string& camera, const std::string& frame_id,
                                 std::uint32_t seq);

/// Serialized size of the CompressedImage sample (format "jpeg") that carries these bytes.
std::size_t compressed_image_bytes(std::span<const std::uint8_t> jpeg, Time stamp,
                                   const std::string& frame_id);

/// Mbit/s (10^6 bit/s) of `streams` cameras each sending `bytes_per_frame` at `fps`.
inline double mbit_per_s(double bytes_per_frame, double fps, int streams) {
  return bytes_per_frame * 8.0 * fps * static_cast<double>(streams) * 1e-6;
}

}  // namespace encircle::tracker_eval
