#pragma once
/// @file
/// A stereo pair: two of the project's camera models plus the extrinsics between them — not a
/// camera type of its own (issue 11: "a stereo pair is two of its camera models plus the
/// extrinsics"). Each CameraModel holds what ROS's left/right camera_info hold after a stereo
/// calibration: the raw camera (K, D) and its rectification (R rotates the camera into the
/// common rectified frame, P projects that frame; the right P[3] = Tx = −f'·b carries the
/// baseline, the ROS stereo convention). The extrinsics are OpenCV's (cv::stereoCalibrate):
/// a point x_left in the left camera's optical frame is x_right = R x_left + T in the right's,
/// so a right camera b to the right of the left has T ≈ (−b, 0, 0).
///
/// A pair comes from a stereo calibration (left.yaml, right.yaml and, optionally, stereo.yaml
/// with R and T: `load_stereo_pair`) or from the two CameraInfo of an already rectified pair
/// (`StereoPair{left, right}`: the extrinsics then follow from R and P, see
/// derived_extrinsics()). It gives what the rest of the system needs: the rectification maps
/// that turn raw images into the rectified pair (cv::initUndistortRectifyMap), and the rectified
/// f, cx, cy, baseline and size that triangulation works in (RectifiedStereo, seed 001 §9).
///
/// Rig frame (components/stereo/triangulation.hpp): the rectified left camera's optical frame
/// moved to the middle of the baseline; x along the baseline, y down, z forward.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "encircle/geometry/camera_model.hpp"

namespace encircle::geometry {

/// The rectified pair's common projection: both images f, cx, cy, one size, the baseline. The
/// defaults are the simulated rig of issue 11 (640×480, f = 700 px, b = 0.20 m).
struct RectifiedStereo {
  double f_px = 700.0;   ///< rectified focal length (fx' = fy' of both P)
  double cx_px = 319.5;  ///< rectified principal point (both images)
  double cy_px = 239.5;
  int width_px = 640;  ///< rectified image size (both images)
  int height_px = 480;
  double baseline_m = 0.20;  ///< distance between the optical centres

  /// Throws InvalidArgument naming every broken rule under `scope` ("stereo.f_px = 0: must be
  /// > 0"): f, b finite and > 0; cx, cy finite; sizes > 0.
  void validate(const std::string& scope = "stereo") const;
  /// True when q (rig frame, m) is in front of the rig (z > 1e-6 m) and its rectified pixels
  /// lie inside both images, margin_px inside the edges [−0.5, size − 0.5] (seed 001 §9's
  /// projection: x_L = f (x + b/2) / z + cx, x_R = f (x − b/2) / z + cx, y = f y / z + cy).
  bool in_both_images(const Eigen::Vector3d& q_rig_m, double margin_px = 0.0) const;
};

/// The extrinsics of a stereo calibration (cv::stereoCalibrate): x_right = R x_left + T.
struct StereoExtrinsics {
  Eigen::Matrix3d r_right_left = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_right_left_m = Eigen::Vector3d(-0.20, 0.0, 0.0);  ///< m
};

/// What `encircle calibrate stereo` writes to stereo.yaml beside the extrinsics.
struct StereoCalibrationInfo {
  StereoExtrinsics extrinsics;
  int width_px = 0;  ///< image size of the calibration
  int height_px = 0;
  double baseline_m = 0.0;     ///< |T|
  double rms_left_px = 0.0;    ///< calibrateCamera RMS reprojection error, left
  double rms_right_px = 0.0;   ///< ... right
  double rms_stereo_px = 0.0;  ///< stereoCalibrate RMS reprojection error (both images)
  int images_used = 0;         ///< pairs where the board was found in both images
  std::string board;           ///< "COLSxROWS" inner corners (informative)
  double square_m = 0.0;       ///< board square side (informative)
};

/// For each pixel of a rectified image, the raw pixel it samples (cv::remap's map_x and map_y,
/// CV_32FC1, row-major width_px × height_px).
struct RectificationMap {
  int width_px = 0;
  int height_px = 0;
  std::vector<float> x_px;
  std::vector<float> y_px;
};

enum class StereoSide { kLeft, kRight };

/// Two camera models and, when a stereo calibration gave them, its extrinsics.
struct StereoPair {
  CameraModel left;
  CameraModel right;
  /// From a stereo calibration (stereo.yaml); nullopt: what R and P of the two models imply.
  std::optional<StereoExtrinsics> extrinsics;

