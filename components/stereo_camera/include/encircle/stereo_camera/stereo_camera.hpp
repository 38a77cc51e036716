#pragma once
/// @file
/// The real stereo rig (issue 11, seed 001 §7-9): two cameras — each a V4L2 device, video file
/// or image folder, the camera core's sources (components/camera) — paired into one stereo
/// stream by capture stamp, rectified with the pair's calibration (geometry::StereoPair's
/// cv::initUndistortRectifyMap maps) and JPEG-encoded. No DDS: the component binding
/// (stereo_camera_component.cpp) polls it on a timer and publishes what it returns.
///
/// Pairing. Each side's frames queue in stamp order. The two oldest frames pair when their
/// stamps differ by at most stamp_tolerance_s; otherwise the older one can pair with nothing any
/// more (every later frame of the other side is later still) and is dropped and counted
/// (unpaired_left / unpaired_right). A side whose partner is gone keeps at most max_queue frames
/// (the oldest dropped and counted). A pair's one stamp is its left frame's (the rig frame is
/// the rectified left camera's); both images are published with it.
///
/// A lost side (unplugged device, deleted folder) is re-opened by its Camera every
/// reconnect_period_s; meanwhile poll() reports it (the component shows DEGRADED) and no pairs
/// come out.
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "encircle/camera/camera.hpp"
#include "encircle/camera/jpeg.hpp"
#include "encircle/geometry/stereo_pair.hpp"

namespace encircle::stereo_camera {

struct StereoCameraOptions {
  camera::CameraOptions left;        ///< the left camera (expected size: set from the calibration)
  camera::CameraOptions right;       ///< the right camera
  double stamp_tolerance_s = 0.010;  ///< s: frames further apart than this do not pair
  bool rectify = true;        ///< false: the inputs are already the rectified pair (passed through)
  int jpeg_quality = 75;      ///< of the published images
  std::size_t max_queue = 8;  ///< frames kept per side while waiting for the other side

  /// Throws InvalidArgument naming every broken rule ("stereo_camera.stamp_tolerance_s = -1:
  /// must be >= 0"), then the two cameras' rules.
  void validate() const;
};

/// Counters since construction (the two cameras' own in camera::CameraStats).
struct StereoStats {
  std::uint64_t pairs = 0;           ///< pairs returned by poll()
  std::uint64_t unpaired_left = 0;   ///< left frames without a right one within tolerance
  std::uint64_t unpaired_right = 0;  ///< right frames without a left one within tolerance
  std::uint64_t superseded = 0;      ///< complete pairs replaced by a newer one in the same poll
  double last_skew_s = 0.0;          ///< right stamp − left stamp of the last pair
  double last_rectify_ms = 0.0;      ///< rectification + JPEG of the last pair (thread CPU)
};

/// One rectified pair.
struct StereoFrame {
  Time stamp;                  ///< the left frame's capture stamp (both images carry it)
  std::uint64_t sequence = 0;  ///< 0, 1, 2, ...
  double skew_s = 0.0;         ///< right capture stamp − left capture stamp
  cv::Mat left, right;         ///< rectified BGR8
  std::span<const std::uint8_t> left_jpeg;   ///< valid until the next poll()
  std::span<const std::uint8_t> right_jpeg;  ///< valid until the next poll()
};

struct StereoPollResult {
  std::optional<StereoFrame> frame;
  camera::CameraState left_state = camera::CameraState::kClosed;
  camera::CameraState right_state = camera::CameraState::kClosed;
  /// Both cameras' events, their messages prefixed "left: " / "right: ", then the pairing's.
  std::vector<camera::CameraEvent> events;
  /// "" when both sides stream; else which side is lost or ended and why.
  std::string degraded;
};

class StereoCamera {
 public:
  /// Throws InvalidArgument on invalid options or an invalid pair (StereoPair::validate), and
  /// when the calibration's image size is not what the options expect. The cameras' expected
  /// sizes are set from the calibration. `left_source` / `right_source` replace the sources the
  /// options name (tests).
  StereoCamera(StereoCameraOptions options, geometry::StereoPair pair, camera::ClockFn clock = {},
               std::unique_ptr<camera::FrameSource> left_source = nullptr,
               std::unique_ptr<camera::FrameSource> right_source = nullptr);
  ~StereoCamera();
  StereoCamera(const StereoCamera&) = delete;
  StereoCamera& operator=(const StereoCamera&) = delete;

  /// Opens both cameras (camera::Camera::open: throws SourceError / CameraError with
  /// fail_if_unavailable, naming the side).
  std::vector<camera::CameraEvent> open();
  /// Polls both cameras at `now`, pairs, rectifies and encodes the newest complete pair.
  StereoPollResult poll(Time now);
  void close();

  StereoStats stats() const { return stats_; }
  camera::CameraStats left_stats() const { return left_->stats(); }
  camera::CameraStats right_stats() const { return right_->stats(); }
  camera::CameraState left_state() const { return left_->state(); }
  camera::CameraState right_state() const { return right_->state(); }
  /// The slower camera's frame period (0 when unknown).
  Duration frame_period() const;
  const geometry::StereoPair& pair() const { return pair_; }
  /// The camera models of the published images (rectified: K = P's 3x3, R = I, no distortion;
  /// P with the right's Tx = −f·b).
  geometry::CameraModel published_model(geometry::StereoSide side) const {
    return pair_.rectified_model(side);
  }
  std::string describe() const;

 private:
  struct Queued {
    Time stamp;
    cv::Mat image;
  };
  void enqueue(std::vector<Queued>& q, Time stamp, cv::Mat image, std::uint64_t& overflow);

  StereoCameraOptions o_;
  geometry::StereoPair pair_;
  std::unique_ptr<camera::Camera> left_, right_;
  cv::Mat map_left_1_, map_left_2_, map_right_1_, map_right_2_;  // cv::convertMaps (CV_16SC2)
  camera::JpegEncoder left_encoder_, right_encoder_;
  std::vector<Queued> left_queue_, right_queue_;
  cv::Mat left_out_, right_out_;
  StereoStats stats_;
  std::uint64_t sequence_ = 0;
};

}  // namespace encircle::stereo_camera
