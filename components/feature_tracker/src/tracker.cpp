#include "encircle/feature_tracker/tracker.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "encircle/core/check.hpp"
#include "encircle/feature_tracker/detection.hpp"

namespace encircle::feature_tracker {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

const char* to_string(LossReason reason) {
  switch (reason) {
    case LossReason::kLk:
      return "lk";
    case LossReason::kOutOfImage:
      return "out_of_image";
    case LossReason::kGate:
      return "gate";
    case LossReason::kLkError:
      return "lk_error";
    case LossReason::kForwardBackward:
      return "forward_backward";
    case LossReason::kBrief:
      return "brief";
  }
  return "unknown";
}

TrackCounters& TrackCounters::operator+=(const TrackCounters& o) {
  born += o.born;
  lost_lk += o.lost_lk;
  out_of_image += o.out_of_image;
  lost_gate += o.lost_gate;
  lost_lk_error += o.lost_lk_error;
  lost_forward_backward += o.lost_forward_backward;
  lost_brief += o.lost_brief;
  return *this;
}

void TrackCounters::count(LossReason reason) {
  switch (reason) {
    case LossReason::kLk:
      ++lost_lk;
      break;
    case LossReason::kOutOfImage:
      ++out_of_image;
      break;
    case LossReason::kGate:
      ++lost_gate;
      break;
    case LossReason::kLkError:
      ++lost_lk_error;
      break;
    case LossReason::kForwardBackward:
      ++lost_forward_backward;
      break;
    case LossReason::kBrief:
      ++lost_brief;
      break;
  }
}

FeatureTracker::FeatureTracker(const TrackerOptions& options)
    : options_((options.validate(), options)), brief_(options.brief) {}

void FeatureTracker::reset() {
  tracks_.clear();
  prev_pyramid_.clear();
  cur_pyramid_.clear();
  size_ = cv::Size();
  frame_index_ = 0;
  unfilled_after_detection_ = 0;
  frames_since_detection_ = 0;
}

void FeatureTracker::ensure_brief_image(const cv::Mat& gray) {
  if (!brief_image_ready_) {
    brief_.set_image(gray);
    brief_image_ready_ = true;
  }
}

TrackerFrame FeatureTracker::process(const cv::Mat& image, Time stamp) {
  const auto t_start = Clock::now();
  if (image.empty()) {
    throw InvalidArgument("feature_tracker.process: empty image at frame " +
                          std::to_string(frame_index_));
  }
  if (image.depth() != CV_8U ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    throw InvalidArgument("feature_tracker.process: image type " + cv::typeToString(image.type()) +
                          " at frame " + std::to_string(frame_index_) +
                          ": must be CV_8UC1, CV_8UC3 (BGR) or CV_8UC4 (BGRA)");
  }
  if (!size_.empty() && image.size() != size_) {
    throw InvalidArgument("feature_tracker.process: image size " + std::to_string(image.cols) +
                          "x" + std::to_string(image.rows) + " at frame " +
                          std::to_string(frame_index_) + " differs from the first frame's " +
                          std::to_string(size_.width) + "x" + std::to_string(size_.height) +
                          " (call reset() first)");
  }
  if (image.channels() == 1) {
    gray_ = image;
  } else {
    cv::cvtColor(image, gray_, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  }
  const bool first = size_.empty();
  size_ = image.size();

  TrackerFrame out;
  out.stamp = stamp;
  out.frame_index = frame_index_;
  out.width_px = size_.width;
  out.height_px = size_.height;
  out.times.convert_ms = ms_since(t_start);
  brief_image_ready_ = false;

  // One pyramid per frame, with derivatives, kept as the next frame's previous pyramid.
  // Copied (tryReuseInputImage = false): the caller may reuse its image buffer.
  auto t = Clock::now();
  const cv::Size win(options_.lk_window_px, options_.lk_window_px);
  cv::buildOpticalFlowPyramid(gray_, cur_pyramid_, win, options_.lk_max_level, true,
                              cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, false);
  out.times.pyramid_ms = ms_since(t);

  std::vector<TrackDescriptor> rechecked;  // re-checks passed in this frame (reported after births)
  if (!first && !tracks_.empty()) {
    const std::size_t n = tracks_.size();
    prev_pts_.resize(n);
    for (std::size_t i = 0; i < n; ++i) prev_pts_[i] = tracks_[i].p;
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                    options_.lk_max_iterations, options_.lk_epsilon_px);
    t = Clock::now();
    // The L1 error costs one more window pass per point: only ask for it when it is checked.
    const bool want_error = options_.lk_max_error > 0.0;
    if (want_error) {
      cv::calcOpticalFlowPyrLK(prev_pyramid_, cur_pyramid_, prev_pts_, next_pts_, status_, err_,
                               win, options_.lk_max_level, criteria, 0, options_.lk_min_eigenvalue);
    } else {
      cv::calcOpticalFlowPyrLK(prev_pyramid_, cur_pyramid_, prev_pts_, next_pts_, status_,
                               cv::noArray(), win, options_.lk_max_level, criteria, 0,
                               options_.lk_min_eigenvalue);
    }
    out.times.lk_ms = ms_since(t);

    if (options_.forward_backward_check) {
      // Back from the new frame's pyramid to the previous one, only for LK survivors.
      std::vector<std::size_t> idx;
      back_pts_.clear();
      std::vector<cv::Point2f> start;
      for (std::size_t i = 0; i < n; ++i) {
        if (status_[i]) {
          idx.push_back(i);
          start.push_back(next_pts_[i]);
        }
      }
      t = Clock::now();
      if (!start.empty()) {
        cv::calcOpticalFlowPyrLK(cur_pyramid_, prev_pyramid_, start, back_pts_, back_status_,
                                 cv::noArray(), win, options_.lk_max_level, criteria, 0,
                                 options_.lk_min_eigenvalue);
      }
      out.times.forward_backward_ms = ms_since(t);
      // Round-trip error per track, px (+inf where the backward pass failed).
      fb_error_.assign(n, std::numeric_limits<float>::infinity());
      for (std::size_t k = 0; k < idx.size(); ++k) {
        const cv::Point2f d = back_pts_[k] - prev_pts_[idx[k]];
        if (back_status_[k]) fb_error_[idx[k]] = std::sqrt(d.dot(d));
      }
    }

    const float w_max = static_cast<float>(size_.width - 1),
                h_max = static_cast<float>(size_.height - 1);
    const double gate2 = options_.max_displacement_px * options_.max_displacement_px;
    const bool recheck = options_.recheck_interval_frames > 0;
    double brief_ms = 0.0;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
      TrackState& tr = tracks_[i];
      const cv::Point2f q = next_pts_[i];
      const cv::Point2f d = q - tr.p;
      bool lost = true;
      LossReason reason = LossReason::kLk;
      if (!status_[i] || !std::isfinite(q.x) || !std::isfinite(q.y)) {
        reason = LossReason::kLk;
      } else if (q.x < 0.0f || q.y < 0.0f || q.x > w_max || q.y > h_max) {
        reason = LossReason::kOutOfImage;
      } else if (static_cast<double>(d.dot(d)) > gate2) {
        reason = LossReason::kGate;
      } else if (options_.lk_max_error > 0.0 && err_[i] > options_.lk_max_error) {
        reason = LossReason::kLkError;
      } else if (options_.forward_backward_check &&
                 !(fb_error_[i] <= options_.forward_backward_max_px)) {
        reason = LossReason::kForwardBackward;
      } else {
        lost = false;
        // Every N frames of a track's life, phase-shifted by its id so that tracks born
        // together (e.g. all of the first frame) are not all checked in the same frame.
        const std::uint64_t interval = static_cast<std::uint64_t>(options_.recheck_interval_frames);
        if (recheck && (tr.age + 1 + tr.id % interval) % interval == 0) {
          // seed 000 §III-A.2: compare the descriptor now with the stored one.
          const auto tb = Clock::now();
          ensure_brief_image(gray_);
          const BriefDescriptor now = brief_.compute(q);
          if (hamming_distance(now, tr.reference) > options_.brief_max_hamming) {
            lost = true;
            reason = LossReason::kBrief;
          } else if (options_.brief_refresh_on_pass) {
            tr.reference = now;
            rechecked.push_back(TrackDescriptor{tr.id, now});
          }
          brief_ms += ms_since(tb);
        }
      }
      if (lost) {
        out.lost.push_back(LostTrack{tr.id, tr.p.x, tr.p.y, tr.age, reason});
        out.counters.count(reason);
        continue;
      }
      tr.p = q;
      ++tr.age;
      if (kept != i) tracks_[kept] = tr;
      ++kept;
    }
    tracks_.resize(kept);
    out.times.brief_ms = brief_ms;
  } else if (first) {
    tracks_.clear();
  }

