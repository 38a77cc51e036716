#pragma once
/// @file
/// The CoSLAM back-end (seed 000 §III-A; Zou & Tan TPAMI 2013): takes synchronized frame sets
/// of N cameras and gives every camera's pose in the world frame (fixed by the AR tags), the
/// static map and the dynamic points (the moving target).
///
/// Per frame set, in order (research/slam_anchors.md §1.2 lists the original's loop):
///  1. feature tracking per camera (feature_tracker core: FAST + KLT + BRIEF re-check,
///     seed 000 §III-A.2), cameras in parallel; tracks are undistorted (CameraModel::undistort_px)
///     into each camera's ideal model, which every later stage works in;
///  2. until initialised: ArUco detection and multi-camera initialisation (initializer.hpp);
///  3. pose of every tracking camera by robust PnP on its tracks linked to static points, from
///     a constant-velocity prediction (lost cameras relocalise by descriptor matching);
///  4. classification of every observed map point (map.hpp: static / dynamic / false);
///  5. camera grouping (cameras sharing map points; a camera without overlap keeps tracking
///     alone in the common world frame and rejoins when it shares points again);
///  6. mapping: new points from matches between cameras of a group at the same instant
///     (descriptor + epipolar gate) and from single-camera tracks with enough parallax; active
///     map points re-registered into cameras that do not observe them (projection + descriptor);
///  7. key frames; a sliding-window bundle adjustment on a worker thread that never blocks
///     tracking (results are applied when ready), or inline in synchronous mode;
///  8. optional scale-drift correction from the known target height (scale.hpp).
///
/// Threading: one caller at a time (process* are not re-entrant); the BA worker touches only
/// its own snapshot. Deterministic when `synchronous_ba` is set.
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/coslam/bundle_adjustment.hpp"
#include "encircle/coslam/geometry.hpp"
#include "encircle/coslam/initializer.hpp"
#include "encircle/coslam/map.hpp"
#include "encircle/coslam/moving_region.hpp"
#include "encircle/coslam/scale.hpp"
#include "encircle/feature_tracker/options.hpp"
#include "encircle/feature_tracker/tracker.hpp"

