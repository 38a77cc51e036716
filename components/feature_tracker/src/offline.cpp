#include "encircle/feature_tracker/offline.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "encircle/core/check.hpp"

namespace encircle::feature_tracker {

namespace fs = std::filesystem;

namespace {

constexpr double kFolderRateHz = 30.0;

bool is_image_extension(std::string ext) {
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
         ext == ".tiff" || ext == ".pgm" || ext == ".ppm";
}

// Natural order: digit runs compare by value, everything else by character; ties by plain order.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0') ++is;  // strip leading zeros
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return a.size() - i < b.size() - j;
  return a < b;
}

// One source of frames: a folder of images or a video.
class FrameSource {
 public:
  explicit FrameSource(const std::string& input) {
    std::error_code ec;
    if (!fs::exists(input, ec))
      throw InvalidArgument("track_offline: input '" + input + "' does not exist");
    if (fs::is_directory(input, ec)) {
      files_ = list_image_files(input);
      total_ = files_.size();
    } else {
      video_.open(input);
      if (!video_.isOpened())
        throw InvalidArgument("track_offline: cannot open video '" + input + "'");
      const double n = video_.get(cv::CAP_PROP_FRAME_COUNT);
      total_ = n > 0 && std::isfinite(n) ? static_cast<std::uint64_t>(n) : 0;
      name_ = input;
    }
  }
  std::uint64_t total() const { return total_; }

  // Next frame and its stamp; false at the end.
  bool next(cv::Mat& frame, Time& stamp, std::string& what) {
    if (!video_.isOpened()) {
      if (index_ >= files_.size()) return false;
      what = files_[index_];
      frame = cv::imread(what, cv::IMREAD_UNCHANGED);
      if (frame.empty()) throw InvalidArgument("track_offline: cannot read image '" + what + "'");
      if (frame.depth() != CV_8U) {
        // 16-bit images (some PNG / TIFF): scale to 8 bits.
        cv::Mat f8;
        frame.convertTo(f8, CV_8U, frame.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
        frame = f8;
      }
      stamp = Time::from_seconds(static_cast<double>(index_) / kFolderRateHz);
      ++index_;
      return true;
    }
    if (!video_.read(frame) || frame.empty()) return false;
    what = name_ + " frame " + std::to_string(index_);
    stamp = Time::from_seconds(video_.get(cv::CAP_PROP_POS_MSEC) * 1e-3);
    ++index_;
    return true;
  }

 private:
  std::vector<std::string> files_;
  cv::VideoCapture video_;
  std::string name_;
  std::uint64_t total_ = 0;
  std::size_t index_ = 0;
};

}  // namespace

std::vector<std::string> list_image_files(const std::string& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw InvalidArgument("track_offline: '" + folder + "' is not a folder");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    if (e.is_regular_file(ec) && is_image_extension(e.path().extension().string())) {
      names.push_back(e.path().filename().string());
    }
  }
  if (ec) throw InvalidArgument("track_offline: cannot list '" + folder + "': " + ec.message());
  if (names.empty())
    throw InvalidArgument("track_offline: no image files (png, jpg, bmp, tif, pgm, ppm) in '" +
                          folder + "'");
  std::sort(names.begin(), names.end(), natural_less);
  std::vector<std::string> paths;
  paths.reserve(names.size());
  for (const auto& n : names) paths.push_back((fs::path(folder) / n).string());
  return paths;
}

OfflineSummary run_track_offline(const std::string& input, const TrackerOptions& options,
                                 const std::string& out_csv, const ProgressCallback& progress) {
  FeatureTracker tracker(options);
  FrameSource source(input);
  std::ofstream csv(out_csv, std::ios::out | std::ios::trunc);
  if (!csv) throw InvalidArgument("track_offline: cannot write '" + out_csv + "'");
  csv << "frame,track_id,x,y,age,status\n";

  OfflineSummary summary;
  cv::Mat frame;
  Time stamp;
  std::string what;
  double ms_sum = 0.0;
  fmt::memory_buffer buf;
  while (source.next(frame, stamp, what)) {
    if (summary.frames > 0 && (frame.cols != summary.width_px || frame.rows != summary.height_px)) {
      throw InvalidArgument("track_offline: " + what + " is " + std::to_string(frame.cols) + "x" +
                            std::to_string(frame.rows) + ", the first frame was " +
                            std::to_string(summary.width_px) + "x" +
                            std::to_string(summary.height_px));
    }
    TrackerFrame result;
    try {
      result = tracker.process(frame, stamp);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(std::string(e.what()) + " (" + what + ")");
    }
    summary.width_px = frame.cols;
    summary.height_px = frame.rows;
    ms_sum += result.times.total_ms;
    buf.clear();
    for (const auto& t : result.tracks) {
      fmt::format_to(std::back_inserter(buf), "{},{},{:.3f},{:.3f},{},{}\n", result.frame_index,
                     t.id, t.x_px, t.y_px, t.age_frames,
                     t.status == TrackStatus::kNew ? "new" : "tracked");
    }
    csv.write(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (!csv) throw InvalidArgument("track_offline: write to '" + out_csv + "' failed");
    summary.rows += result.tracks.size();
    ++summary.frames;
    if (progress) {
      OfflineProgress p{summary.frames, source.total(), result.tracks.size(),
                        result.times.total_ms};
      if (!progress(p)) {
        summary.stopped_early = true;
        break;
      }
    }
  }
  if (summary.frames == 0)
    throw InvalidArgument("track_offline: no frame could be decoded from '" + input + "'");
  csv.flush();
  if (!csv) throw InvalidArgument("track_offline: write to '" + out_csv + "' failed");
  summary.totals = tracker.totals();
  if (summary.frames > 0) summary.mean_frame_ms = ms_sum / static_cast<double>(summary.frames);
  return summary;
}

}  // namespace encircle::feature_tracker
