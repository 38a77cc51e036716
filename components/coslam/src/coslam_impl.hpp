#pragma once
// Private state of CoSlam (src/coslam.cpp: frame loop, initialisation, pose, classification,
// grouping, key frames and BA, scale; src/mapping.cpp: new points and registration).
#include <array>
#include <deque>
#include <future>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "encircle/coslam/coslam.hpp"
#include "encircle/coslam/moving_region.hpp"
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
};

/// Per-camera runtime state.
struct CameraRuntime {
  std::string name;
  geometry::CameraModel camera;  // as calibrated (raw image pixels)
  geometry::CameraModel ideal;   // camera.ideal(): the undistorted pixels every View is in
  std::unique_ptr<feature_tracker::FeatureTracker> tracker;
  std::unique_ptr<feature_tracker::BriefExtractor> brief;
  std::uint64_t brief_frame = std::numeric_limits<std::uint64_t>::max();
  cv::Mat grey;  // this frame's image (valid during the call)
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
  std::unordered_map<std::uint64_t, TrackInfo> tracks;
  std::vector<std::uint64_t> order;  // live track ids in tracker order (deterministic loops)
  // Key-frame reference.
  Eigen::Isometry3d T_cw_key = Eigen::Isometry3d::Identity();
  int linked_at_key = 0;
  bool has_key = false;
};

/// A key frame: per camera the pose (if tracking) and the static/uncertain observations.
struct KeyFrame {
  std::uint64_t frame = 0;
  std::vector<std::optional<Eigen::Isometry3d>> T_cw;
  std::vector<std::vector<std::pair<std::uint64_t, Eigen::Vector2d>>> observations;
};

/// A bundle adjustment in flight.
struct BaJob {
  std::vector<std::pair<std::uint64_t, int>> camera_of;  // BaCamera → (key frame, camera)
  std::vector<std::uint64_t> point_of;                   // BaPoint → map point id
  std::future<BaResult> future;
  bool stale = false;  // the map was rescaled since the snapshot: discard the result
};

struct CoSlam::Impl {
  explicit Impl(CoSlamOptions o);

  FrameResult run(Time stamp, std::span<const TrackedCameraInput> inputs, double tracking_ms);
  void ingest(int c, const TrackedCameraInput& in);
  bool try_initialize(FrameResult& r);
  void update_pose(int c);
  void relocalize(int c);
  void classify(FrameResult& r);
  void group_cameras();
  void map_inter_camera(FrameResult& r);
  void register_points(FrameResult& r);
  void map_intra_camera(FrameResult& r);
  void key_frames(FrameResult& r);
  void launch_ba();
  bool apply_ba(const BaResult& res, const BaJob& job);
  void poll_ba(FrameResult& r, bool wait);
  void correct_scale(FrameResult& r);
  void update_moving_region(Time stamp);
  void apply_scale(double factor, const Eigen::Vector3d& pivot);
  void outputs(FrameResult& r);

  const PointDescriptor& descriptor(int c, std::uint64_t track_id);
  View view_of(int c, const Eigen::Vector2d& uv) const;
  bool usable(int c) const {
    return cams[static_cast<std::size_t>(c)].present &&
           cams[static_cast<std::size_t>(c)].state == CameraState::kTracking;
  }

  CoSlamOptions opt;
  int nc = 0;
  std::vector<CameraRuntime> cams;
  Map map;
  std::uint64_t frame = 0;
  bool initialized = false;
  double scale_total = 1.0;
  std::deque<KeyFrame> key_frames_;
  std::uint64_t last_key_frame = 0;
  std::optional<BaJob> ba;
  double gate_view = 0.0;  // χ²₂(1 − α)
  double epipolar_gate_px = 0.0;
  std::unordered_map<std::uint64_t, std::vector<CurrentView>> views_by_point;
  std::vector<std::uint8_t> key_frame_now;
  MovingRegion region;
  std::vector<RegionImageBox> region_box;  // per camera, this frame (empty when none)
};

}  // namespace encircle::coslam
