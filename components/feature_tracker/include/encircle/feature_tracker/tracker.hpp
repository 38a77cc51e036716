#pragma once
/// @file
/// The CoSLAM front-end tracker of one camera (seed 000 §III-A, §III-A.2): bucketed FAST
/// corners (seed 000 ref. [11]) tracked frame to frame by pyramidal Lucas–Kanade (ref. [3]),
/// with a BRIEF re-check (ref. [4]) that drops tracks which drifted onto an occluder's
/// boundary (Figs. 2–3), plus motion, eigenvalue, error and forward–backward gates.
///
/// Per frame, in order: build the frame's pyramid once (kept as the next frame's "previous");
/// LK every live track; drop tracks that LK lost, that left the image, that moved more than
/// the gate, whose LK error is too large, or (optional) that fail forward–backward; re-check the
/// BRIEF descriptor of tracks due for it (every N frames of a track's life); detect FAST
/// corners outside the mask (border, min distance to live tracks) and add the strongest per
/// bucket cell, emptiest cells first, until max_features. A dropped track is counted under the
/// first check it fails, in that order.
///
/// Deterministic: the same frames and options give the same tracks whatever cv::setNumThreads()
/// says (LK is per-point; FAST runs in a fixed number of stripes merged in order).
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "encircle/core/time.hpp"
#include "encircle/feature_tracker/brief.hpp"
#include "encircle/feature_tracker/options.hpp"

namespace encircle::feature_tracker {

/// Values match idl/encircle.idl FEATURE_NEW / FEATURE_TRACKED.
enum class TrackStatus : std::uint8_t {
  kNew = 0,      ///< detected in this frame
  kTracked = 1,  ///< tracked from the previous frame
};

/// Why a track ended.
enum class LossReason : std::uint8_t {
  kLk = 0,               ///< LK status 0 (window left the image, or eigenvalue too small)
  kOutOfImage = 1,       ///< tracked to a position outside [0, w-1] × [0, h-1]
  kGate = 2,             ///< moved more than max_displacement_px in one frame
  kLkError = 3,          ///< LK mean absolute error above lk_max_error
  kForwardBackward = 4,  ///< forward–backward round trip further than forward_backward_max_px
  kBrief = 5,            ///< BRIEF re-check: Hamming distance above brief_max_hamming
};

/// Short lower-case name of a reason ("lk", "out_of_image", "gate", ...).
const char* to_string(LossReason reason);

/// One live track in one frame. Pixel coordinates are OpenCV's: (0, 0) is the centre of the
/// top-left pixel, x to the right, y down.
struct Track {
  std::uint64_t id = 0;          ///< unique per tracker, increasing with birth order, from 1
  float x_px = 0.0f;             ///< image column
  float y_px = 0.0f;             ///< image row
  std::uint32_t age_frames = 0;  ///< frames since birth (0 in the birth frame)
  TrackStatus status = TrackStatus::kNew;
};

/// A track that ended in this frame, at its last accepted position.
struct LostTrack {
  std::uint64_t id = 0;
  float x_px = 0.0f;  ///< position in the previous frame
  float y_px = 0.0f;
  std::uint32_t age_frames = 0;  ///< age it had reached in the previous frame
  LossReason reason = LossReason::kLk;
};

/// A track's BRIEF descriptor as the tracker holds it (its re-check reference), computed on this
/// frame: at the track's birth and at every re-check it passed (when the reference is refreshed).
/// What a back-end elsewhere needs to match the track (issue 16: the robot sends these, not the
/// image).
struct TrackDescriptor {
  std::uint64_t id = 0;
  BriefDescriptor descriptor{};
};

/// Tracks born and lost, by reason (per frame or accumulated).
struct TrackCounters {
  std::uint64_t born = 0;
  std::uint64_t lost_lk = 0;
  std::uint64_t out_of_image = 0;
  std::uint64_t lost_gate = 0;
  std::uint64_t lost_lk_error = 0;
  std::uint64_t lost_forward_backward = 0;
  std::uint64_t lost_brief = 0;

