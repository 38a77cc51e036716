#include "encircle/stereo_camera/stereo_camera.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "encircle/core/check.hpp"

namespace encircle::stereo_camera {
namespace {

using camera::CameraEvent;
using camera::CameraState;

double thread_cpu_ms() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// The fixed-point maps cv::remap runs fastest with (CV_16SC2 + CV_16UC1), from the pair's maps.
void fixed_point_maps(const geometry::RectificationMap& m, cv::Mat& map1, cv::Mat& map2) {
  const cv::Mat x(m.height_px, m.width_px, CV_32FC1, const_cast<float*>(m.x_px.data()));
  const cv::Mat y(m.height_px, m.width_px, CV_32FC1, const_cast<float*>(m.y_px.data()));
  cv::convertMaps(x, y, map1, map2, CV_16SC2);
}

void take_events(std::vector<CameraEvent>& out, std::vector<CameraEvent> in, const char* side) {
  for (auto& e : in) out.push_back({e.level, std::string(side) + ": " + e.message});
}

std::string state_problem(const char* side, CameraState s) {
  switch (s) {
    case CameraState::kLost:
      return std::string(side) + " camera lost (re-opening)";
    case CameraState::kEnded:
      return std::string(side) + " camera ended";
    case CameraState::kClosed:
      return std::string(side) + " camera closed";
    case CameraState::kStreaming:
      return {};
  }
  return {};
}

}  // namespace

void StereoCameraOptions::validate() const {
  OptionChecker c("stereo_camera");
  c.finite("stamp_tolerance_s", stamp_tolerance_s).ge("stamp_tolerance_s", stamp_tolerance_s, 0.0);
  c.in("jpeg_quality", jpeg_quality, 1, 100);
  c.ge("max_queue", max_queue, std::size_t{1});
  c.throw_if_any();
  left.validate();
  right.validate();
}

StereoCamera::StereoCamera(StereoCameraOptions options, geometry::StereoPair pair,
                           camera::ClockFn clock, std::unique_ptr<camera::FrameSource> left_source,
                           std::unique_ptr<camera::FrameSource> right_source)
    : o_(std::move(options)),
      pair_(std::move(pair)),
      left_encoder_(o_.jpeg_quality),
      right_encoder_(o_.jpeg_quality) {
  o_.validate();
  pair_.validate("stereo_camera.calibration");
  for (camera::CameraOptions* c : {&o_.left, &o_.right}) {
    const geometry::CameraModel& m = c == &o_.left ? pair_.left : pair_.right;
    c->expected_width_px = m.width_px;  // frames of another size are rejected and counted
    c->expected_height_px = m.height_px;
    c->encode_jpeg = false;  // encoded here, after rectification
  }
  if (o_.rectify) {
    fixed_point_maps(pair_.rectification_map(geometry::StereoSide::kLeft), map_left_1_,
                     map_left_2_);
    fixed_point_maps(pair_.rectification_map(geometry::StereoSide::kRight), map_right_1_,
                     map_right_2_);
  }
  left_ = left_source ? std::make_unique<camera::Camera>(o_.left, std::move(left_source), clock)
                      : std::make_unique<camera::Camera>(o_.left, clock);
  right_ = right_source ? std::make_unique<camera::Camera>(o_.right, std::move(right_source), clock)
                        : std::make_unique<camera::Camera>(o_.right, clock);
}

StereoCamera::~StereoCamera() {
  close();
}

std::vector<CameraEvent> StereoCamera::open() {
  std::vector<CameraEvent> events;
  try {
    take_events(events, left_->open(), "left");
  } catch (const camera::SourceError& e) {
    throw camera::SourceError(std::string("left: ") + e.what());
  } catch (const camera::CameraError& e) {
    throw camera::CameraError(std::string("left: ") + e.what());
  }
  try {
    take_events(events, right_->open(), "right");
  } catch (const camera::SourceError& e) {
    left_->close();
    throw camera::SourceError(std::string("right: ") + e.what());
  } catch (const camera::CameraError& e) {
    left_->close();
    throw camera::CameraError(std::string("right: ") + e.what());
  }
  left_queue_.clear();
  right_queue_.clear();
  return events;
}

void StereoCamera::close() {
  if (left_) left_->close();
  if (right_) right_->close();
}

Duration StereoCamera::frame_period() const {
  return std::max(left_->frame_period(), right_->frame_period());
}

std::string StereoCamera::describe() const {
  return "stereo pair (left " + left_->describe() + ", right " + right_->describe() + ")";
}

void StereoCamera::enqueue(std::vector<Queued>& q, Time stamp, cv::Mat image,
                           std::uint64_t& overflow) {
  // Stamps only increase per camera; keep the order anyway (a device's driver stamps may not).
  auto it = std::upper_bound(q.begin(), q.end(), stamp,
                             [](Time t, const Queued& e) { return t < e.stamp; });
  q.insert(it, Queued{stamp, std::move(image)});
  while (q.size() > o_.max_queue) {
    q.erase(q.begin());
    ++overflow;
  }
}

StereoPollResult StereoCamera::poll(Time now) {
  StereoPollResult res;
  camera::PollResult l = left_->poll(now);
  camera::PollResult r = right_->poll(now);
  take_events(res.events, std::move(l.events), "left");
  take_events(res.events, std::move(r.events), "right");
  res.left_state = l.state;
  res.right_state = r.state;
  // The frame's image is the camera's buffer (reused by its next poll): keep a copy.
  if (l.frame) enqueue(left_queue_, l.frame->stamp, l.frame->image.clone(), stats_.unpaired_left);
  if (r.frame) enqueue(right_queue_, r.frame->stamp, r.frame->image.clone(), stats_.unpaired_right);

  const Duration tolerance = seconds_to_duration(o_.stamp_tolerance_s);
  std::optional<std::pair<Queued, Queued>> newest;
  while (!left_queue_.empty() && !right_queue_.empty()) {
    Queued& a = left_queue_.front();
    Queued& b = right_queue_.front();
    const Duration dt = b.stamp - a.stamp;
    if (std::abs(dt.count()) <= tolerance.count()) {
      if (newest) ++stats_.superseded;
      newest.emplace(std::move(a), std::move(b));
      left_queue_.erase(left_queue_.begin());
      right_queue_.erase(right_queue_.begin());
    } else if (dt.count() > 0) {
      // The left frame is older than every right frame to come by more than the tolerance.
      left_queue_.erase(left_queue_.begin());
      ++stats_.unpaired_left;
    } else {
      right_queue_.erase(right_queue_.begin());
      ++stats_.unpaired_right;
    }
  }
  std::string degraded = state_problem("left", l.state);
  if (auto p = state_problem("right", r.state); !p.empty())
    degraded += (degraded.empty() ? "" : "; ") + p;
  res.degraded = std::move(degraded);
  if (!newest) return res;

  const double t0 = thread_cpu_ms();
  auto& [lf, rf] = *newest;
  if (o_.rectify) {
    cv::remap(lf.image, left_out_, map_left_1_, map_left_2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::remap(rf.image, right_out_, map_right_1_, map_right_2_, cv::INTER_LINEAR,
              cv::BORDER_CONSTANT);
  } else {
    left_out_ = lf.image;
    right_out_ = rf.image;
  }
  const auto& lj = left_encoder_.encode(left_out_);
  const auto& rj = right_encoder_.encode(right_out_);
  stats_.last_rectify_ms = thread_cpu_ms() - t0;
  StereoFrame f;
  f.stamp = lf.stamp;
  f.sequence = sequence_++;
  f.skew_s = to_seconds(rf.stamp - lf.stamp);
  f.left = left_out_;
  f.right = right_out_;
  f.left_jpeg = std::span<const std::uint8_t>(lj.data(), lj.size());
  f.right_jpeg = std::span<const std::uint8_t>(rj.data(), rj.size());
  ++stats_.pairs;
  stats_.last_skew_s = f.skew_s;
  res.frame = std::move(f);
  return res;
}

}  // namespace encircle::stereo_camera
