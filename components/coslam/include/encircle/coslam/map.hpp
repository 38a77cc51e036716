#pragma once
/// @file
/// The CoSLAM map and its per-frame point classification (seed 000 §III-A; Zou & Tan TPAMI 2013
/// §5; research/slam_anchors.md §1.3 "Map-point classification").
///
/// A map point is linked to at most one live feature track per camera. New points start
/// `uncertain` (the paper labels them static; the original code holds them "uncertain" for 30
/// frames, research notes §1.3) and become `static` after passing the static test for
/// ClassifierOptions::frames_to_confirm frames. At every frame each observed point is tested:
///
///  * static test: every current view's reprojection of the stored position must pass the
///    gate d² = eᵀ(σ²I + JΣJᵀ)⁻¹e ≤ χ²₂(1 − α) (pixel noise σ plus the point's propagated
///    covariance Σ; α the false-alarm probability per view);
///  * a static/uncertain point that fails is re-triangulated from the different cameras' views
///    at the same instant (seed 000: "dynamic points should be at the same position for
///    different cameras at the same time"): if that fits (each view |e|²/σ² ≤ χ²₂(1 − α), the
///    whole fit Σ|e|²/σ² ≤ χ²_{2n−3}(1 − α), in front of every camera, and the point's standard
///    deviation below max_relative_uncertainty of its depth, the original's 0.2) it becomes
///    `dynamic`; otherwise it is `false` and discarded. With three or more views, dropping the
///    single worst view may save a static point instead (the original's isStaticRemovable).
///    A point seen by one camera cannot be re-triangulated: its failing view is unlinked and a
///    point failing max_static_failures times (or an uncertain one failing once) is false.
///  * a dynamic point is re-triangulated every frame it has two views; with one view it waits
///    up to max_single_view_frames; it returns to static after staying still (displacement
///    d² ≤ χ²₃(1 − α)) for frames_still_to_static frames (original: 50).
///
/// Every threshold is derived from σ and α (chi2_quantile), so a calibrated pixel noise sets
/// them all; the original code's fixed values (Mahalanobis² ≤ 1 with pixel variance 12 ≈
/// |e| ≤ 3.5 px; SFU variance 3 ≈ 1.7 px) correspond to σ ≈ 0.9–1.3 px at α = 10⁻³.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/coslam/geometry.hpp"
#include "encircle/feature_tracker/brief.hpp"

namespace encircle::coslam {

/// Class of a map point; values match idl/encircle.idl POINT_*.
enum class PointClass : std::uint8_t {
  kStatic = 0,
  kDynamic = 1,
  kFalse = 2,
  kUncertain = 3,
};

/// Short name ("static", "dynamic", "false", "uncertain").
const char* to_string(PointClass c);

/// 256-bit binary descriptor (upright BRIEF of the feature tracker) of a point's appearance:
/// the tracker's own type, compared by its feature_tracker::hamming_distance.
using PointDescriptor = feature_tracker::BriefDescriptor;

/// A past observation kept for refinement: which camera, when, from where, and the pixel.
struct PointSample {
  int camera = 0;
  std::uint64_t frame = 0;
  View view;
};

/// One map point.
/// A dynamic point's same-instant fit: where it was at `stamp`.
struct DynamicFix {
  Time stamp;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
};

struct MapPoint {
  std::uint64_t id = 0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  PointClass point_class = PointClass::kUncertain;
  std::uint64_t created_frame = 0;
  std::uint64_t class_since_frame = 0;  ///< frame of the last class change
  std::uint64_t last_seen_frame = 0;    ///< last frame with at least one view
  std::vector<std::uint64_t> track_id;  ///< per camera: the linked track (0 = none)
  std::vector<PointSample> samples;     ///< first and recent observations (bounded)
  PointDescriptor descriptor{};         ///< appearance at creation (re-registration)
  bool has_descriptor = false;
  int consistent_frames = 0;   ///< consecutive frames passing the static test
  int static_failures = 0;     ///< single-view static-test failures so far
  int single_view_frames = 0;  ///< dynamic: consecutive frames with fewer than two views
  int dynamic_frames = 0;      ///< frames classified dynamic with a fresh triangulation
  int still_frames = 0;        ///< dynamic: consecutive frames within the still gate of `anchor`
  Eigen::Vector3d anchor_world = Eigen::Vector3d::Zero();  ///< dynamic: position still_frames ago
  Eigen::Matrix3d anchor_covariance_m2 = Eigen::Matrix3d::Zero();
  std::uint64_t dynamic_stamp_frame = 0;  ///< dynamic: frame of the last re-triangulation
  const char* last_decision = "new";      ///< reason of the last classification (diagnostics)
  std::uint64_t refined_frame = 0;        ///< last re-triangulation from the samples
  /// Triangulated from views of a moving camera (single-camera mapping over a baseline): a
  /// wrong depth would already have failed, unlike a two-camera match seen from one place.
  bool motion_verified = false;
  /// Set by the pipeline while the point lies in the moving object's region: an uncertain
  /// point is not confirmed static there.
  bool hold_uncertain = false;
  /// Dynamic: the recent same-instant fits (stamp, world position), newest last, at most
  /// DynamicMotionOptions::window_fixes (the motion check, classification.hpp).
  std::vector<DynamicFix> dynamic_fixes;
  /// Dynamic: the motion check passed in this frame set (the point is reported).
  bool motion_consistent = false;
  /// Dynamic: consecutive fits whose motion disagreed with the moving object's.
  int inconsistent_frames = 0;

