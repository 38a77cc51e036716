// The three frame sources: V4L2 device, video file, image folder.
#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <system_error>

#include "encircle/camera/source.hpp"
#include "encircle/core/check.hpp"
#include "encircle/io/image_folder.hpp"

namespace encircle::camera {
namespace fs = std::filesystem;

namespace {

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

bool all_digits(const std::string& s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

// Why a path cannot be used as a readable file or folder, "" when it can.
std::string access_problem(const std::string& path, bool want_dir) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return "does not exist";
  if (want_dir && !fs::is_directory(st)) return "is not a folder";
  if (!want_dir && fs::is_directory(st)) return "is a folder, not a file";
  const auto perms = st.permissions();
  if ((perms & (fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read)) ==
      fs::perms::none) {
    return "is not readable (permissions)";
  }
  return {};
}

// ---------------------------------------------------------------------------------- folder
class ImageFolderSource final : public FrameSource {
 public:
  explicit ImageFolderSource(std::string folder) : folder_(std::move(folder)) {}

  void open() override {
    close();
    try {
      files_ = io::list_image_files(folder_);
    } catch (const io::FileError& e) {
      throw SourceError(e.what());
    }
    const cv::Mat first = cv::imread(files_.front(), cv::IMREAD_COLOR);
    if (first.empty())
      throw SourceError(describe() + ": cannot decode its first image '" + files_.front() + "'");
    size_ = first.size();
    open_ = true;
  }
  void close() override {
    open_ = false;
    next_ = 0;
    current_ = -1;
  }
  bool is_open() const override { return open_; }
  GrabResult grab() override {
    if (!open_) return {GrabStatus::kFailed, describe() + ": not open", false};
    if (next_ >= files_.size()) return {GrabStatus::kEnd, {}, false};
    current_ = static_cast<std::ptrdiff_t>(next_++);
    return {};
  }
  GrabResult retrieve(cv::Mat& image) override {
    if (!open_ || current_ < 0)
      return {GrabStatus::kFailed, describe() + ": no grabbed frame", false};
    const std::string& f = files_[static_cast<std::size_t>(current_)];
    image = cv::imread(f, cv::IMREAD_COLOR);
    if (!image.empty()) return {};
    std::error_code ec;
    const bool folder_gone = !fs::is_directory(folder_, ec);
    const std::string why = folder_gone
                                ? "the folder is gone"
                                : (fs::exists(f, ec) ? "cannot decode it" : "it was removed");
    return {GrabStatus::kFailed, describe() + ": cannot read image '" + f + "': " + why,
            folder_gone};
  }
  bool rewind() override {
    next_ = 0;
    current_ = -1;
    return true;
  }
  double native_fps() const override { return 0.0; }
  cv::Size frame_size() const override { return size_; }
  std::string describe() const override {
    return "image folder '" + folder_ + "'" +
           (open_ ? " (" + std::to_string(files_.size()) + " images)" : "");
  }

 private:
  std::string folder_;
  std::vector<std::string> files_;
  std::size_t next_ = 0;
  std::ptrdiff_t current_ = -1;
  cv::Size size_;
  bool open_ = false;
};

// ------------------------------------------------------------------------------ video file
class VideoFileSource final : public FrameSource {
 public:
  explicit VideoFileSource(std::string path) : path_(std::move(path)) {}

  void open() override {
    close();
    if (auto p = access_problem(path_, false); !p.empty()) throw SourceError(describe() + " " + p);
    if (!cap_.open(path_, cv::CAP_ANY)) {
      throw SourceError(
          describe() +
          " cannot be opened by any OpenCV video backend (not a video, or an unsupported codec)");
    }
    fps_ = cap_.get(cv::CAP_PROP_FPS);
    if (!std::isfinite(fps_) || fps_ <= 0 || fps_ > 1000) fps_ = 0;
    size_ = {static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH)),
             static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT))};
  }
  void close() override {
    if (cap_.isOpened()) cap_.release();
  }
  bool is_open() const override { return cap_.isOpened(); }
  GrabResult grab() override {
    if (!cap_.isOpened()) return {GrabStatus::kFailed, describe() + ": not open", false};
    // OpenCV reports the end of the stream and a read error alike; a lost file shows up at the
    // next open().
    return cap_.grab() ? GrabResult{} : GrabResult{GrabStatus::kEnd, {}, false};
  }
  GrabResult retrieve(cv::Mat& image) override {
    if (cap_.retrieve(image) && !image.empty()) return {};
    return {GrabStatus::kFailed,
            describe() + ": cannot decode frame " +
                std::to_string(static_cast<long long>(cap_.get(cv::CAP_PROP_POS_FRAMES))),
            false};
  }
  bool rewind() override {
    // Re-opening is the one rewind every backend supports (seeking is codec-dependent).
    try {
      open();
      return true;
    } catch (const SourceError&) {
      return false;
    }
  }
  double native_fps() const override { return fps_; }
  cv::Size frame_size() const override { return size_; }
  std::string describe() const override { return "video file '" + path_ + "'"; }

 private:
  std::string path_;
  cv::VideoCapture cap_;
  double fps_ = 0;
  cv::Size size_;
};

// ---------------------------------------------------------------------------------- device
class DeviceSource final : public FrameSource {
 public:
  explicit DeviceSource(const SourceOptions& o) : o_(o), path_(device_path(o.device)) {}

