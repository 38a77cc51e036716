#pragma once
/// @file
/// The one camera model of the project: what a ROS sensor_msgs/CameraInfo holds — image size,
/// distortion model and coefficients D, intrinsic matrix K, rectification rotation R and
/// projection matrix P (+ the camera_name of the calibration file) — with the operations every
/// user needs: ideal (pinhole) projection and rays, distortion and undistortion of points with
/// OpenCV's semantics (cv::projectPoints / cv::undistortPoints, cv::fisheye for "equidistant"),
/// rectification through R and P, fields of view, and validation naming the field.
///
/// Conventions (components/geometry/README.md): pixel coordinates are OpenCV's ((0, 0) is the
/// centre of the top-left pixel, u right, v down); the optical frame has z forward, x right,
/// y down. *Raw* (distorted) pixels are where a real lens images a point; *ideal* pixels are
/// where the pinhole K alone would (ideal(): the undistorted model CoSLAM works in);
/// *rectified* pixels are those of the image rotated by R and projected by P (a stereo pair's
/// common image plane; for a monocular camera R = I and P = [K | 0], so rectified = ideal).
/// Like OpenCV (and ROS image_geometry), the operations read fx, fy, cx, cy from K and ignore
/// its skew entry K[0][1] (calibration tools write 0 there).
///
/// Cheap to keep: fixed-size storage (D has room for the largest ROS model, 8 coefficients), no
/// heap use except camera_name. Hot loops hold a `const CameraModel&` or pointer, not a copy.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace encircle::geometry {

/// Lens distortion models of ROS (sensor_msgs/distortion_models.h) and their OpenCV meaning.
enum class DistortionModel : std::uint8_t {
  kPlumbBob,            ///< "plumb_bob": k1 k2 p1 p2 k3 (OpenCV's 5-coefficient model)
  kRationalPolynomial,  ///< "rational_polynomial": k1 k2 p1 p2 k3 k4 k5 k6 (OpenCV's 8)
  kEquidistant,         ///< "equidistant": k1 k2 k3 k4 (cv::fisheye)
};

/// ROS name of a model ("plumb_bob", "rational_polynomial", "equidistant").
const char* to_string(DistortionModel model);
/// The model of a ROS name; nullopt for any other string.
std::optional<DistortionModel> distortion_model_from_string(std::string_view name);
/// Number of coefficients of a model: 5, 8 or 4.
int distortion_coefficient_count(DistortionModel model);

/// A camera as a ROS camera_info describes it. Row-major matrices as in the message. The default
/// is the robots' camera of seed 000 §IV (the SFU code's simulated camera): 640×480, fx = fy =
/// 643 px, principal point at the image centre (319.5, 239.5), no distortion.
struct CameraModel {
  static constexpr std::size_t kMaxDistortionCoefficients = 8;

  int width_px = 640;  ///< image size the calibration is valid for
  int height_px = 480;
  DistortionModel distortion_model = DistortionModel::kPlumbBob;
  /// Coefficients in the model's order; the first distortion_coefficient_count(model) are used,
  /// the rest are 0.
  std::array<double, kMaxDistortionCoefficients> d{};
  std::array<double, 9> k{643.0, 0.0, 319.5, 0.0, 643.0, 239.5, 0.0, 0.0, 1.0};  ///< K, px
  std::array<double, 9> r{1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};  ///< R (identity: mono)
  std::array<double, 12> p{643.0, 0.0, 319.5, 0.0, 0.0, 643.0,
                           239.5, 0.0, 0.0,   0.0, 1.0, 0.0};  ///< P = [K' | K'·t], px
  std::string camera_name;  ///< free text (the calibration file's camera_name; optional)

  /// An ideal pinhole camera: no distortion (plumb_bob, D = 0), R = I, P = [K | 0].
  static CameraModel pinhole(int width_px, int height_px, double fx_px, double fy_px, double cx_px,
                             double cy_px, std::string camera_name = {});

  double fx_px() const { return k[0]; }
  double fy_px() const { return k[4]; }
  double cx_px() const { return k[2]; }
  double cy_px() const { return k[5]; }

  /// The coefficients the model uses (4, 5 or 8 of d).
  std::span<const double> distortion() const {
    return {d.data(), static_cast<std::size_t>(distortion_coefficient_count(distortion_model))};
  }
  /// Sets the model and its coefficients; throws InvalidArgument (naming `scope`.d) when the
  /// count is not the model's (plumb_bob also takes OpenCV's 4: k1 k2 p1 p2, k3 = 0) or 0
  /// (no distortion).
  void set_distortion(DistortionModel model, std::span<const double> coefficients,
                      const std::string& scope = "camera");
  /// True when a used coefficient is not 0 (raw and ideal pixels differ).
  bool has_distortion() const {
    for (double v : distortion())
      if (v != 0.0) return true;
    return false;
  }