  /// Number of cameras currently linked.
  int num_linked() const;
};

/// Thresholds of the classification; the gates derive from σ and α (see the file comment).
struct ClassifierOptions {
  double pixel_sigma_px = 1.0;            ///< σ of a tracked feature's position (+ pose error)
  double false_alarm_probability = 1e-3;  ///< α: chance that a correct view fails a gate
  double max_relative_uncertainty = 0.2;  ///< dynamic test: √trace Σ ≤ this × depth (original 0.2)
  double min_dynamic_parallax_rad = 0.02;  ///< dynamic test: rays must meet at ≥ this angle
  int frames_to_confirm = 30;  ///< uncertain → static after this many passing frames (original: 30)
  /// … and only once a camera observed it consistently from at least this far (m) from where
  /// that camera first saw it: views from one place cannot expose a wrong depth (a false
  /// cross-camera match on repetitive texture triangulates to a consistent wrong point).
  double confirm_baseline_m = 0.05;
  int max_static_failures = 2;     ///< single-view failures before a static point is false
  int max_single_view_frames = 5;  ///< dynamic with < 2 views for longer → false
  int frames_still_to_static =
      15;  ///< dynamic → static after standing still this long (original: 50)

  /// Throws InvalidArgument naming the field (scope "coslam.classifier").
  void validate() const;
  /// Per-view static / dynamic gate: χ²₂(1 − α).
  double view_gate_chi2() const;
  /// Whole-fit gate of an n-view re-triangulation: χ²_{2n−3}(1 − α).
  double fit_gate_chi2(int num_views) const;
  /// Displacement gate of the still test: χ²₃(1 − α).
  double still_gate_chi2() const;
};

/// A current-frame observation of a point by one camera.
struct CurrentView {
  int camera = 0;
  std::uint64_t track_id = 0;
  View view;
};

/// What the classifier decided for one point at one frame.
struct ClassifierDecision {
  enum class Action : std::uint8_t {
    kKeep,        ///< class unchanged, position unchanged
    kUpdate,      ///< class and/or position changed (see the fields)
    kUnlinkView,  ///< drop the view of `unlink_camera`; class unchanged
    kDiscard,     ///< the point is false: remove it
  };
  Action action = Action::kKeep;
  PointClass point_class = PointClass::kUncertain;  ///< class after the decision
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  bool retriangulated = false;  ///< p_world comes from this frame's views
  int unlink_camera = -1;
  double max_view_chi2 = 0.0;  ///< worst static-test d² over the views
  const char* reason = "";     ///< short why ("static ok", "dynamic fit", "fit failed", ...)
};

/// Classifies one point against its current views (pure: does not modify the point).
/// `views` must come from distinct cameras.
ClassifierDecision classify_point(const MapPoint& point, std::span<const CurrentView> views,
                                  const ClassifierOptions& options);

/// Counts per class.
struct ClassCounts {
  int num_static = 0;
  int num_dynamic = 0;
  int num_uncertain = 0;
  int num_false = 0;  ///< discarded in this frame (false points are not kept)
};

/// The map: points by id, and per camera the track → point links.
class Map {
 public:
  /// `num_cameras` fixes the per-camera link tables.
  explicit Map(int num_cameras, ClassifierOptions options = {});

