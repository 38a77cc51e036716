#pragma once
/// @file
/// Camera calibration with OpenCV (seed 001 §7), the core of `encircle calibrate` (no DDS):
///  - mono: chessboard corners (cv::findChessboardCorners, cv::cornerSubPix) in every image,
///    cv::calibrateCamera → a geometry::CameraModel (plumb_bob; R = I, P = [K | 0]) for a ROS
///    camera_info YAML;
///  - stereo: the same on left/right image pairs, each camera calibrated, then
///    cv::stereoCalibrate (intrinsics fixed) for R, T and cv::stereoRectify (CALIB_ZERO_DISPARITY)
///    for each camera's R and P → a geometry::StereoPair (left.yaml, right.yaml: the right P
///    carries Tx = −f'·b as ROS does) and stereo.yaml (R, T, baseline, RMS errors, views used);
///  - hand-eye: cv::calibrateHandEye on pairs of (motion-capture body pose in world, board pose
///    in the camera) → the camera in the body, what mocap's offsets / stereo_target's
///    pose_offset take (seed 001 §7: the body is not the optical centre).
/// Images that cannot be read, that differ in size from the first, or where the board is not
/// found are named and skipped; fewer usable views than the minimum is a CalibrationFailure.
#include <Eigen/Geometry>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/stereo_pair.hpp"