  /// Ideal pixel of a point in the optical frame (the pinhole K, no distortion): fx·x/z + cx,
  /// fy·y/z + cy. Valid for p_camera.z() > 0.
  Eigen::Vector2d project_ideal(const Eigen::Vector3d& p_camera) const {
    return {k[0] * p_camera.x() / p_camera.z() + k[2], k[4] * p_camera.y() / p_camera.z() + k[5]};
  }
  /// Ray through an ideal pixel, scaled to z = 1 (depth · ray is the point).
  Eigen::Vector3d ray_ideal(const Eigen::Vector2d& uv_px) const {
    return {(uv_px.x() - k[2]) / k[0], (uv_px.y() - k[5]) / k[4], 1.0};
  }
  /// Raw pixel of a point in the optical frame, through the lens (cv::projectPoints with
  /// rvec = tvec = 0): the normalised point x/z, y/z distorted, then K. Valid for z > 0.
  Eigen::Vector2d project(const Eigen::Vector3d& p_camera) const;
  /// Ray (optical frame, z = 1) through a raw pixel: undistorted, then K⁻¹. nullopt when the
  /// distortion cannot be inverted there (see undistort_normalized).
  std::optional<Eigen::Vector3d> ray(const Eigen::Vector2d& uv_px) const;

  /// Normalised image coordinates (x/z, y/z) distorted by the lens model (no K).
  Eigen::Vector2d distort_normalized(const Eigen::Vector2d& xy) const;
  /// Inverse of distort_normalized (cv::undistortPoints without K, R, P, iterated to
  /// convergence); nullopt when the distortion is not invertible there (the iteration does not
  /// reproduce the input within 1e-9 of normalised coordinates, ~1e-6 px).
  std::optional<Eigen::Vector2d> undistort_normalized(const Eigen::Vector2d& xy_distorted) const;

  /// Raw pixel → ideal pixel (cv::undistortPoints(src, dst, K, D, noArray(), K)): where the
  /// pinhole K would image the same ray. The identity without distortion. nullopt where the
  /// distortion cannot be inverted.
  std::optional<Eigen::Vector2d> undistort_px(const Eigen::Vector2d& uv_raw_px) const;
  /// undistort_px of many points at once (one OpenCV call); NaN where not invertible.
  std::vector<Eigen::Vector2d> undistort_px(std::span<const Eigen::Vector2d> uv_raw_px) const;
  /// Ideal pixel → raw pixel (inverse of undistort_px; cv::projectPoints of K⁻¹·uv).
  Eigen::Vector2d distort_px(const Eigen::Vector2d& uv_ideal_px) const;

  /// Raw pixel → rectified pixel (cv::undistortPoints(src, dst, K, D, R, P)). nullopt where the
  /// distortion cannot be inverted.
  std::optional<Eigen::Vector2d> rectify_px(const Eigen::Vector2d& uv_raw_px) const;

  /// The undistorted model: same size, fx, fy, cx, cy, no distortion, R = I, P = [K | 0]. Its raw
  /// pixels are this model's ideal pixels (undistort_px), which is what CoSLAM works in.
  CameraModel ideal() const;
  /// The model of the rectified image: K = the left 3×3 of P, no distortion, R = I, same P
  /// (a stereo pair's member keeps P's baseline column).
  CameraModel rectified() const;

  /// True when a pixel lies inside the image (with a margin): [−0.5, size − 0.5] per axis.
  bool contains(const Eigen::Vector2d& uv_px, double margin_px = 0.0) const {
    return uv_px.x() >= -0.5 + margin_px && uv_px.x() <= width_px - 0.5 - margin_px &&
           uv_px.y() >= -0.5 + margin_px && uv_px.y() <= height_px - 0.5 - margin_px;
  }
  /// True when the point (optical frame) is in front of the camera (z > 1e-6 m) and its ideal
  /// pixel lies inside the image (with a margin).
  bool sees_ideal(const Eigen::Vector3d& p_camera, double margin_px = 0.0) const {
    return p_camera.z() > 1e-6 && contains(project_ideal(p_camera), margin_px);
  }

  /// Full horizontal field of view of the ideal image, rad (2·atan(w / 2fx) ≈ 52.9° by default).
  double horizontal_fov_rad() const;
  /// Full vertical field of view of the ideal image, rad (2·atan(h / 2fy)).
  double vertical_fov_rad() const;

  /// K as a 3×3 matrix.
  Eigen::Matrix3d camera_matrix() const;
  /// R as a 3×3 matrix.
  Eigen::Matrix3d rectification_matrix() const;
  /// P as a 3×4 matrix.
  Eigen::Matrix<double, 3, 4> projection_matrix() const;

  /// The rules a calibration must keep (the ROS camera_info YAML reader applies the same, under
  /// its key names): positive size; finite values; coefficients beyond the model's count 0;
  /// fx, fy > 0; K = [fx s cx; 0 fy cy; 0 0 1] with the principal point inside the image
  /// [0, size]; R a rotation (R Rᵀ = I within 1e-5, det = +1); P = [fx' 0 cx' Tx; 0 fy' cy' Ty;
  /// 0 0 1 0] with fx', fy' > 0. Throws InvalidArgument naming `scope`, the field and the rule
  /// ("camera.k: fx = k[0] = 0: focal length must be > 0"), every broken rule on its own line.
  void validate(const std::string& scope = "camera") const;

  friend bool operator==(const CameraModel&, const CameraModel&) = default;
};

}  // namespace encircle::geometry
