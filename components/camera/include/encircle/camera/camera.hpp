#pragma once
/// @file
/// The camera core (seed 000 §III-A.1: robots "send compressed images back with timestamps";
/// NTP-synchronised clocks; message_filters pairs them by stamp): a frame source, capture
/// stamps, pacing at the configured rate, JPEG encoding, dropped-frame counting, and recovery
/// from a lost source. No DDS: the component binding (camera_component.cpp) calls poll() on a
/// timer and publishes what it returns.
///
/// Timestamps (the `stamp` of every frame, on the caller's system clock):
///  - device: the clock read when the grab returned (or, with use_driver_timestamp, the V4L2
///    buffer time converted to the clock), plus clock_offset_s;
///  - video file / image folder: start + k / fps for schedule slot k, where start is
///    start_time_s if given, else the clock at the first frame plus clock_offset_s. Stamps keep
///    increasing through loops and outages.
///
/// Threading: a device is grabbed on an internal thread (grab() blocks up to a frame period);
/// poll() takes the newest frame. Files and folders are read inside poll(). All public methods
/// are called from one thread.
#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "encircle/camera/jpeg.hpp"
#include "encircle/camera/source.hpp"
#include "encircle/core/time.hpp"

namespace encircle::camera {

/// A configuration that cannot work (e.g. the source's frame size differs from the calibration);
/// not recoverable by retrying.
class CameraError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CameraOptions {
  SourceOptions source;
  int jpeg_quality = 75;  ///< 1..100 (cv::IMWRITE_JPEG_QUALITY); 75: see docs/camera.md
  double clock_offset_s =
      0.0;  ///< s, added to every stamp read from the clock (NTP correction, capture latency)
  double start_time_s =
      0.0;  ///< s on the system clock: stamp of the first file/folder frame (0 = the clock then)
  bool loop = true;                 ///< files/folders: at the end start again (else: state kEnded)
  double reconnect_period_s = 1.0;  ///< s between attempts to re-open a lost source
  bool fail_if_unavailable =
      true;  ///< open(): throw if the source cannot be opened (else: retry as if lost)
  bool use_driver_timestamp =
      false;  ///< device: stamp = V4L2 buffer time (CLOCK_MONOTONIC) mapped to the clock
  double max_driver_stamp_age_s =
      0.5;  ///< s: older (or future) buffer times are rejected, the grab time is used
  int expected_width_px =
      0;  ///< frames of another size are rejected (0 = any); set from the calibration
  int expected_height_px = 0;
  bool encode_jpeg = true;  ///< false: frames carry the BGR image only (CapturedFrame::jpeg
                            ///< empty), for callers that transform it before encoding

  /// Throws InvalidArgument naming every broken rule ("camera.jpeg_quality = 0: must be in [1,
  /// 100]").
  void validate() const;
};

enum class CameraState {
  kClosed,     ///< before open() / after close()
  kStreaming,  ///< the source delivers frames
  kLost,       ///< the source is gone; re-opened every reconnect_period_s
  kEnded,      ///< end of a file or folder with loop = false
};

const char* to_string(CameraState s);

/// Counters since construction. dropped() is every frame that should have been delivered and was
/// not.
struct CameraStats {
  std::uint64_t frames = 0;  ///< frames returned by poll()
  std::uint64_t dropped_late =
      0;  ///< files/folders: slots skipped because poll() came late;
          ///< device: frames replaced by a newer one before poll() took them
  std::uint64_t dropped_gap = 0;  ///< device: frames missing between grabs (interval > 1.5 periods)
  std::uint64_t dropped_while_lost = 0;  ///< frame periods spent without a source (outages)
  std::uint64_t grab_failures = 0;       ///< grabs or decodes that failed
  std::uint64_t rejected = 0;            ///< frames of the wrong size
  std::uint64_t decimated = 0;  ///< device frames skipped to keep to the requested rate (not drops)
  std::uint64_t source_losses = 0;  ///< times the source was lost (counting a failed first open)
  std::uint64_t open_failures = 0;  ///< failed (re-)open attempts
  std::uint64_t reopens = 0;        ///< recoveries after a loss
  std::uint64_t loops = 0;          ///< files/folders: restarts from the first frame
  std::uint64_t dropped() const {
    return dropped_late + dropped_gap + dropped_while_lost + grab_failures + rejected;
  }
};

/// Something worth a log line, produced by poll() or open().
struct CameraEvent {
  enum class Level { kDebug, kInfo, kWarn, kError };
  Level level = Level::kInfo;
  std::string message;  ///< names the source and what happened
};

/// One delivered frame.
struct CapturedFrame {
  Time stamp;                  ///< capture time (see the file comment)
  std::uint64_t sequence = 0;  ///< 0, 1, 2, ... over the camera's life
  std::uint64_t source_index =
      0;          ///< files/folders: frame index in the file/folder; device: frames grabbed
  cv::Mat image;  ///< BGR8
  std::span<const std::uint8_t> jpeg;  ///< encoded image; valid until the next poll() (empty
                                       ///< with encode_jpeg = false)
};

struct PollResult {
  std::optional<CapturedFrame> frame;  ///< a new frame, if one was due / grabbed
  CameraState state = CameraState::kClosed;
  std::vector<CameraEvent> events;  ///< losses, recoveries, end of file, notes (in order)
};

/// Clock the device thread stamps with (the system clock of the caller).
using ClockFn = std::function<Time()>;

class Camera {
 public:
  /// Throws InvalidArgument on invalid options. `clock` stamps device frames (default: wall clock).
  explicit Camera(CameraOptions options, ClockFn clock = {});
  /// A camera over a given source (tests, custom sources); options.source.kind still selects
  /// device behaviour (grab thread) or file/folder behaviour (paced in poll()).
  Camera(CameraOptions options, std::unique_ptr<FrameSource> source, ClockFn clock = {});
  ~Camera();
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  /// Opens the source. Throws SourceError (with fail_if_unavailable) when it cannot be opened,
  /// and CameraError when its frame size differs from expected_width/height_px. Without
  /// fail_if_unavailable a missing source counts as lost and is retried; the events say why.
  std::vector<CameraEvent> open();
  /// Returns the next frame if one is due at `now` (files/folders) or was grabbed (device);
  /// retries a lost source when its reconnect time has come. Never throws for source problems:
  /// they are counted and reported as events.
  PollResult poll(Time now);
  /// Stops the device thread and closes the source (kClosed).
  void close();

  CameraState state() const;
  CameraStats stats() const;
  /// The frame period in use (from fps, or the source's own rate once open); 0 when unknown.
  Duration frame_period() const;
  /// The source's frame size once known (0x0 before).
  cv::Size frame_size() const;
  std::string describe() const;
  const CameraOptions& options() const { return options_; }

 private:
  struct Impl;
  CameraOptions options_;
  std::unique_ptr<Impl> impl_;
};

/// Maps a V4L2 buffer timestamp (CLOCK_MONOTONIC, ms) to the system clock, given both clocks
/// read at the same instant: stamp = clock_now − (monotonic_now − buffer). nullopt when the
/// buffer time is in the future or older than max_age (a driver with another clock base).
std::optional<Time> driver_stamp_to_clock(double buffer_monotonic_ms, Time monotonic_now,
                                          Time clock_now, Duration max_age);

/// Frames missing between two grabs `interval` apart at nominal `period`: 0 up to 1.5 periods,
/// else round(interval / period) − 1.
std::uint64_t missing_frames(Duration interval, Duration period);

}  // namespace encircle::camera