namespace encircle::coslam {

/// One camera's frame in a set.
struct CameraFrameInput {
  cv::Mat image;  ///< CV_8UC1 grey or CV_8UC3 BGR; empty = this camera has no frame in the set
  Time stamp;     ///< capture stamp
};

/// A synchronized frame set: one entry per configured camera, in configured order.
struct FrameSetInput {
  Time stamp;  ///< the set's stamp (e.g. the latest capture stamp)
  std::vector<CameraFrameInput> cameras;
};

/// One camera's tracks computed elsewhere (the SFU split: trackers on the robots).
struct TrackedCameraInput {
  bool present = false;  ///< false = no frame from this camera in the set
  Time stamp;
  std::vector<feature_tracker::Track> tracks;    ///< live tracks, image (distorted) pixels
  std::vector<feature_tracker::LostTrack> lost;  ///< tracks that ended
  /// The image (CV_8UC1): descriptors for matching, markers at initialisation. Empty when the
  /// tracks came from a front-end elsewhere (issue 16, the track-set path): then `descriptors`
  /// and `markers` stand for it.
  cv::Mat grey;
  /// Without grey: BRIEF descriptors the front-end computed in this frame (births, re-checks
  /// passed; feature_tracker::TrackerFrame::descriptors). A track keeps the last one received;
  /// a track without one yet (its birth set was lost) is left out of descriptor matching until
  /// its next re-check brings one. Ignored when grey is given.
  std::vector<feature_tracker::TrackDescriptor> descriptors;
  /// Without grey: the AR tags the front-end detected (image pixels); nullopt = none detected.
  /// Ignored when grey is given (markers are detected on it).
  std::optional<std::vector<MarkerObservation>> markers;
};

/// Mapping settings.
struct MappingOptions {
  int inter_camera_interval_frames = 1;  ///< match unmapped tracks across cameras every N sets
  int max_hamming = 60;                  ///< bits of 256 for a cross-camera or registration match
  double ratio = 0.8;                    ///< best / second-best descriptor distance
  double min_parallax_rad = 0.035;       ///< new points need rays meeting at ≥ 2°
  double min_depth_m = 0.2;              ///< new points closer than this are rejected
  double max_depth_m = 30.0;             ///< or farther
  int min_track_age_frames = 8;          ///< single-camera points: track at least this old
  int track_sample_interval_frames = 4;  ///< a track's pose/pixel sample every N frames
  int max_track_samples = 8;             ///< first + latest samples kept per track
  int max_new_points_per_camera = 150;   ///< per frame set, single-camera mapping
  bool register_points = true;           ///< project active points into cameras not seeing them
  int active_window_frames = 90;         ///< points seen within this many frames are active
  double dynamic_search_px = 10.0;       ///< extra search radius for dynamic points (motion)
  int min_shared_points = 5;             ///< cameras sharing this many points form a group
  int point_sample_interval_frames = 5;  ///< a point's observation history sample every N frames
  double min_sample_baseline_m =
      0.02;  ///< … and only after the camera moved this far (point and track samples)
  int max_point_samples = 12;
  int forget_after_frames = 900;  ///< points unseen this long are dropped (30 s)
  /// … checked every this many frame sets (1 s: a scan of the whole map, and a point kept a
  /// second longer costs nothing).
  int forget_interval_frames = 30;
  /// Single-camera mapping skips tracks within this distance of a dynamic point's pixel (the
  /// moving object: a track on it whose motion is along the epipolar direction would triangulate
  /// to a consistent but false static point).
  double dynamic_mask_radius_px = 40.0;
  /// Static and uncertain points are re-triangulated from their observation samples (first and
  /// recent views of every camera) plus the current views every this many frames, as parallax
  /// grows (the original's sequential re-triangulation); kept when every view passes the χ²
  /// gate and the covariance shrank. 0 disables.
  int refine_interval_frames = 10;
  int max_refinements_per_frame = 300;
  /// Cameras of different groups are matched for new points only when their optical axes are
  /// within 60° (cosine ≥ 0.5): beyond that their views hardly overlap, and matching them costs
  /// an all-pairs descriptor search for nothing.
  double min_inter_camera_axis_cosine = 0.5;
  /// Active points are not registered into a camera where they project within this distance of
  /// the image border: the track there (if any) is about to leave the image.
  double registration_border_px = 8.0;
  /// Single-camera mapping keeps away from the dynamic points re-triangulated within the last
  /// this many frame sets (1 s at 30 Hz: where the moving object is now).
  int dynamic_mask_window_frames = 30;
  /// A track's first sample and the current camera must be this far apart for single-camera
  /// triangulation: a rotation alone (a camera turning on the spot) gives parallax but no depth.
  double min_intra_camera_baseline_m = 1e-3;
  /// Throws InvalidArgument naming the field (scope "coslam.mapping").
  void validate() const;
};

/// Key frames and the windowed bundle adjustment.
struct KeyFrameOptions {
  int min_interval_frames = 5;     ///< at most one key frame per this many sets
  double translation_m = 0.15;     ///< a camera moved this far since its last key frame
  double rotation_rad = 0.0873;    ///< or turned this much (5°, the original's view-angle change)
  double min_linked_ratio = 0.75;  ///< or keeps fewer than this share of its linked tracks
  int max_interval_frames = 60;    ///< a key frame at least this often while moving
  int window = 5;                  ///< BA over the last N key frames (original: 5)
  int fixed_key_frames = 2;        ///< the oldest ones are held fixed (gauge; original: 2)
  bool bundle_adjust = true;
  BaOptions ba;  ///< robust loss, iterations
  /// Throws InvalidArgument naming the field (scope "coslam.key_frames").
  void validate() const;
};

// MovingObjectOptions (the moving object's region) is in moving_region.hpp, beside the class.

/// Which correspondences feed the per-camera PnP.
struct PoseOptions {
  /// The image is split into cols × rows blocks and at most per_block static points per block
  /// are used (the original samples one static feature per 16 × 12 block, research notes §1.3):
  /// a richly textured moving object close to the camera cannot outvote the background.
  int grid_cols = 16;
  int grid_rows = 12;
  int per_block = 2;
  /// Uncertain (new) points are used when fewer than this many static points are linked, or —
  /// if they were triangulated from a moving camera (MapPoint::motion_verified) — once they
  /// passed the static test for uncertain_min_frames frames: new near-field points carry the
  /// translation when only far structure is confirmed (they are weighted by their uncertainty
  /// and balanced per block like the rest). A negative value: never.
  int min_static_points = 40;
  int uncertain_min_frames = 2;
  bool constant_velocity_prior = true;  ///< predict the pose with the last frame's motion
  /// A camera with fewer PnP inliers than this is lost (a handful of points gives a pose, but
  /// not one to steer by); it relocalises against the map.
  int min_inliers = 25;
  /// A camera whose tracks moved by less than this (median over all tracks, px per frame) is
  /// standing still: its pose is held instead of re-estimated. The median over every track —
  /// background is the majority of tracks even where a close, textured moving object
  /// dominates the mapped points — keeps a moving target from dragging a standing camera
  /// (LK jitter on a still image is a few hundredths of a pixel; 0.15 m/s past a wall 5 m away
  /// moves it 0.6 px per frame at 30 Hz). 0 disables.
  double stationary_median_px = 0.1;
  /// … judged only over at least this many tracks that existed in the last frame (fewer: the
  /// pose is estimated; a median of a handful of tracks on the moving object would hold a
  /// moving camera).
  int stationary_min_tracks = 20;
  /// The parallax check (issue 16; docs/results.md "Detecting the frozen camera"): every
  /// parallax_interval_frames the bearings of the camera's background tracks (linked to
  /// static or uncertain points outside the moving-object region) now and parallax_window_frames
  /// ago are fitted by one rotation (fit_rotation, parallax_gate_px). When it explains less than
  /// parallax_max_share of them, the tracks need a translation of about
  /// median residual / median |1/depth − its median| (depths from the map at the old pose); a
  /// camera whose estimate moved less than parallax_moved_ratio of that is flagged
  /// (CameraOutput::translation_suspect): its map points agree with the pose but its own tracks
  /// do not. 0 frames disables.
  int parallax_window_frames = 30;
  int parallax_interval_frames = 3;
  double parallax_gate_px = 1.0;
  double parallax_max_share = 0.85;
  double parallax_moved_ratio = 0.35;
  int parallax_min_tracks = 30;
  /// Throws InvalidArgument naming the field (scope "coslam.pose").
  void validate() const;
};

/// How a lost camera relocalises (BRIEF matching of its tracks against the map, then PnP
/// RANSAC). The candidates are bounded — recent points in front of the last pose — because
/// repetitive texture elsewhere in the map would defeat the ratio test.
struct RelocalizationOptions {
  int recent_frames = 300;      ///< candidate points seen within this many frame sets (10 s)
  double min_depth_m = 0.2;     ///< … at least this far in front of the camera's last pose
  double view_margin = 0.5;     ///< … projecting within the image widened by this share per side
  int max_candidates = 3000;    ///< the newest this many (matching cost ∝ tracks × candidates)
  double ratio = 0.9;           ///< best / second-best descriptor distance (looser than mapping's
                                ///< 0.8: the candidates are already restricted to the view)
  int ransac_iterations = 500;  ///< PnP RANSAC iterations (no prior pose to start from)
  /// Throws InvalidArgument naming the field (scope "coslam.relocalization").
  void validate() const;
};

/// Every setting of the back-end.
struct CoSlamOptions {
  std::vector<std::string> camera_names;  ///< one per camera ("r1", "r2", ...)
  /// One per camera: the camera as calibrated (its camera_info: dds::camera_model_from). Tracks
  /// and marker corners are undistorted at the input into each camera's ideal() model.
  std::vector<geometry::CameraModel> calibrations;
  /// σ of a feature's position, px: propagated into every χ² gate (classification, PnP,
  /// triangulation, BA whitening) at construction; overrides the nested structs' values.
  double pixel_sigma_px = 1.0;
  feature_tracker::TrackerOptions tracker;
  ClassifierOptions classifier;
  PnpOptions pnp;
  PoseOptions pose;
  InitializerOptions init;  ///< markers: the AR tags' world corners (required)
  MarkerDetectorOptions marker_detector;
  MappingOptions mapping;
  KeyFrameOptions key_frames;
  ScaleCorrectionOptions scale;
  MovingObjectOptions moving_object;
  DynamicMotionOptions
      dynamic_motion;  ///< dynamic points reported once their motion agrees (issue 15)
  UnifyOptions unify;  ///< duplicate static points merged (checkUnify; map.hpp, issue 15)
  int min_dynamic_frames_to_report = 2;  ///< a dynamic point is output after this many fits
  int relocalize_min_inliers = 30;       ///< PnP inliers (and matches) a relocalisation needs
  RelocalizationOptions relocalization;
  /// Run the BA inline, without its wall-clock cap (BaOptions::max_solver_time_s), so that a run
  /// does not depend on the machine's speed or load (deterministic tests and lockstep runs).
  bool synchronous_ba = false;
  bool report_observations = false;  ///< fill FrameResult::observed_points (evaluation)
  int num_threads = 2;               ///< cameras tracked / posed in parallel

