#pragma once
/// @file
/// Camera calibration files: the ROS camera_info YAML layout written by camera_calibration and
/// read by camera_calibration_parsers (image_width, image_height, camera_name, camera_matrix,
/// distortion_model, distortion_coefficients, rectification_matrix, projection_matrix; each
/// matrix a map {rows, cols, data}), and the same keys as written by cv::FileStorage
/// ("%YAML:1.0", !!opencv-matrix with dt; OpenCV's calibration sample). Parsed and validated
/// into a CameraModel with CameraModel::validate's rules; every problem is reported with the
/// file, the line and the key ("calib.yaml:7: camera_matrix.data: expected 9 values (3x3),
/// found 8").
#include <stdexcept>
#include <string>

#include "encircle/geometry/camera_model.hpp"

namespace encircle::geometry {

/// A calibration file that cannot be read or breaks a rule; what() names the file, line and key.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads and validates a calibration file; throws CalibrationError naming the file (and line and
/// key) on a missing or unreadable file, bad YAML, a missing key, a wrong matrix size, a
/// non-finite value, an unknown distortion model, a wrong coefficient count or a broken
/// CameraModel::validate rule.
CameraModel load_calibration(const std::string& path);

/// Same as load_calibration() on YAML text; `origin` names it in errors.
CameraModel parse_calibration(const std::string& yaml_text, const std::string& origin);

/// The model in the ROS camera_info YAML layout (what camera_calibration writes, 17 significant
/// digits), readable by load_calibration() and by camera_calibration_parsers.
std::string calibration_to_yaml(const CameraModel& camera);

}  // namespace encircle::geometry
