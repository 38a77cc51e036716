#pragma once
/// @file
/// A calibrated stereo rig for the tests of the stereo code: two distorted 640x480 cameras, the
/// right one turned slightly (a real rig is never exactly parallel), rectified by
/// cv::stereoRectify (CALIB_ZERO_DISPARITY, alpha 0) as `encircle calibrate stereo` does; the
/// inverse of rectification — a raw (distorted, unrectified) image from a rendered rectified
/// one — so that rendered pairs with exact truth can be fed to the real rig's code path; and the
/// calibration folder `encircle calibrate stereo` writes (left.yaml, right.yaml, stereo.yaml).
/// Header-only (encircle::test_common); users link OpenCV's calib3d and imgproc.
#include <Eigen/Geometry>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/geometry/stereo_pair.hpp"
#include "encircle/test/rendered_pair.hpp"
#include "encircle/test/scratch_dir.hpp"

namespace encircle::test {

/// One raw camera of a rig: pinhole and plumb-bob distortion.
struct RigCamera {
  double fx_px, fy_px, cx_px, cy_px;
  std::array<double, 5> d;  ///< k1, k2, p1, p2, k3
};

/// What a rig is made of (the defaults: stereo_camera's rig, 0.2 m apart).
struct StereoRigSpec {
  RigCamera left{705.0, 703.0, 322.0, 236.0, {-0.12, 0.05, 0.0008, -0.0004, 0.0}};
  RigCamera right{698.0, 699.0, 317.0, 243.0, {-0.10, 0.03, -0.0006, 0.0005, 0.0}};
  double yaw_rad = 0.02;     ///< the right camera turned about y ...
  double pitch_rad = 0.006;  ///< ... and about x
  Eigen::Vector3d t_right_left_m{-0.2, 0.002, 0.001};
};

/// The pair a stereo calibration of that rig gives: K, D, the rectification R and P of each
/// camera (cv::stereoRectify), and the extrinsics (stereo.yaml's R, T).
inline geometry::StereoPair calibrated_stereo_rig(const StereoRigSpec& spec = {}) {
  using geometry::CameraModel;
  geometry::StereoPair pair;
  const auto camera = [](const RigCamera& c, const char* name) {
    CameraModel m = CameraModel::pinhole(640, 480, c.fx_px, c.fy_px, c.cx_px, c.cy_px, name);
    m.set_distortion(geometry::DistortionModel::kPlumbBob, c.d);
    return m;
  };
  pair.left = camera(spec.left, "left");
  pair.right = camera(spec.right, "right");
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(spec.yaw_rad, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(spec.pitch_rad, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d& T = spec.t_right_left_m;
  cv::Mat K1(3, 3, CV_64F, pair.left.k.data()), K2(3, 3, CV_64F, pair.right.k.data());
  cv::Mat D1(1, 5, CV_64F, pair.left.d.data()), D2(1, 5, CV_64F, pair.right.d.data());
  cv::Mat Rcv(3, 3, CV_64F), Tcv(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) {
    Tcv.at<double>(i) = T(i);
    for (int j = 0; j < 3; ++j) Rcv.at<double>(i, j) = R(i, j);
  }
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K1, D1, K2, D2, {640, 480}, Rcv, Tcv, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0);
  for (int i = 0; i < 9; ++i) {
    pair.left.r[static_cast<std::size_t>(i)] = R1.at<double>(i / 3, i % 3);
    pair.right.r[static_cast<std::size_t>(i)] = R2.at<double>(i / 3, i % 3);
  }
  for (int i = 0; i < 12; ++i) {
    pair.left.p[static_cast<std::size_t>(i)] = P1.at<double>(i / 4, i % 4);
    pair.right.p[static_cast<std::size_t>(i)] = P2.at<double>(i / 4, i % 4);
  }
  pair.extrinsics = geometry::StereoExtrinsics{R, T};
  return pair;
}

/// The raw image a camera with this calibration would have taken of the scene whose rectified
/// image is `rectified`: each raw pixel samples the rectified image where rectification sends it
/// (cv::undistortPoints with K, D, R, P).
inline cv::Mat unrectify(const cv::Mat& rectified, const geometry::CameraModel& c) {
  std::vector<cv::Point2f> raw;
  for (int v = 0; v < c.height_px; ++v)
    for (int u = 0; u < c.width_px; ++u)
      raw.emplace_back(static_cast<float>(u), static_cast<float>(v));
  std::vector<cv::Point2f> rect;
  const auto d = c.distortion();
  cv::undistortPoints(
      raw, rect, cv::Mat(3, 3, CV_64F, const_cast<double*>(c.k.data())),
      cv::Mat(1, static_cast<int>(d.size()), CV_64F, const_cast<double*>(d.data())),
      cv::Mat(3, 3, CV_64F, const_cast<double*>(c.r.data())),
      cv::Mat(3, 4, CV_64F, const_cast<double*>(c.p.data())),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-10));
  cv::Mat mx(c.height_px, c.width_px, CV_32FC1), my(c.height_px, c.width_px, CV_32FC1);
  for (int v = 0; v < c.height_px; ++v) {
    for (int u = 0; u < c.width_px; ++u) {
      const auto& p = rect[static_cast<std::size_t>(v * c.width_px + u)];
      mx.at<float>(v, u) = p.x;
      my.at<float>(v, u) = p.y;
    }
  }
  cv::Mat out;
  cv::remap(rectified, out, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

/// Render options matching the rig's rectified pair.
inline RenderedPairOptions render_options_of(const geometry::StereoPair& pair) {
  const auto r = pair.rectified();
  RenderedPairOptions o;
  o.width = r.width_px;
  o.height = r.height_px;
  o.f_px = r.f_px;
  o.cx_px = r.cx_px;
  o.cy_px = r.cy_px;
  o.baseline_m = r.baseline_m;
  o.noise_sigma_dn = 1.0;
  o.jpeg_quality = 0;
  return o;
}

/// A scratch folder that also writes what a stereo rig's components read.
class StereoScratch : public ScratchDir {
 public:
  explicit StereoScratch(const std::string& prefix = "encircle_stereo_camera")
      : ScratchDir(prefix) {}
  using ScratchDir::folder;
  /// Writes images as folder/frame_NNN.png.
  std::string folder(const std::string& name, const std::vector<cv::Mat>& images) const {
    const auto dir = path() / name;
    std::filesystem::create_directories(dir);
    for (std::size_t i = 0; i < images.size(); ++i) {
      char file[32];
      std::snprintf(file, sizeof file, "frame_%03zu.png", i);
      cv::imwrite((dir / file).string(), images[i]);
    }
    return dir.string();
  }
  /// Writes left.yaml, right.yaml (and stereo.yaml with extrinsics) to a folder, as `encircle
  /// calibrate stereo` does.
  std::string calibration(const std::string& name, const geometry::StereoPair& pair) const {
    const auto dir = path() / name;
    std::filesystem::create_directories(dir);
    std::ofstream((dir / "left.yaml").string()) << geometry::calibration_to_yaml(pair.left);
    std::ofstream((dir / "right.yaml").string()) << geometry::calibration_to_yaml(pair.right);
    if (pair.extrinsics) {
      geometry::StereoCalibrationInfo info;
      info.extrinsics = *pair.extrinsics;
      info.width_px = pair.left.width_px;
      info.height_px = pair.left.height_px;
      std::ofstream((dir / "stereo.yaml").string()) << geometry::stereo_calibration_to_yaml(info);
    }
    return dir.string();
  }
};

}  // namespace encircle::test