  /// Throws OptionError naming every broken field (scope "coslam"): validate_settings() and
  /// one valid calibration per camera.
  void validate() const;
  /// Every rule but the calibrations' (they arrive with the cameras' camera_info, after the
  /// manifest was checked): camera_names, the nested structs, the ranges of the tunables.
  void validate_settings() const;
};

/// Values match idl/encircle.idl CAMERA_*.
enum class CameraState : std::uint8_t {
  kUninitialized = 0,
  kTracking = 1,
  kLost = 2,
};

/// Short name ("uninitialized", "tracking", "lost").
const char* to_string(CameraState s);

/// One camera after a frame set.
struct CameraOutput {
  std::string name;
  CameraState state = CameraState::kUninitialized;
  bool has_frame = false;  ///< the set carried a frame of this camera
  int group = -1;          ///< camera group (lowest camera index in it); −1 when not tracking
  Time stamp;              ///< capture stamp of the frame the pose refers to
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  ///< optical frame → world
  Matrix6d covariance =
      Matrix6d::Zero();    ///< of T_world_camera (position m, rotation rad; PnpResult)
  int num_features = 0;    ///< live tracks
  int num_registered = 0;  ///< PnP inliers
  bool stationary =
      false;  ///< the camera stood still: pose held (PoseOptions::stationary_median_px)
  double median_motion_px = 0.0;  ///< median image motion of the tracks since the last frame
  /// The parallax check (PoseOptions::parallax_window_frames), NaN when not run in this set:
  /// the share of background tracks one rotation explains over the window, the translation
  /// their parallax needs (m), and how far the estimate moved over the window (m).
  double parallax_share = std::numeric_limits<double>::quiet_NaN();
  double parallax_translation_m = std::numeric_limits<double>::quiet_NaN();
  double parallax_moved_m = std::numeric_limits<double>::quiet_NaN();
  /// The tracks need translation the estimate does not have (a frozen pose).
  bool translation_suspect = false;
  double reprojection_rms_px = 0.0;
  bool key_frame = false;
};

/// A map point as published.
struct PointOutput {
  std::uint64_t id = 0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  PointClass point_class = PointClass::kStatic;
  int num_views = 0;  ///< cameras observing it in this frame set
  /// Where it was seen in this set: per camera the undistorted pixel (NaN when not seen).
  std::vector<Eigen::Vector2d> uv_px;
  const char* decision =
      "";  ///< reason of its last classification ("static ok", "dynamic fit", ...)
  std::uint64_t created_frame = 0;
};

/// Wall time of each stage, ms.
struct StageTimes {
  double tracking_ms = 0.0;
  double initialization_ms = 0.0;
  double pose_ms = 0.0;
  double classification_ms = 0.0;
  double mapping_ms = 0.0;
  double key_frame_ms =
      0.0;  ///< key frame bookkeeping, BA launch, and the BA itself when synchronous
  double scale_ms = 0.0;
  double total_ms = 0.0;
};

/// What one frame set produced.
struct FrameResult {
  Time stamp;
  std::uint64_t frame_index = 0;  ///< 0 for the first set
  bool initialized = false;       ///< the world frame is fixed (tags registered)
  bool initialized_now = false;   ///< initialisation succeeded in this set
  std::string init_failure;       ///< why initialisation failed in this set (empty otherwise)
  double scale = 1.0;             ///< world metres per map unit: tag scale × drift corrections
  std::vector<CameraOutput> cameras;
  std::vector<PointOutput> dynamic_points;  ///< re-triangulated in this set
  /// Every map point observed in this set, any class (only with report_observations).
  std::vector<PointOutput> observed_points;
  ClassCounts counts;
  int new_points = 0;
  int registered_points = 0;  ///< links made by projection into other cameras
  int merged_points = 0;      ///< duplicate points merged into older ones (UnifyOptions)
  /// … of which the older had been unseen longer than MappingOptions::active_window_frames
  /// (beyond the registration's reach: a place revisited).
  int merged_revisits = 0;
  bool ba_started = false;
  bool ba_applied = false;
  double ba_rms_px = 0.0;    ///< of the BA applied in this set
  double ba_solve_ms = 0.0;  ///< wall time that BA took (on the worker, or inline when synchronous)
  int ba_cameras = 0;        ///< its problem size
  int ba_points = 0;
  std::optional<ScaleCorrection> scale_correction;  ///< applied in this set
  /// The motion check of this set's dynamic points (DynamicMotionOptions).
  DynamicMotionStats dynamic_motion;
  bool moving_region_valid = false;  ///< MovingObjectOptions: a region is held
  Eigen::Vector2d moving_region_xy_m = Eigen::Vector2d::Zero();  ///< its centre, world
  StageTimes times;
};

/// The CoSLAM back-end.
class CoSlam {
 public:
  /// Validates the options (throws InvalidArgument naming the field).
  explicit CoSlam(CoSlamOptions options);
  ~CoSlam();
  CoSlam(const CoSlam&) = delete;
  CoSlam& operator=(const CoSlam&) = delete;

  /// Tracks every camera's image and runs the back-end. Throws InvalidArgument when the set
  /// has the wrong number of cameras, an image of the wrong type or size, or no frame at all.
  FrameResult process(const FrameSetInput& set);
  /// The back-end on tracks computed elsewhere (one entry per camera), each with its grey image
  /// or, without it, with the descriptors and markers the front-end sent (TrackedCameraInput).
  /// Throws InvalidArgument on a wrong camera count, a grey image not CV_8UC1, a track position
  /// not finite, or a descriptor of a track not in the camera's set.
  FrameResult process_tracked(Time stamp, std::span<const TrackedCameraInput> cameras);

  /// Map points of one class (static: the map published on rt/slam/map_points).
  std::vector<PointOutput> map_points(PointClass point_class = PointClass::kStatic) const;
  bool initialized() const;
  /// Blocks until a running bundle adjustment finished and applies it (tests, shutdown).
  void finish_bundle_adjustment();
  const CoSlamOptions& options() const;

  /// Read access to the map (diagnostics, evaluation).
  const Map& map() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace encircle::coslam
