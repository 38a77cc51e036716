#pragma once
// YAML reading helpers of the calibration files (private to encircle::geometry): the camera_info
// reader (camera_info_yaml.cpp) and the stereo.yaml reader (stereo_pair.cpp) report problems the
// same way, "file:line: key: what".
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace encircle::geometry::detail {

/// 1-based line of a node (0 when unknown).
int line_of(const YAML::Node& n);
/// Throws CalibrationError "origin:line: msg" (":line" left out when 0).
[[noreturn]] void fail(const std::string& origin, int line, const std::string& msg);
/// A number from a scalar (YAML's .nan / .inf spellings too); non-finite values are returned,
/// the caller reports them with context.
double to_double(const YAML::Node& n, const std::string& origin, const std::string& key);
/// An integer in [1, 1e6].
int to_positive_int(const YAML::Node& n, const std::string& origin, const std::string& key);

struct Matrix {
  int rows = 0;
  int cols = 0;
  std::vector<double> data;
};
/// {rows, cols, data} (and dt for cv::FileStorage files): rows x cols values, every one finite.
/// The caller checks the shape.
Matrix to_matrix(const YAML::Node& n, const std::string& origin, const std::string& key,
                 bool opencv);
/// Throws unless m is rows x cols.
void require_shape(const Matrix& m, int rows, int cols, const std::string& origin, int line,
                   const std::string& key);

}  // namespace encircle::geometry::detail