  const std::size_t survivors = tracks_.size();
  const int deficit = options_.max_features - static_cast<int>(survivors);
  // Tracks lost since the last detection = the deficit beyond what that detection left unfilled
  // (e.g. a scene without enough corners: FAST is not rerun every frame for nothing).
  const int lost_since = deficit - unfilled_after_detection_;
  ++frames_since_detection_;
  const bool due = first || survivors == 0 || lost_since >= options_.detect_min_lost ||
                   (options_.detect_max_interval_frames > 0 &&
                    frames_since_detection_ >= options_.detect_max_interval_frames);
  if (deficit > 0 && due) {
    t = Clock::now();
    detect(gray_);
    out.detected = true;
    frames_since_detection_ = 0;
    unfilled_after_detection_ = options_.max_features - static_cast<int>(tracks_.size());
    out.times.detect_ms = ms_since(t);
    if (options_.recheck_interval_frames > 0 && tracks_.size() > survivors) {
      const auto tb = Clock::now();
      ensure_brief_image(gray_);
      for (std::size_t i = survivors; i < tracks_.size(); ++i) {
        tracks_[i].reference = brief_.compute(tracks_[i].p);
        out.descriptors.push_back(TrackDescriptor{tracks_[i].id, tracks_[i].reference});
      }
      out.times.brief_ms += ms_since(tb);
    }
  }
  out.descriptors.insert(out.descriptors.end(), rechecked.begin(), rechecked.end());
  out.counters.born = tracks_.size() - survivors;
  totals_ += out.counters;

