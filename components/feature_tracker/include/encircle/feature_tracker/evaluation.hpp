#pragma once
/// @file
/// Ground-truth evaluation of feature tracks (seed 000 §III-A.2, Figs. 2–3): for every track,
/// where its point really is in each frame, whether it drifted off it, and whether the drifted
/// tracks gather on occlusion boundaries — the failure the BRIEF re-check is there to remove.
///
/// The scene is described per frame by a FrameTruth oracle, so the same evaluator runs on the
/// synthetic occlusion scene of the tests and on rendered simulation frames:
///  - lift(pixel): the surface point seen at a pixel (a surface id and coordinates on it,
///    e.g. world metres, or texture pixels), used once, where the track is born;
///  - project(point): where that surface point appears in the frame and whether it is visible
///    (not occluded), used in every frame of the track's life;
///  - labels (optional): a surface id per pixel, from which the distance to the nearest
///    occlusion boundary (a change of label) is measured.
///
/// Definitions. A track observation (one track in one frame) is *false* when its true point is
/// hidden or out of view, or it lies further than false_error_px from the true point's image.
/// It is *near a boundary* when its position is within boundary_band_px of a label change.
/// Coverage is the fraction of coverage grid cells holding at least one track.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "encircle/feature_tracker/tracker.hpp"

namespace encircle::feature_tracker {

/// A point on a scene surface, as the ground truth names it.
struct SurfacePoint {
  int surface = 0;  ///< surface id (same ids as FrameTruth::labels)
  double u = 0.0;   ///< coordinates on the surface, in the oracle's own units
  double v = 0.0;
  double w = 0.0;
};

/// Where a surface point appears in a frame.
struct Projection {
  cv::Point2d pixel;     ///< px, OpenCV pixel coordinates (may lie outside the image)
  bool visible = false;  ///< in view and not occluded
};

/// Ground truth of one frame.
struct FrameTruth {
  /// Pixel → the surface point seen there; nullopt where nothing is known (track unevaluated).
  std::function<std::optional<SurfacePoint>(cv::Point2d pixel)> lift;
  /// Surface point → its image in this frame; nullopt if it has no image (e.g. behind the camera).
  std::function<std::optional<Projection>(const SurfacePoint& point)> project;
  /// CV_8UC1 or CV_32SC1 surface id per pixel; empty: boundary distances are not measured.
  cv::Mat labels;
};

/// Thresholds of the evaluation.
struct EvaluationOptions {
  /// px, a track further than this from its true point's image is false.
  double false_error_px = 2.0;
  /// px, a track within this distance of a label change is near an occlusion boundary.
  double boundary_band_px = 6.0;
  /// Coverage grid, cells across and down the image.
  int coverage_cols = 16;
  int coverage_rows = 12;

  /// Throws encircle::InvalidArgument naming the broken field (scope "track_evaluation").
  void validate() const;
};

/// Per-frame figures.
struct FrameEvaluation {
  std::uint64_t frame_index = 0;
  int live = 0;                 ///< live tracks
  int evaluated = 0;            ///< of which with a known true point
  int false_tracks = 0;         ///< false observations in this frame
  int false_near_boundary = 0;  ///< false and near an occlusion boundary
  int near_boundary = 0;        ///< every observation near an occlusion boundary
  double coverage = 0.0;        ///< fraction of coverage cells with a track
};

/// Figures over a whole sequence.
struct TrackEvaluation {
  std::uint64_t frames = 0;
  std::uint64_t observations = 0;  ///< track observations evaluated
  std::uint64_t unevaluated_observations =
      0;  ///< track observations whose birth could not be lifted
  std::uint64_t false_observations = 0;
  std::uint64_t false_near_boundary_observations = 0;
  std::uint64_t near_boundary_observations = 0;
  std::uint64_t tracks = 0;             ///< distinct tracks seen
  std::uint64_t tracks_ever_false = 0;  ///< tracks false in at least one frame
  std::uint64_t tracks_ever_false_near_boundary = 0;
  /// False observations near a boundary, by the surface the track was born on (e.g. the
  /// background points that snapped to an occluder's edge, seed 000 Fig. 2).
  std::map<int, std::uint64_t> false_near_boundary_by_birth_surface;
  double false_fraction = 0.0;  ///< false / evaluated observations
  double mean_false_near_boundary_per_frame = 0.0;
  double mean_live_per_frame = 0.0;
  double mean_error_px = 0.0;         ///< mean image error of the correct (not false) observations
  double mean_lifetime_frames = 0.0;  ///< frames a track was seen, averaged over tracks
  double median_lifetime_frames = 0.0;
  double mean_coverage = 0.0;  ///< per-frame coverage averaged over frames
  std::vector<FrameEvaluation> per_frame;
};

/// Evaluates tracks frame by frame against ground truth. Feed frames in order.
class TrackEvaluator {
 public:
  /// Throws encircle::InvalidArgument if the options are invalid.
  explicit TrackEvaluator(const EvaluationOptions& options = {});

  /// Adds one tracker frame and the ground truth of that same frame. A track is anchored
  /// (lifted) in the first frame it appears in.
  /// Throws encircle::InvalidArgument if truth.lift or truth.project is empty, or labels do
  /// not match the frame size.
  void add_frame(const TrackerFrame& frame, const FrameTruth& truth);

  /// Figures so far.
  TrackEvaluation result() const;

 private:
  struct TrackRecord {
    std::optional<SurfacePoint> anchor;
    std::uint64_t frames_seen = 0;
    bool ever_false = false;
    bool ever_false_near_boundary = false;
  };
  EvaluationOptions options_;
  std::map<std::uint64_t, TrackRecord> records_;
  TrackEvaluation totals_;
  double error_sum_px_ = 0.0;
  std::uint64_t error_count_ = 0;
  double coverage_sum_ = 0.0;
  std::uint64_t live_sum_ = 0;
  cv::Mat boundary_distance_;  // scratch
};

/// Evaluates a whole sequence: frames[k] against truth(k) for every k. See TrackEvaluator.
TrackEvaluation evaluate_tracks(const std::vector<TrackerFrame>& frames,
                                const std::function<FrameTruth(std::size_t k)>& truth,
                                const EvaluationOptions& options = {});

/// Distance (px, CV_32FC1) of every pixel to the nearest label change of a label image.
cv::Mat label_boundary_distance(const cv::Mat& labels);

/// Fraction of cols × rows grid cells over the image that hold at least one of the tracks.
double track_coverage(const std::vector<Track>& tracks, cv::Size image_size, int cols, int rows);

}  // namespace encircle::feature_tracker
