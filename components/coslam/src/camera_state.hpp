#pragma once
// What the back-end keeps per camera between frame sets: its live tracks (undistorted, with
// their pose samples for single-camera triangulation), its pose and state, and the BRIEF
// extractor for descriptors on demand. Shared by tracking (tracking.cpp), classification,
// mapping and the local mapping of key frames; owned by CoSlam::Impl.
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "encircle/coslam/coslam.hpp"
#include "encircle/feature_tracker/brief.hpp"
#include "encircle/feature_tracker/tracker.hpp"

namespace encircle::coslam {

/// A pose/pixel sample of a track (for single-camera triangulation).
struct TrackSample {
  std::uint64_t frame = 0;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
};

/// What the back-end keeps about one live track of one camera.
struct TrackInfo {
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();       // undistorted, this frame
  Eigen::Vector2d prev_uv_px = Eigen::Vector2d::Zero();  // last frame (valid when has_prev_uv)
  bool has_prev_uv = false;
  cv::Point2f raw_px;  // image pixel (descriptors)
  std::uint32_t age = 0;
  std::vector<TrackSample> samples;
  PointDescriptor descriptor{};
  std::uint64_t descriptor_frame = std::numeric_limits<std::uint64_t>::max();
  bool received_descriptor = false;  // track-set path: `descriptor` came with a set
};

/// The camera's background tracks at one frame, for the parallax check (tracking.hpp).
struct ParallaxSnapshot {
  std::uint64_t frame = 0;
  Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
  /// track id → (undistorted pixel, depth of its map point at this pose)
  std::unordered_map<std::uint64_t, std::pair<Eigen::Vector2d, double>> tracks;
};

/// Per-camera runtime state.
struct CameraRuntime {
  std::string name;
  geometry::CameraModel camera;  // as calibrated (raw image pixels)
  geometry::CameraModel ideal;   // camera.ideal(): the undistorted pixels every View is in
  std::unique_ptr<feature_tracker::FeatureTracker> tracker;
  std::unique_ptr<feature_tracker::BriefExtractor> brief;
  std::uint64_t brief_frame = std::numeric_limits<std::uint64_t>::max();
  cv::Mat grey;  // this frame's image (valid during the call); empty on the track-set path
  std::optional<std::vector<MarkerObservation>> markers;  // track-set path: sent by the robot
  bool present = false;
  Time stamp;
  CameraState state = CameraState::kUninitialized;
  Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cw_prev = Eigen::Isometry3d::Identity();
  bool has_prev = false;
  Matrix6d covariance = Matrix6d::Zero();
  int group = -1;
  int num_registered = 0;
  double rms_px = 0.0;
  int lost_frames = 0;
  bool stationary = false;  // held this frame: the tracks did not move
  double median_motion_px = 0.0;
  std::deque<ParallaxSnapshot> parallax_history;  // oldest first
  double parallax_share = std::numeric_limits<double>::quiet_NaN();
  double parallax_translation_m = std::numeric_limits<double>::quiet_NaN();
  double parallax_moved_m = std::numeric_limits<double>::quiet_NaN();
  bool translation_suspect = false;
  std::unordered_map<std::uint64_t, TrackInfo> tracks;
  std::vector<std::uint64_t> order;  // live track ids in tracker order (deterministic loops)

  /// Present in this set and tracking: its pose is estimated and it feeds the map.
  bool usable() const { return present && state == CameraState::kTracking; }
  /// A view of this camera at its current pose.
  View view_of(const Eigen::Vector2d& uv) const { return View{T_cw, &ideal, uv}; }
  /// A descriptor of the track is available: always with an image; on the track-set path once
  /// one was received for it.
  bool has_descriptor(std::uint64_t track_id) const {
    if (!grey.empty()) return true;
    const auto it = tracks.find(track_id);
    return it != tracks.end() && it->second.received_descriptor;
  }
  /// BRIEF descriptor of a live track on this frame's image, computed once per frame (the
  /// extractor's integral image too). On the track-set path (no image) the last one received
  /// (computed by the robot's tracker at the track's birth or last re-check: has_descriptor()).
  const PointDescriptor& descriptor(std::uint64_t track_id, std::uint64_t frame) {
    TrackInfo& t = tracks[track_id];
    if (grey.empty()) return t.descriptor;
    if (t.descriptor_frame != frame) {
      if (brief_frame != frame) {
        brief->set_image(grey);
        brief_frame = frame;
      }
      t.descriptor = brief->compute(t.raw_px);
      t.descriptor_frame = frame;
    }
    return t.descriptor;
  }
};

}  // namespace encircle::coslam