  int num_cameras() const { return num_cameras_; }
  const ClassifierOptions& options() const { return options_; }

  /// Adds a point (uncertain unless `point_class` says otherwise) with links to the given
  /// (camera, track) pairs; returns its id. A track already linked elsewhere is moved.
  std::uint64_t add_point(const Eigen::Vector3d& p_world, const Eigen::Matrix3d& covariance_m2,
                          std::span<const CurrentView> views, std::uint64_t frame,
                          PointClass point_class = PointClass::kUncertain);
  /// Links (camera, track) to a point (unlinking whatever that track or that camera's slot held).
  void link(std::uint64_t point_id, int camera, std::uint64_t track_id);
  /// Removes the link of `camera` from a point.
  void unlink(std::uint64_t point_id, int camera);
  /// Removes a point and its links.
  void erase(std::uint64_t point_id);
  /// Forgets tracks that ended (their links are removed; the points stay).
  void on_track_lost(int camera, std::uint64_t track_id);

  /// The point linked to a camera's track, or nullptr.
  const MapPoint* point_of_track(int camera, std::uint64_t track_id) const;
  MapPoint* point_of_track(int camera, std::uint64_t track_id);
  const MapPoint* find(std::uint64_t id) const;
  MapPoint* find(std::uint64_t id);
  std::size_t size() const { return points_.size(); }
  const std::unordered_map<std::uint64_t, MapPoint>& points() const { return points_; }

  /// Adds a sample of a point's current view to its bounded history (first sample kept;
  /// at most one sample per camera per `interval_frames`, and only when that camera's centre
  /// moved at least `min_baseline_m` since its last sample: repeated views from one place are
  /// not independent information and would make a re-triangulation overconfident).
  void add_sample(MapPoint& point, int camera, std::uint64_t frame, const View& view,
                  int interval_frames, std::size_t max_samples, double min_baseline_m = 0.0);

  /// Merges point `drop` into point `keep` (the older one; duplicate points, unify_points):
  /// `drop`'s camera links move to `keep` where `keep` has none (a camera holding both keeps
  /// `keep`'s), the two sample histories are joined in frame order (the first kept, then the
  /// newest up to `max_samples`), `keep` takes the joint position and covariance and the later
  /// last-seen frame, and `drop` is erased. Throws InvalidArgument when either id is unknown or
  /// they are equal.
  void merge(std::uint64_t keep, std::uint64_t drop, const Eigen::Vector3d& p_world,
             const Eigen::Matrix3d& covariance_m2, std::size_t max_samples);

  /// Runs classify_point on every point with current views and applies the decisions.
  /// `views_by_point` maps point id → its current views. Returns the counts after the frame.
  /// `on_moving_object` (optional): a dynamic point that stopped moving where it returns true
  /// stays dynamic (the tracked object stopped; it is still the object, not scenery).
  ClassCounts classify(
      const std::unordered_map<std::uint64_t, std::vector<CurrentView>>& views_by_point,
      std::uint64_t frame,
      const std::function<bool(const Eigen::Vector3d&)>& on_moving_object = {});

  /// Counts per class (num_false: total discarded since construction).
  ClassCounts counts() const;

