#pragma once
/// @file
/// What became of each track, on top of feature_tracker::TrackEvaluator (which counts false
/// observations, lifetimes and coverage but does not say, per track, how it ended, nor how many
/// tracks CoSLAM has on the target, nor the median error). Uses the same FrameTruth and the same
/// thresholds (EvaluationOptions), so its false observations equal the evaluator's (the
/// benchmark checks this every run).
///
/// Outcome of a track (seed 000 Figs. 2–3), exclusive, decided over its whole life:
///  - kFalseNearBoundary: born on a static surface, false (hidden, or further than
///    false_error_px from its point) in some frame while on a moving object or within
///    boundary_band_px of one — the background point that snapped to the target's boundary;
///  - kDrifted: false in some frame, but never like that (drifted elsewhere, a target point
///    that slipped, a point tracked while hidden away from any moving object);
///  - kLostAtOcclusion: never false, and the tracker dropped it in a frame where its point was
///    hidden or within boundary_band_px of a moving object (lost as it was being occluded: the
///    desired behaviour);
///  - kCorrect: never false (alive at the end, left the image, or lost elsewhere).
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "encircle/feature_tracker/evaluation.hpp"
#include "encircle/feature_tracker/tracker.hpp"
#include "encircle/tracker_eval/rendered_truth.hpp"

namespace encircle::tracker_eval {

/// How a track ended up; see the file comment.
enum class TrackOutcome : std::uint8_t {
  kCorrect = 0,
  kLostAtOcclusion = 1,
  kDrifted = 2,
  kFalseNearBoundary = 3,
};
inline constexpr int kTrackOutcomeCount = 4;
/// Short name ("correct", "lost_at_occlusion", "drifted", "false_near_boundary").
const char* to_string(TrackOutcome outcome);

/// Track counts of one birth class.
struct OutcomeCounts {
  std::array<std::uint64_t, kTrackOutcomeCount> tracks{};  ///< by TrackOutcome
  std::uint64_t total() const;
  /// Fraction of total() with this outcome (0 when there are no tracks).
  double fraction(TrackOutcome o) const;
};

/// Per-track and per-frame figures the evaluator does not give.
struct OutcomeSummary {
  std::uint64_t frames = 0;
  OutcomeCounts born_static;             ///< tracks born on the room or a marker
  OutcomeCounts born_moving;             ///< tracks born on the target or a robot
  std::uint64_t unevaluated_tracks = 0;  ///< birth pixel could not be lifted
  std::uint64_t false_observations = 0;  ///< must equal TrackEvaluation::false_observations
  /// False observations of static-born tracks on or within the band of a moving object.
  std::uint64_t false_near_moving_observations = 0;
  /// Frames a track stayed false before the tracker dropped it (or the run ended), averaged
  /// over the tracks that became false: the detection delay of the false-track check.
  double mean_false_frames_per_false_track = 0.0;
  /// Live tracks per frame whose point is on the target and that are correct in that frame
  /// (CoSLAM needs these to see the dynamic points), averaged over frames.
  double mean_correct_on_target_per_frame = 0.0;
  double mean_live_on_target_per_frame = 0.0;  ///< live tracks born on the target, per frame
  /// Frames with at least one correct track on the target / frames where the target is seen.
  double frames_with_target_tracks_fraction = 0.0;
  /// Image error of the correct observations of static-born tracks, px.
  double median_error_static_px = 0.0;
  double p90_error_static_px = 0.0;
  double median_error_target_px = 0.0;  ///< correct observations of target-born tracks
  /// Tracks lost by the BRIEF re-check while correct and away from any moving object (a check
  /// that cost a good track), and all BRIEF losses.
  std::uint64_t brief_losses_of_correct_tracks = 0;
  std::uint64_t brief_losses = 0;
};

/// Per-track outcome classification. Feed frames in order, with the same truth as the evaluator.
class TrackOutcomeClassifier {
 public:
  /// Throws encircle::InvalidArgument on invalid options.
  explicit TrackOutcomeClassifier(const feature_tracker::EvaluationOptions& options = {});

  /// Adds one tracker frame and the truth of that frame (the tracks of `frame` and the ones it
  /// lost, whose points are looked up in this frame to see whether they were being occluded).
  void add_frame(const feature_tracker::TrackerFrame& frame, const RenderedTruth& truth);

  /// Figures so far; tracks still alive are classified by what they did up to now.
  OutcomeSummary result() const;

  /// Outcome of one track so far; nullopt for an unknown or unevaluated id.
  std::optional<TrackOutcome> outcome(std::uint64_t id) const;
  /// State of one track in the last frame added (for drawing): nullopt if it was not live.
  struct LiveState {
    bool evaluated = false;
    bool is_false = false;
    bool near_moving = false;
    bool hidden = false;    ///< its point was hidden or out of view
    double error_px = 0.0;  ///< distance to its point's image (when not hidden)
    int birth_surface = 0;
  };
  std::optional<LiveState> last_state(std::uint64_t id) const;
  /// The surface point a track was born on; nullopt for an unknown or unevaluated id.
  std::optional<feature_tracker::SurfacePoint> anchor(std::uint64_t id) const;

 private:
  struct Record {
    std::optional<feature_tracker::SurfacePoint> anchor;
    std::uint64_t false_frames = 0;
    bool ever_false = false;
    bool false_near_moving = false;  // static-born, false while near a moving object
    bool lost_at_occlusion = false;
    bool ended = false;
    std::uint64_t last_frame = 0;
    LiveState last{};
  };
  TrackOutcome classify(const Record& r) const;

  feature_tracker::EvaluationOptions options_;
  std::map<std::uint64_t, Record> records_;
  std::uint64_t frames_ = 0;
  std::uint64_t false_observations_ = 0;
  std::uint64_t false_near_moving_observations_ = 0;
  std::uint64_t correct_on_target_sum_ = 0;
  std::uint64_t live_on_target_sum_ = 0;
  std::uint64_t frames_target_seen_ = 0;
  std::uint64_t frames_with_target_tracks_ = 0;
  std::uint64_t brief_losses_ = 0;
  std::uint64_t brief_losses_correct_ = 0;
  std::vector<float> errors_static_px_;
  std::vector<float> errors_target_px_;
};

}  // namespace encircle::tracker_eval
