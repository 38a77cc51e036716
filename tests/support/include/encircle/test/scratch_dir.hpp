#pragma once
/// @file
/// A scratch folder unique to the running test and process (gtest's TempDir, the suite and test
/// names, the pid), created empty and removed at the end: parallel ctest jobs and reruns never
/// share one. Header-only (encircle::test_common).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace encircle::test {

class ScratchDir {
 public:
  /// `prefix` names the suite's folders ("encircle_stereo_camera"): one glance at the temp
  /// folder says whose a leftover is.
  explicit ScratchDir(const std::string& prefix = "encircle") {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string test =
        info ? std::string(info->test_suite_name()) + "_" + info->name() : std::string("none");
    path_ = std::filesystem::path(::testing::TempDir()) /
            (prefix + "_" + test + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  /// The folder, or a path inside it.
  std::string str(const std::string& child = {}) const {
    return child.empty() ? path_.string() : (path_ / child).string();
  }
  /// Writes `text` to the file `name` inside; returns its path.
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = str(name);
    std::ofstream(p) << text;
    return p;
  }
  /// Creates the folder `name` inside (and its parents); returns its path.
  std::string folder(const std::string& name) const {
    std::filesystem::create_directories(path_ / name);
    return str(name);
  }

 private:
  std::filesystem::path path_;
};

}  // namespace encircle::test
