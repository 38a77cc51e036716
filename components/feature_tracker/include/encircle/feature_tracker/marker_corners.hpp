#pragma once
/// @file
/// Detected AR tags into a track set: the one conversion from the detector's corners
/// (MarkerObservation, double pixels) to the packed set's (MarkerCornersPx, float pixels), for the
/// robot's feature_tracker and for the tools that build track sets offline.
#include <cstddef>
#include <vector>

#include "encircle/feature_tracker/markers.hpp"
#include "encircle/feature_tracker/track_set.hpp"

namespace encircle::feature_tracker {

/// Appends every marker in `seen` to `d.markers`, corners in the same (ArUco) order.
inline void append_markers(const std::vector<MarkerObservation>& seen, TrackSetData& d) {
  for (const MarkerObservation& m : seen) {
    MarkerCornersPx c;
    c.id = m.id;
    for (std::size_t k = 0; k < 4; ++k) {
      c.corners[2 * k] = static_cast<float>(m.corners_px[k].x());
      c.corners[2 * k + 1] = static_cast<float>(m.corners_px[k].y());
    }
    d.markers.push_back(c);
  }
}

}  // namespace encircle::feature_tracker