  out.tracks.reserve(tracks_.size());
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    const auto& tr = tracks_[i];
    out.tracks.push_back(Track{tr.id, tr.p.x, tr.p.y, tr.age,
                               i < survivors ? TrackStatus::kTracked : TrackStatus::kNew});
  }

  std::swap(prev_pyramid_, cur_pyramid_);
  if (image.channels() == 1) gray_.release();  // never keep a reference to the caller's image
  ++frame_index_;
  out.times.total_ms = ms_since(t_start);
  return out;
}

void FeatureTracker::detect(const cv::Mat& gray) {
  const int b = options_.detection_border_px;
  const cv::Rect region(b, b, size_.width - 2 * b, size_.height - 2 * b);
  if (region.width <= 0 || region.height <= 0) return;
  std::vector<cv::KeyPoint> candidates;
  detect_fast(gray, region, options_.fast_threshold, options_.fast_nonmax_suppression, candidates);
  SelectionParams params;
  params.grid = BucketGrid{options_.bucket_cols, options_.bucket_rows, size_};
  params.max_per_cell = options_.effective_max_per_cell();
  params.border_px = b;
  params.min_distance_px = options_.min_distance_px;
  prev_pts_.resize(tracks_.size());
  for (std::size_t i = 0; i < tracks_.size(); ++i) prev_pts_[i] = tracks_[i].p;
  const int wanted = options_.max_features - static_cast<int>(tracks_.size());
  const auto fresh = select_corners(candidates, prev_pts_, params, wanted, mask_);
  for (const auto& p : fresh) {
    TrackState s;
    s.id = next_id_++;
    s.p = p;
    s.age = 0;
    tracks_.push_back(s);
  }
}

}  // namespace encircle::feature_tracker
