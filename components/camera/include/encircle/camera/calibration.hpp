#pragma once
/// @file
/// Camera calibration files: the ROS camera_info YAML layout written by camera_calibration and
/// read by camera_calibration_parsers (image_width, image_height, camera_name, camera_matrix,
/// distortion_model, distortion_coefficients, rectification_matrix, projection_matrix; each
/// matrix a map {rows, cols, data}), and the same keys as written by cv::FileStorage
/// ("%YAML:1.0", !!opencv-matrix with dt). Parsed with yaml-cpp and validated; every problem is
/// reported with the file, the line and the key ("calib.yaml:7: camera_matrix.data: expected 9
/// values (3x3), found 8").
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace encircle::camera {

/// A calibration file that cannot be read or breaks a rule; what() names the file, line and key.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Intrinsics of one camera in the sensor_msgs/CameraInfo layout.
struct CameraCalibration {
  std::string camera_name;  ///< free text (optional in the file)
  int width_px = 0;         ///< image size the calibration is valid for
  int height_px = 0;
  std::string distortion_model;  ///< "plumb_bob" (5), "rational_polynomial" (8), "equidistant" (4)
  std::vector<double> d;         ///< distortion coefficients, count fixed by the model
  std::array<double, 9> k{};     ///< intrinsic matrix, row-major, px
  std::array<double, 9>
      r{};  ///< rectification rotation, row-major (identity for a monocular camera)
  std::array<double, 12> p{};  ///< projection matrix, row-major, px

  double fx_px() const { return k[0]; }
  double fy_px() const { return k[4]; }
  double cx_px() const { return k[2]; }
  double cy_px() const { return k[5]; }
};

/// Number of distortion coefficients of a model; 0 for an unknown model.
int distortion_coefficient_count(const std::string& model);

/// Reads and validates a calibration file; throws CalibrationError naming the file (and line and
/// key) on a missing or unreadable file, bad YAML, a missing key, a wrong matrix size, a
/// non-finite value, a non-positive focal length or an inconsistent matrix.
CameraCalibration load_calibration(const std::string& path);

/// Same as load_calibration() on YAML text; `origin` names it in errors.
CameraCalibration parse_calibration(const std::string& yaml_text, const std::string& origin);

/// Checks the rules load_calibration() applies (sizes, finite values, positive focal lengths,
/// principal point inside the image, K and P last rows [0 0 1], R a rotation); throws
/// CalibrationError prefixed with `origin`.
void validate_calibration(const CameraCalibration& c, const std::string& origin);

/// The calibration in the ROS camera_info YAML layout (what camera_calibration writes), readable
/// by load_calibration() and by camera_calibration_parsers.
std::string to_yaml(const CameraCalibration& c);

/// An ideal pinhole calibration (no distortion, R = I, P = [K | 0]).
CameraCalibration pinhole_calibration(int width_px, int height_px, double fx_px, double fy_px,
                                      double cx_px, double cy_px, std::string camera_name = {});

}  // namespace encircle::camera