namespace encircle::calibration {

/// A calibration that cannot be made (too few usable views, a degenerate result); what() says
/// why and what to do.
class CalibrationFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A chessboard: inner corners per row (cols) and per column (rows), the square side.
struct Board {
  int cols = 9;
  int rows = 6;
  double square_m = 0.025;
  /// Throws InvalidArgument naming the rule ("board: 1x6 inner corners: needs at least 2x2").
  void validate() const;
  std::string text() const { return std::to_string(cols) + "x" + std::to_string(rows); }
};

/// "COLSxROWS" (inner corners, e.g. "9x6") and the square side in metres; throws InvalidArgument
/// naming --board / --square.
Board parse_board(const std::string& cols_x_rows, double square_m);

/// Image paths from arguments: an argument with a wildcard (*, ?, [) is a glob pattern (expanded
/// in natural order; matching nothing is an error naming it), any other is a path taken as is.
/// Throws InvalidArgument.
std::vector<std::string> expand_images(const std::vector<std::string>& arguments);

/// An image left out of the calibration and why ("cannot be read", "size 800x600 differs from
/// the first image's 640x480", "no 9x6 chessboard found").
struct SkippedImage {
  std::string path;
  std::string reason;
};

/// Reprojection error of one view (RMS over its corners).
struct ViewError {
  std::string path;
  double rms_px = 0.0;
};

struct MonoOptions {
  Board board;
  int min_views = 5;              ///< fewer usable images: CalibrationFailure
  bool fix_aspect_ratio = false;  ///< cv::CALIB_FIX_ASPECT_RATIO (fx = fy)
  std::string camera_name;        ///< written to the file
};

struct MonoResult {
  geometry::CameraModel camera;
  double rms_px = 0.0;  ///< cv::calibrateCamera's RMS reprojection error over all corners
  std::vector<ViewError> views;
  std::vector<SkippedImage> skipped;
};

/// Calibrates one camera from chessboard images. Throws CalibrationFailure when fewer than
/// min_views images are usable (the message lists why each was skipped), InvalidArgument on bad
/// options.
MonoResult calibrate_mono(const std::vector<std::string>& images, const MonoOptions& options);

struct StereoOptions {
  Board board;
  int min_views = 5;              ///< fewer pairs with the board in both images: failure
  double alpha = 0.0;             ///< cv::stereoRectify's alpha (0: only valid pixels; 1: all)
  bool fix_aspect_ratio = false;  ///< per camera, cv::CALIB_FIX_ASPECT_RATIO
};

/// Reprojection error of one pair's views.
struct StereoViewError {
  std::string left;
  std::string right;
  double left_rms_px = 0.0;   ///< after stereoCalibrate
  double right_rms_px = 0.0;  ///< after stereoCalibrate
};

struct StereoResult {
  geometry::StereoPair pair;  ///< validated; camera_name "left" / "right"
  geometry::StereoCalibrationInfo info;
  std::vector<StereoViewError> views;
  std::vector<SkippedImage> skipped;  ///< per image (a pair is skipped when either image is)
};

/// Calibrates a stereo pair from left[i] / right[i] chessboard image pairs (the lists must have
/// the same length: pairs are taken in order). Throws InvalidArgument on a length mismatch or bad
/// options, CalibrationFailure when fewer than min_views pairs are usable or the result is not a
/// valid pair (e.g. left and right swapped).
StereoResult calibrate_stereo(const std::vector<std::string>& left,
                              const std::vector<std::string>& right, const StereoOptions& options);

/// Writes DIR/left.yaml, DIR/right.yaml (ROS camera_info YAML) and DIR/stereo.yaml, creating DIR.
/// Throws std::runtime_error naming a file that cannot be written.
void write_stereo(const StereoResult& result, const std::string& dir);

/// The board's pose in a calibrated camera from one image: its corners as calibrate finds them,
/// cv::solvePnP (iterative) with the camera's K and D — the "board in camera" half of a hand-eye
/// station. rms_px is the reprojection error of the corners through that pose.
struct BoardPose {
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
  double rms_px = 0.0;
};
/// Throws CalibrationFailure naming the image and why (cannot be read, another size than the
/// camera's calibration, no board found), InvalidArgument on a bad board.
BoardPose board_pose(const std::string& image, const geometry::CameraModel& camera,
                     const Board& board);

/// One hand-eye sample: the motion-capture body's pose in world and the calibration board's pose
/// in the camera (cv::solvePnP of the board), taken at the same instant.
struct PosePair {
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
};

struct HandEyeOptions {
  std::string method = "tsai";  ///< tsai, park, horaud, andreff, daniilidis (cv::CALIB_HAND_EYE_*)
  int min_pairs = 3;            ///< at least 3 (two motions with non-parallel axes)
};

struct HandEyeResult {
  Eigen::Isometry3d T_body_camera = Eigen::Isometry3d::Identity();  ///< the camera in the body
  /// The board in world from each pair through the estimate (T_world_body · X · T_camera_board)
  /// should be one pose: the RMS of their distances to their mean, and of their angles to the
  /// first one.
  double translation_rms_m = 0.0;
  double rotation_rms_deg = 0.0;
  int pairs_used = 0;
};

/// cv::calibrateHandEye (gripper = body, base = world, target = board). Throws InvalidArgument
/// on an unknown method or a non-finite / non-rotation pose (naming the pair), CalibrationFailure
/// with fewer than min_pairs pairs or a degenerate result.
HandEyeResult calibrate_hand_eye(const std::vector<PosePair>& pairs, const HandEyeOptions& options);

/// Pose pairs from a CSV file: a header line naming the 14 columns body_x, body_y, body_z,
/// body_qx, body_qy, body_qz, body_qw, board_x, board_y, board_z, board_qx, board_qy, board_qz,
/// board_qw (any order, other columns ignored; metres, unit quaternions), then one line per
/// pair; '#' lines are comments. Throws InvalidArgument naming file:line and column.
std::vector<PosePair> load_pose_pairs_csv(const std::string& path);

/// The YAML `encircle calibrate hand-eye` writes: method, pairs_used, residuals,
/// T_body_camera (4x4), camera_offset [x, y, z, roll, pitch, yaw] (mocap's offsets entry, the
/// camera in the body); with a stereo pair also rig_offset (stereo_target's pose_offset: the rig
/// frame — the baseline's middle, rectified axes — in the body).
std::string hand_eye_to_yaml(const HandEyeResult& result, const HandEyeOptions& options,
                             const geometry::StereoPair* pair = nullptr);

/// The rig frame (components/stereo: the rectified left camera's axes, at the baseline's middle)
/// in the left camera's optical frame: [R_leftᵀ | R_leftᵀ (b/2, 0, 0)].
Eigen::Isometry3d camera_T_rig(const geometry::StereoPair& pair);

}  // namespace encircle::calibration
