#pragma once
// Helpers for the camera tests: scratch folders, frames that identify themselves after JPEG
// (each frame i is uniform grey at level_of(i), which survives compression within a few grey
// levels), textured images for the quality test, and short MJPG videos.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <string>

namespace encircle::camera::test {

namespace fs = std::filesystem;

/// A scratch folder unique to this test and process, removed at the end.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::path(::testing::TempDir()) /
            ("encircle_camera_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::string str(const std::string& child = {}) const {
    return child.empty() ? path_.string() : (path_ / child).string();
  }

 private:
  fs::path path_;
};

/// Grey level of frame i: 20, 30, 40, ... (distinct by 10, so a decoded mean identifies it).
inline int level_of(int i) {
  return 20 + 10 * i;
}

/// A uniform BGR frame at level_of(i).
inline cv::Mat frame_image(int i, cv::Size size = {64, 48}) {
  return cv::Mat(size, CV_8UC3, cv::Scalar::all(level_of(i)));
}

/// The frame index whose level is nearest the image's mean grey.
inline int identify(const cv::Mat& image) {
  const double mean = cv::mean(image)[0];
  return static_cast<int>(std::lround((mean - 20.0) / 10.0));
}

/// Writes frames 0..n-1 as PNG named like `pattern` with %d replaced by the index.
inline void write_folder(const fs::path& dir, int n, cv::Size size = {64, 48},
                         const std::string& prefix = "frame_") {
  fs::create_directories(dir);
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE(
        cv::imwrite((dir / (prefix + std::to_string(i) + ".png")).string(), frame_image(i, size)));
  }
}

/// A deterministic textured image (gradients plus seeded noise): what JPEG quality acts on.
inline cv::Mat textured_image(cv::Size size = {640, 480}, unsigned seed = 1) {
  cv::Mat img(size, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 12.0);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const double base =
          128 + 60 * std::sin(x * 0.05) * std::cos(y * 0.07) + 30 * ((x / 16 + y / 16) % 2);
      auto& px = img.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c)
        px[c] = cv::saturate_cast<std::uint8_t>(base + 10 * c + noise(rng));
    }
  }
  return img;
}

/// Writes an MJPG AVI of frames 0..n-1 at `fps`; false when this OpenCV cannot write one.
inline bool write_video(const std::string& path, int n, double fps, cv::Size size = {64, 48}) {
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, size, true);
  if (!w.isOpened()) return false;
  for (int i = 0; i < n; ++i) w.write(frame_image(i, size));
  w.release();
  return fs::exists(path) && fs::file_size(path) > 0;
}

/// Debian's opencv-doc sample video, used when the writer is unavailable ("" if not installed).
inline std::string sample_video() {
  const char* p = "/usr/share/doc/opencv-doc/examples/data/vtest.avi";
  return fs::exists(p) ? p : "";
}

}  // namespace encircle::camera::test
