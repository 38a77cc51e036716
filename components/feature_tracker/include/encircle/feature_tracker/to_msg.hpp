#pragma once
/// @file
/// The one conversion from a tracked frame to its topic type (encircle::msg::FeatureTracks), used
/// by the feature_tracker component and by the bandwidth measurements that size its samples.
/// DDS-side: the tracker core does not include this.
#include <cstdint>
#include <string_view>

#include "encircle/dds/msg.hpp"
#include "encircle/feature_tracker/tracker.hpp"

namespace encircle::feature_tracker {

/// Fills `out` (header stamp = frame.stamp, `seq`, `frame_id`; camera; image size; frame index;
/// every live track's id, position, age and status).
void to_msg(const TrackerFrame& frame, std::string_view camera, std::string_view frame_id,
            std::uint32_t seq, msg::FeatureTracks& out);

}  // namespace encircle::feature_tracker