  void open() override {
    close();
    notes_.clear();
    std::error_code ec;
    if (!fs::exists(path_, ec)) {
      throw SourceError(describe() + " does not exist (camera unplugged? see ls /dev/video*)");
    }
    if (fs::is_directory(path_, ec))
      throw SourceError(describe() + " is a folder, not a V4L2 device");
    if (::access(path_.c_str(), R_OK | W_OK) != 0) {
      throw SourceError(describe() + " cannot be accessed: " + std::strerror(errno) +
                        " (is the user in group 'video'?)");
    }
    if (!cap_.open(path_, cv::CAP_V4L2)) {
      throw SourceError(
          describe() + " cannot be opened as a capture device (busy, or not a video capture node)");
    }
    if (o_.fourcc.size() == 4) {
      const auto& f = o_.fourcc;
      cap_.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc(f[0], f[1], f[2], f[3]));
    }
    if (o_.width_px > 0) cap_.set(cv::CAP_PROP_FRAME_WIDTH, o_.width_px);
    if (o_.height_px > 0) cap_.set(cv::CAP_PROP_FRAME_HEIGHT, o_.height_px);
    if (o_.fps > 0) cap_.set(cv::CAP_PROP_FPS, o_.fps);
    size_ = {static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH)),
             static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT))};
    fps_ = cap_.get(cv::CAP_PROP_FPS);
    if (!std::isfinite(fps_) || fps_ <= 0) fps_ = 0;
    if ((o_.width_px > 0 && size_.width != o_.width_px) ||
        (o_.height_px > 0 && size_.height != o_.height_px)) {
      notes_.push_back("requested " + std::to_string(o_.width_px) + "x" +
                       std::to_string(o_.height_px) + ", " + describe() + " delivers " +
                       size_text(size_));
    }
    if (o_.fps > 0 && fps_ > 0 && std::abs(fps_ - o_.fps) > 0.01 * o_.fps) {
      notes_.push_back("requested " + std::to_string(o_.fps) + " Hz, " + describe() + " runs at " +
                       std::to_string(fps_) + " Hz");
    }
  }
  void close() override {
    if (cap_.isOpened()) cap_.release();
  }
  bool is_open() const override { return cap_.isOpened(); }
  GrabResult grab() override {
    if (!cap_.isOpened()) return {GrabStatus::kFailed, describe() + ": not open", true};
    if (cap_.grab()) return {};
    std::error_code ec;
    const bool gone = !fs::exists(path_, ec);
    return {GrabStatus::kFailed,
            describe() + (gone ? ": grab failed, the device is gone (unplugged)" : ": grab failed"),
            true};
  }
  GrabResult retrieve(cv::Mat& image) override {
    if (cap_.retrieve(image) && !image.empty()) return {};
    return {GrabStatus::kFailed, describe() + ": cannot decode the grabbed frame", false};
  }
  bool rewind() override { return false; }
  double native_fps() const override { return fps_; }
  cv::Size frame_size() const override { return size_; }
  double driver_timestamp_ms() const override {
    // OpenCV's V4L2 backend returns the dequeued buffer's timestamp (v4l2_buffer.timestamp, ms).
    return cap_.isOpened() ? cap_.get(cv::CAP_PROP_POS_MSEC) : -1.0;
  }
  std::string describe() const override { return "V4L2 device " + path_; }
  std::vector<std::string> open_notes() const override { return notes_; }

 private:
  SourceOptions o_;
  std::string path_;
  mutable cv::VideoCapture cap_;  // get() is non-const in OpenCV
  cv::Size size_;
  double fps_ = 0;
  std::vector<std::string> notes_;
};

}  // namespace

const char* to_string(SourceKind kind) {
  switch (kind) {
    case SourceKind::kDevice:
      return "device";
    case SourceKind::kVideoFile:
      return "video";
    case SourceKind::kImageFolder:
      return "folder";
  }
  return "?";
}

SourceKind parse_source_kind(const std::string& s) {
  if (s == "device") return SourceKind::kDevice;
  if (s == "video") return SourceKind::kVideoFile;
  if (s == "folder") return SourceKind::kImageFolder;
  throw InvalidArgument("camera.source = '" + s + "': must be one of device, video, folder");
}

void SourceOptions::validate() const {
  OptionChecker c("camera.source");
  c.finite("fps", fps).in("fps", fps, 0.0, 1000.0);
  if (kind == SourceKind::kImageFolder) c.gt("fps", fps, 0.0);
  c.ge("width_px", width_px, 0).ge("height_px", height_px, 0);
  if (kind == SourceKind::kDevice) {
    c.require(!device.empty(), "device", "needs a V4L2 index (\"0\") or path (\"/dev/video0\")");
    c.require(fourcc.empty() || fourcc.size() == 4, "fourcc",
              "must be empty or four characters (\"MJPG\", \"YUYV\")");
  } else {
    c.require(!path.empty(), "path",
              std::string("needs the ") +
                  (kind == SourceKind::kVideoFile ? "video file" : "image folder"));
  }
  c.throw_if_any();
}

std::unique_ptr<FrameSource> make_source(const SourceOptions& options) {
  options.validate();
  switch (options.kind) {
    case SourceKind::kDevice:
      return std::make_unique<DeviceSource>(options);
    case SourceKind::kVideoFile:
      return std::make_unique<VideoFileSource>(options.path);
    case SourceKind::kImageFolder:
      return std::make_unique<ImageFolderSource>(options.path);
  }
  throw InvalidArgument("camera.source: unknown kind");
}

std::string device_path(const std::string& device) {
  if (device.empty())
    throw InvalidArgument("camera.device: needs a V4L2 index (\"0\") or path (\"/dev/video0\")");
  return all_digits(device) ? "/dev/video" + device : device;
}

}  // namespace encircle::camera