  /// Sum of every lost_* counter and out_of_image.
  std::uint64_t lost() const {
    return lost_lk + out_of_image + lost_gate + lost_lk_error + lost_forward_backward + lost_brief;
  }
  /// Adds another set of counters to this one.
  TrackCounters& operator+=(const TrackCounters& o);
  /// Increments the counter of one loss reason.
  void count(LossReason reason);
};

/// Wall-clock time spent in each stage of one process() call, ms (diagnostics only).
struct StageTimes {
  double convert_ms = 0.0;           ///< grey conversion and input checks
  double pyramid_ms = 0.0;           ///< buildOpticalFlowPyramid of the new frame
  double lk_ms = 0.0;                ///< calcOpticalFlowPyrLK, forward
  double forward_backward_ms = 0.0;  ///< calcOpticalFlowPyrLK, backward (when enabled)
  double brief_ms = 0.0;             ///< smoothing and descriptors (re-checks and births)
  double detect_ms = 0.0;            ///< mask, FAST, bucketing
  double total_ms = 0.0;             ///< the whole call
};

/// What process() returns for one frame.
struct TrackerFrame {
  Time stamp;                     ///< the stamp passed to process()
  std::uint64_t frame_index = 0;  ///< 0 for the first frame after construction or reset()
  int width_px = 0;
  int height_px = 0;
  std::vector<Track> tracks;    ///< live tracks: survivors in their previous order, then births
  std::vector<LostTrack> lost;  ///< tracks that ended in this frame
  /// Descriptors computed in this frame: births (in birth order), then re-checks passed, by
  /// track order. Empty when recheck_interval_frames is 0 (no descriptor is computed at all).
  std::vector<TrackDescriptor> descriptors;
  TrackCounters counters;  ///< this frame's births and losses
  bool detected = false;   ///< FAST detection ran in this frame
  StageTimes times;
};

/// Feature tracker of one camera. Not thread-safe: one caller at a time.
class FeatureTracker {
 public:
  /// Throws encircle::InvalidArgument (naming the field) if the options are invalid.
  explicit FeatureTracker(const TrackerOptions& options = {});

  /// Tracks into a new frame (CV_8UC1 grey, or CV_8UC3 BGR / CV_8UC4 BGRA, converted to grey).
  /// All frames must have the size of the first one (call reset() to change it).
  /// Throws encircle::InvalidArgument on an empty image, an unsupported type or a size change.
  TrackerFrame process(const cv::Mat& image, Time stamp);

  /// Forgets every track and the previous frame; ids keep increasing.
  void reset();

  /// Births and losses since construction.
  const TrackCounters& totals() const { return totals_; }
  const TrackerOptions& options() const { return options_; }
  /// Number of live tracks after the last process().
  std::size_t num_tracks() const { return tracks_.size(); }

 private:
  struct TrackState {
    std::uint64_t id = 0;
    cv::Point2f p;
    std::uint32_t age = 0;
    BriefDescriptor reference{};
  };

  void detect(const cv::Mat& gray);
  void ensure_brief_image(const cv::Mat& gray);

  TrackerOptions options_;
  BriefExtractor brief_;
  bool brief_image_ready_ = false;
  std::vector<TrackState> tracks_;
  std::vector<cv::Mat> prev_pyramid_;
  std::vector<cv::Mat> cur_pyramid_;
  cv::Size size_;
  std::uint64_t next_id_ = 1;
  std::uint64_t frame_index_ = 0;
  int unfilled_after_detection_ = 0;  // max_features - live right after the last detection
  int frames_since_detection_ = 0;
  TrackCounters totals_;
  // Scratch buffers reused across frames.
  cv::Mat gray_;
  cv::Mat mask_;
  std::vector<cv::Point2f> prev_pts_, next_pts_, back_pts_;
  std::vector<std::uint8_t> status_, back_status_;
  std::vector<float> err_, fb_error_;
};

}  // namespace encircle::feature_tracker