 private:
  void apply(MapPoint& p, const ClassifierDecision& d, std::uint64_t frame);
  int num_cameras_;
  ClassifierOptions options_;
  std::unordered_map<std::uint64_t, MapPoint> points_;
  std::vector<std::unordered_map<std::uint64_t, std::uint64_t>> track_to_point_;
  std::uint64_t next_id_ = 1;
  int discarded_total_ = 0;
};

/// Duplicate map points merged (the original CoSLAM's checkUnify, run from its
/// currentMapPointsRegister every 50th frame; research/slam_anchors.md §1.3 "Map point
/// registration"). A world point gets a second map point when its feature is re-detected and
/// the new track is mapped anew instead of re-registered to the old point: a track lost and
/// found again after the active window (MappingOptions::active_window_frames), a descriptor that
/// missed the registration's ratio test, a cross-camera match made before registration ran. The
/// old point then stays unseen and the map holds the place twice, the old copy no longer
/// anchoring the poses. Per camera, every older static point the camera does not observe is
/// projected into it; a newer static point the camera observes within the χ² radius of that
/// projection (σ² plus the old point's projected covariance, χ²₂(1 − α)) whose descriptor is
/// within max_hamming bits — the best of the candidates on both sides by `ratio` — and that no
/// camera observes together with the old one (two live tracks in one image are two points) is
/// a candidate pair. The pair is merged only when one point fits all views of both: the two
/// sample histories and their current views re-triangulated together, every view within
/// χ²₂(1 − α) and the whole fit within χ²_{2n−3}(1 − α) (the original: every view within
/// Mahalanobis² 1 at its pixel variance). The older id is kept (Map::merge), with the older
/// position unless `refit`.
struct UnifyOptions {
  bool enabled = false;      ///< off by default until measured on the closed loop (docs/results.md)
  int interval_frames = 10;  ///< run every this many frame sets (original: 50)
  int max_hamming = 50;      ///< descriptor bits of 256 the two points may differ by
  double ratio = 0.8;        ///< best / second-best descriptor distance, on both sides
  /// The merged point's position and covariance: false keeps the older point's (the histories
  /// and links are joined either way); true takes the joint re-triangulation of both histories.
  /// The joint fit uses each sample's stored pose, which predates the bundle adjustments since,
  /// so it averages an old and a newer frame into one over-confident point: on the closed loop
  /// (2 robots, 140 s) refitting gave ATE 0.247 / 0.182 m on seeds 1 / 3 against 0.151 / 0.123 m
  /// keeping the older point (docs/results.md, "Duplicate points merged").
  bool refit = false;
  /// Throws InvalidArgument naming the field (scope "coslam.unify").
  void validate() const;
};

/// A camera as unify_points sees it: usable (present and tracking), its pose and ideal model.
struct UnifyCamera {
  bool usable = false;
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
  const geometry::CameraModel* camera = nullptr;
};

/// What one unify_points pass did.
struct UnifyStats {
  int candidates = 0;    ///< pairs that passed projection, descriptor and camera tests
  int rejected_fit = 0;  ///< of those, refused by the joint re-triangulation
  int merged = 0;
  /// (kept, dropped) ids, in the order merged (the caller renames `dropped` elsewhere).
  std::vector<std::pair<std::uint64_t, std::uint64_t>> merges;
  /// Per merge: frames the kept point had gone unseen (frame − its last_seen_frame before).
  std::vector<std::uint64_t> unseen_frames;
};

/// Finds and merges duplicate static points (UnifyOptions). `views_by_point`: this frame set's
/// current views of every linked point (point id → views); a merged point's views move to the
/// kept id. The gates use the map's ClassifierOptions (σ, α). `max_samples` bounds the joined
/// sample history. Deterministic: cameras in order, pairs in order of descriptor distance then
/// ids. Throws InvalidArgument when `cameras` has not one entry per map camera or a usable one
/// has no model.
UnifyStats unify_points(Map& map, std::span<const UnifyCamera> cameras,
                        std::unordered_map<std::uint64_t, std::vector<CurrentView>>& views_by_point,
                        std::uint64_t frame, const UnifyOptions& options, std::size_t max_samples);

}  // namespace encircle::coslam
