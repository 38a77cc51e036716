#pragma once
/// @file
/// Frame sources through OpenCV: a V4L2 device (cv::VideoCapture with CAP_V4L2, by index or
/// /dev/videoN path, with a requested size, rate and pixel format), a video file, or a folder of
/// images in natural order. A source only opens, grabs and decodes; pacing, timestamps, drop
/// counting and recovery live in Camera (camera.hpp).
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace encircle::camera {

/// A source that cannot be opened or was lost (device unplugged, folder gone); what() names the
/// source and the reason. Recoverable: Camera retries.
class SourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class SourceKind {
  kDevice,       ///< V4L2 camera
  kVideoFile,    ///< any container/codec OpenCV's video backends read
  kImageFolder,  ///< image files (png, jpg, jpeg, bmp, tif, tiff, pgm, ppm, pnm, webp) in natural
                 ///< order
};

/// "device", "video", "folder".
const char* to_string(SourceKind kind);
/// Inverse of to_string(); throws InvalidArgument naming the accepted values.
SourceKind parse_source_kind(const std::string& s);

struct SourceOptions {
  SourceKind kind = SourceKind::kDevice;
  std::string device =
      "0";             ///< V4L2 device: an index ("0" = /dev/video0) or a path ("/dev/video2")
  std::string path;    ///< video file or image folder
  double fps = 30.0;   ///< Hz. device: requested rate (0 = driver default); video: playback rate
                       ///< (0 = the file's own rate); folder: playback rate (> 0)
  int width_px = 0;    ///< device: requested width (0 = driver default)
  int height_px = 0;   ///< device: requested height (0 = driver default)
  std::string fourcc;  ///< device: pixel format, e.g. "MJPG" or "YUYV" (empty = driver default)

  /// Throws InvalidArgument naming every broken rule ("camera.source.fps = -1: must be in [0,
  /// 1000]").
  void validate() const;
};

/// What a grab or retrieve did.
enum class GrabStatus {
  kOk,
  kEnd,     ///< end of a file or folder
  kFailed,  ///< no frame: see GrabResult::error
};

struct GrabResult {
  GrabStatus status = GrabStatus::kOk;
  std::string error;         ///< why it failed, naming the source (and file)
  bool source_lost = false;  ///< the source as a whole is gone (unplugged device, deleted folder)
};

/// One source of frames. Not thread-safe; Camera drives it from one thread.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Opens (or re-opens, from the first frame) the source; throws SourceError naming the
  /// source and why (does not exist, not readable, not a capture device, no images, ...).
  virtual void open() = 0;
  virtual void close() = 0;
  virtual bool is_open() const = 0;
  /// Advances to the next frame without decoding it (a device blocks until the driver has one).
  virtual GrabResult grab() = 0;
  /// Decodes the grabbed frame into `image` (BGR8).
  virtual GrabResult retrieve(cv::Mat& image) = 0;
  /// Files and folders: back to the first frame (true); devices: false.
  virtual bool rewind() = 0;
  /// The rate the source reports (video file: its frame rate; device: the negotiated rate); 0 if
  /// unknown.
  virtual double native_fps() const = 0;
  /// The frame size known after open() (device: negotiated; video: the stream's; folder: first
  /// image); 0x0 if unknown.
  virtual cv::Size frame_size() const = 0;
  /// Device: the V4L2 buffer timestamp of the last grab (CLOCK_MONOTONIC, ms); < 0 if none.
  virtual double driver_timestamp_ms() const { return -1.0; }
  /// "V4L2 device /dev/video0", "video file 'a.avi'", "image folder 'dir'".
  virtual std::string describe() const = 0;
  /// Notes from the last open() (e.g. "requested 640x480, device delivers 1280x720").
  virtual std::vector<std::string> open_notes() const { return {}; }
};

/// The source for these options (not opened). Throws InvalidArgument on invalid options.
std::unique_ptr<FrameSource> make_source(const SourceOptions& options);

/// "/dev/video<N>" for an index, the path itself otherwise; throws InvalidArgument when empty.
std::string device_path(const std::string& device);

}  // namespace encircle::camera