  /// The rules of a pair (every broken one on its own line, named under `scope`): both models
  /// valid (CameraModel::validate, scope.left / scope.right); the same image size; P of a
  /// horizontal rectified pair — fx' = fy', the same fx', fy', cx', cy' in both, left
  /// Tx = Ty = 0, right Ty = 0 and right Tx = −f'·b < 0 (0: zero baseline; > 0: the right camera
  /// is left of the left one, the cameras swapped); with extrinsics, R a rotation (R Rᵀ = I
  /// within 1e-5, det +1), T finite and not zero, and both consistent with the rectification:
  /// R_right R R_leftᵀ = I (the rectified frames parallel) and R_right T = (Tx/f', 0, 0), within
  /// 1e-5 (relative to b for T). Throws InvalidArgument.
  void validate(const std::string& scope = "stereo") const;

  /// −Tx / f' of the right P (m). Meaningful once validate() passes.
  double baseline_m() const;
  /// f', cx', cy' of the left P, the size, the baseline.
  RectifiedStereo rectified() const;
  /// The extrinsics R and P imply: R = R_rightᵀ R_left, T = R_rightᵀ (Tx/fx', Ty/fy', 0).
  StereoExtrinsics derived_extrinsics() const;
  /// The given extrinsics, else derived_extrinsics().
  StereoExtrinsics effective_extrinsics() const {
    return extrinsics ? *extrinsics : derived_extrinsics();
  }
  /// True when raw images are already the rectified pair: no distortion, R = I and K = the left
  /// 3×3 of P in both models (within 1e-9 relative) — rectification maps would be the identity.
  bool is_rectified() const;
  /// The map rectifying one camera's raw images (cv::initUndistortRectifyMap with K, D, R, P;
  /// cv::fisheye's for "equidistant"), the rectified image of the same size.
  RectificationMap rectification_map(StereoSide side) const;
  /// The rectified images' camera models (CameraModel::rectified(): K' = P's 3×3, no distortion,
  /// R = I, P kept), what a rectified image's camera_info carries.
  CameraModel rectified_model(StereoSide side) const {
    return (side == StereoSide::kLeft ? left : right).rectified();
  }
};

/// Reads stereo.yaml (keys: image_width, image_height, rotation {rows: 3, cols: 3, data},
/// translation {rows: 3, cols: 1, data} in metres, baseline_m, rms_left_px, rms_right_px,
/// rms_stereo_px, images_used, board, square_m; only rotation and translation required).
/// Throws CalibrationError naming file, line and key (a missing or wrong-shape matrix, a
/// non-finite value, R not a rotation, T zero, baseline_m differing from |T| by more than 1e-6
/// relative).
StereoCalibrationInfo load_stereo_calibration(const std::string& path);
/// Same on YAML text; `origin` names it in errors.
StereoCalibrationInfo parse_stereo_calibration(const std::string& yaml_text,
                                               const std::string& origin);
/// stereo.yaml text (17 significant digits), readable by load_stereo_calibration().
std::string stereo_calibration_to_yaml(const StereoCalibrationInfo& info);

/// A pair from calibration files: left.yaml and right.yaml (ROS camera_info YAML,
/// load_calibration), and stereo.yaml when `stereo_yaml` is not empty; validated (the error
/// names the files: "stereo pair (left.yaml, right.yaml): ..."). Throws CalibrationError.
StereoPair load_stereo_pair(const std::string& left_yaml, const std::string& right_yaml,
                            const std::string& stereo_yaml = {});

}  // namespace encircle::geometry
