#include "encircle/geometry/stereo_pair.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "camera_rules.hpp"
#include "encircle/core/check.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "yaml_detail.hpp"

namespace encircle::geometry {
namespace {

using detail::format_number;

constexpr double kRotationTol = 1e-5;     // as CameraModel's R: files print ~8 digits
constexpr double kRelativeTol = 1e-6;     // f', cx', cy' shared by both P
constexpr double kConsistencyTol = 1e-5;  // extrinsics against the rectification
constexpr double kZeroTol = 1e-9;         // entries of P that must be 0 (relative to f')

std::string size_text(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

bool close_rel(double a, double b, double tol) {
  return std::abs(a - b) <= tol * std::max(1.0, std::max(std::abs(a), std::abs(b)));
}

// Why m is not a rotation ("" when it is).
std::string rotation_problem(const Eigen::Matrix3d& m) {
  if (!m.allFinite()) return "must be finite";
  const double err = (m * m.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > kRotationTol)
    return "must be a rotation (R Rᵀ = I), |R Rᵀ - I| = " + format_number(err);
  if (m.determinant() <= 0)
    return "must be a rotation (det = +1), det = " + format_number(m.determinant());
  return {};
}

std::string vector_text(const Eigen::Vector3d& v) {
  return "(" + format_number(v.x()) + ", " + format_number(v.y()) + ", " + format_number(v.z()) +
         ")";
}

}  // namespace

// ------------------------------------------------------------------------ RectifiedStereo
void RectifiedStereo::validate(const std::string& scope) const {
  OptionChecker c(scope);
  c.gt("f_px", f_px, 0.0).finite("f_px", f_px);
  c.finite("cx_px", cx_px).finite("cy_px", cy_px);
  c.gt("width_px", width_px, 0).gt("height_px", height_px, 0);
  c.gt("baseline_m", baseline_m, 0.0).finite("baseline_m", baseline_m);
  c.throw_if_any();
}

bool RectifiedStereo::in_both_images(const Eigen::Vector3d& q, double margin_px) const {
  if (!q.allFinite() || !(q.z() > 1e-6)) return false;
  // The arithmetic of stereo::project (components/stereo), so that every user of the rig agrees
  // to the last bit on what is in view.
  const double k = f_px / q.z();
  const double xl = k * (q.x() + 0.5 * baseline_m) + cx_px;
  const double xr = k * (q.x() - 0.5 * baseline_m) + cx_px;
  const double y = k * q.y() + cy_px;
  const double lo_x = -0.5 + margin_px, hi_x = width_px - 0.5 - margin_px;
  const double lo_y = -0.5 + margin_px, hi_y = height_px - 0.5 - margin_px;
  return xl >= lo_x && xl <= hi_x && xr >= lo_x && xr <= hi_x && y >= lo_y && y <= hi_y;
}

// ------------------------------------------------------------------------------ StereoPair
void StereoPair::validate(const std::string& scope) const {
  std::vector<std::string> errors;
  auto model_ok = [&](const CameraModel& c, const char* side) {
    try {
      c.validate(scope + "." + side);
      return true;
    } catch (const InvalidArgument& e) {
      errors.emplace_back(e.what());
      return false;
    }
  };
  const bool left_ok = model_ok(left, "left");
  const bool right_ok = model_ok(right, "right");
  if (left.width_px != right.width_px || left.height_px != right.height_px) {
    errors.push_back(scope + ": image sizes differ: left " +
                     size_text(left.width_px, left.height_px) + ", right " +
                     size_text(right.width_px, right.height_px));
  }
  bool projection_ok = left_ok && right_ok;
  if (projection_ok) {
    const auto& pl = left.p;
    const auto& pr = right.p;
    const double f = pl[0];
    auto bad = [&](std::string msg) {
      errors.push_back(std::move(msg));
      projection_ok = false;
    };
    if (!close_rel(pl[5], f, kRelativeTol)) {
      bad(scope + ".left.p: fy' = p[5] = " + format_number(pl[5]) + " differs from fx' = p[0] = " +
          format_number(f) + ": the rectified pair must have square pixels");
    }
    static const char* const kNames[] = {"fx'", "", "cx'", "", "", "fy'", "cy'"};
    for (int i : {0, 2, 5, 6}) {
      const auto u = static_cast<std::size_t>(i);
      if (!close_rel(pr[u], pl[u], kRelativeTol)) {
        bad(scope + ".right.p: " + kNames[i] + " = p[" + std::to_string(i) +
            "] = " + format_number(pr[u]) + " differs from the left's " + format_number(pl[u]) +
            ": both rectified images share one projection (stereoRectify with "
            "CALIB_ZERO_DISPARITY)");
      }
    }
    if (std::abs(pl[3]) > kZeroTol * f || std::abs(pl[7]) > kZeroTol * f) {
      bad(scope + ".left.p: Tx = p[3] = " + format_number(pl[3]) + ", Ty = p[7] = " +
          format_number(pl[7]) + ": must be 0 (the left camera is the rectified pair's origin)");
    }
    if (std::abs(pr[7]) > kZeroTol * f) {
      bad(scope + ".right.p: Ty = p[7] = " + format_number(pr[7]) +
          ": must be 0 (a horizontal pair; vertical rigs are not supported)");
    }
    if (std::abs(pr[3]) <= kZeroTol * f) {
      bad(scope + ": zero baseline: right.p[3] = Tx = -f' b = " + format_number(pr[3]) +
          " (is right.yaml the right camera of a stereo calibration?)");
    } else if (pr[3] > 0) {
      bad(scope + ".right.p: Tx = p[3] = " + format_number(pr[3]) +
          " > 0: the right camera is left of the left one (left and right swapped?); Tx = -f' b "
          "< 0");
    }
  }
  if (extrinsics) {
    const Eigen::Matrix3d& R = extrinsics->r_right_left;
    const Eigen::Vector3d& T = extrinsics->t_right_left_m;
    bool extrinsics_ok = true;
    if (auto why = rotation_problem(R); !why.empty()) {
      errors.push_back(scope + ".extrinsics.r_right_left: " + why);
      extrinsics_ok = false;
    }
    if (!T.allFinite()) {
      errors.push_back(scope + ".extrinsics.t_right_left_m = " + vector_text(T) +
                       ": must be finite");
      extrinsics_ok = false;
    } else if (T.norm() <= 1e-9) {
      errors.push_back(scope + ": zero baseline: extrinsics.t_right_left_m = " + vector_text(T));
      extrinsics_ok = false;
    }
    if (extrinsics_ok && projection_ok) {
      const Eigen::Matrix3d R1 = left.rectification_matrix();
      const Eigen::Matrix3d R2 = right.rectification_matrix();
      const double parallel =
          (R2 * R * R1.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
      if (parallel > kConsistencyTol) {
        errors.push_back(scope +
                         ": the rectification does not match the extrinsics: R_right R "
                         "R_leftᵀ differs from I by " +
                         format_number(parallel) +
                         " (camera files and stereo.yaml from different calibrations?)");
      }
      const Eigen::Vector3d t_rect = R2 * T;
      const Eigen::Vector3d expected(right.p[3] / right.p[0], 0.0, 0.0);
      if ((t_rect - expected).norm() > kConsistencyTol * T.norm()) {
        errors.push_back(scope + ": the rectification does not match the extrinsics: R_right T = " +
                         vector_text(t_rect) +
                         " m but the right P gives (Tx/f', 0, 0) = " + vector_text(expected) +
                         " m (camera files and stereo.yaml from different calibrations?)");
      }
    }
  }
  if (errors.empty()) return;
  std::string msg;
  for (const auto& e : errors) msg += (msg.empty() ? "" : "\n") + e;
  throw InvalidArgument(msg);
}

double StereoPair::baseline_m() const {
  return -right.p[3] / right.p[0];
}

RectifiedStereo StereoPair::rectified() const {
  RectifiedStereo r;
  r.f_px = left.p[0];
  r.cx_px = left.p[2];
  r.cy_px = left.p[6];
  r.width_px = left.width_px;
  r.height_px = left.height_px;
  r.baseline_m = baseline_m();
  return r;
}

StereoExtrinsics StereoPair::derived_extrinsics() const {
  const Eigen::Matrix3d R1 = left.rectification_matrix();
  const Eigen::Matrix3d R2 = right.rectification_matrix();
  const Eigen::Vector3d t_rect(right.p[3] / right.p[0], right.p[7] / right.p[5], 0.0);
  StereoExtrinsics e;
  e.r_right_left = R2.transpose() * R1;
  e.t_right_left_m = R2.transpose() * t_rect;
  return e;
}

bool StereoPair::is_rectified() const {
  auto rectified = [](const CameraModel& c) {
    if (c.has_distortion()) return false;
    for (std::size_t i = 0; i < 9; ++i) {
      if (std::abs(c.r[i] - ((i % 4 == 0) ? 1.0 : 0.0)) > kZeroTol) return false;
    }
    const std::size_t kp[] = {0, 1, 2, 4, 5, 6, 8, 9, 10};  // P's left 3x3, row-major
    for (std::size_t i = 0; i < 9; ++i) {
      if (!close_rel(c.k[i], c.p[kp[i]], kZeroTol)) return false;
    }
    return true;
  };
  return rectified(left) && rectified(right);
}

RectificationMap StereoPair::rectification_map(StereoSide side) const {
  const CameraModel& c = side == StereoSide::kLeft ? left : right;
  const auto d = c.distortion();
  const cv::Mat K(3, 3, CV_64F, const_cast<double*>(c.k.data()));
  const cv::Mat D(1, static_cast<int>(d.size()), CV_64F, const_cast<double*>(d.data()));
  const cv::Mat R(3, 3, CV_64F, const_cast<double*>(c.r.data()));
  const cv::Mat P(3, 4, CV_64F, const_cast<double*>(c.p.data()));
  const cv::Size size(c.width_px, c.height_px);
  cv::Mat mx, my;
  if (c.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::initUndistortRectifyMap(K, D, R, P, size, CV_32FC1, mx, my);
  } else {
    cv::initUndistortRectifyMap(K, D, R, P, size, CV_32FC1, mx, my);
  }
  RectificationMap m;
  m.width_px = c.width_px;
  m.height_px = c.height_px;
  const auto n = static_cast<std::size_t>(c.width_px) * static_cast<std::size_t>(c.height_px);
  m.x_px.resize(n);
  m.y_px.resize(n);
  for (int row = 0; row < size.height; ++row) {
    const auto offset = static_cast<std::size_t>(row) * static_cast<std::size_t>(size.width);
    std::memcpy(m.x_px.data() + offset, mx.ptr<float>(row), sizeof(float) * size.width);
    std::memcpy(m.y_px.data() + offset, my.ptr<float>(row), sizeof(float) * size.width);
  }
  return m;
}

// ------------------------------------------------------------------------------ stereo.yaml
StereoCalibrationInfo parse_stereo_calibration(const std::string& yaml_text,
                                               const std::string& origin) {
  using detail::fail;
  using detail::line_of;
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    fail(origin, e.mark.line >= 0 ? e.mark.line + 1 : 0, "invalid YAML: " + e.msg);
  }
  if (!root.IsMap()) fail(origin, 0, "expected a map of stereo calibration keys (rotation, ...)");
  auto required = [&](const char* key) {
    YAML::Node n = root[key];
    if (!n) fail(origin, 0, "missing key '" + std::string(key) + "'");
    return n;
  };
  StereoCalibrationInfo info;
  const YAML::Node rn = required("rotation");
  const detail::Matrix r = detail::to_matrix(rn, origin, "rotation", false);
  detail::require_shape(r, 3, 3, origin, line_of(rn), "rotation");
  const YAML::Node tn = required("translation");
  const detail::Matrix t = detail::to_matrix(tn, origin, "translation", false);
  if (!((t.rows == 3 && t.cols == 1) || (t.rows == 1 && t.cols == 3))) {
    fail(
        origin, line_of(tn),
        "translation: must be 3x1, found " + std::to_string(t.rows) + "x" + std::to_string(t.cols));
  }
  Eigen::Matrix3d R;
  R << r.data[0], r.data[1], r.data[2], r.data[3], r.data[4], r.data[5], r.data[6], r.data[7],
      r.data[8];
  if (auto why = rotation_problem(R); !why.empty()) fail(origin, line_of(rn), "rotation: " + why);
  const Eigen::Vector3d T(t.data[0], t.data[1], t.data[2]);
  if (T.norm() <= 1e-9)
    fail(origin, line_of(tn), "translation = " + vector_text(T) + ": zero baseline");
  info.extrinsics.r_right_left = R;
  info.extrinsics.t_right_left_m = T;
  info.baseline_m = T.norm();
  auto number = [&](const char* key, double& out) {
    if (YAML::Node n = root[key]) {
      out = detail::to_double(n, origin, key);
      if (!std::isfinite(out)) fail(origin, line_of(n), std::string(key) + ": must be finite");
    }
  };
  if (YAML::Node n = root["baseline_m"]) {
    double b = 0;
    number("baseline_m", b);
    if (!close_rel(b, T.norm(), 1e-6)) {
      fail(origin, line_of(n),
           "baseline_m = " + format_number(b) +
               " differs from |translation| = " + format_number(T.norm()) + " m");
    }
  }
  number("rms_left_px", info.rms_left_px);
  number("rms_right_px", info.rms_right_px);
  number("rms_stereo_px", info.rms_stereo_px);
  number("square_m", info.square_m);
  if (YAML::Node n = root["image_width"])
    info.width_px = detail::to_positive_int(n, origin, "image_width");
  if (YAML::Node n = root["image_height"])
    info.height_px = detail::to_positive_int(n, origin, "image_height");
  if (YAML::Node n = root["images_used"]) {
    info.images_used =
        n.IsScalar() && n.Scalar() == "0" ? 0 : detail::to_positive_int(n, origin, "images_used");
  }
  if (YAML::Node n = root["board"]) {
    if (!n.IsScalar()) fail(origin, line_of(n), "board: expected a string such as \"9x6\"");
    info.board = n.Scalar();
  }
  return info;
}

StereoCalibrationInfo load_stereo_calibration(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty()) throw CalibrationError("stereo calibration file: no path given");
  if (!fs::is_regular_file(path, ec)) {
    throw CalibrationError("stereo calibration file '" + path + "' " +
                           (fs::exists(path, ec) ? "is not a regular file" : "does not exist"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw CalibrationError("stereo calibration file '" + path +
                           "' cannot be read: " + std::strerror(errno));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_stereo_calibration(ss.str(), path);
}

std::string stereo_calibration_to_yaml(const StereoCalibrationInfo& info) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  auto matrix = [&](const char* key, int rows, int cols, const double* v) {
    e << YAML::Key << key << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "rows" << YAML::Value << rows;
    e << YAML::Key << "cols" << YAML::Value << cols;
    e << YAML::Key << "data" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < rows * cols; ++i) e << v[i];
    e << YAML::EndSeq << YAML::EndMap;
  };
  const auto& x = info.extrinsics;
  double r[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = x.r_right_left(i, j);
  const double t[3] = {x.t_right_left_m.x(), x.t_right_left_m.y(), x.t_right_left_m.z()};
  e << YAML::BeginMap;
  if (info.width_px > 0 && info.height_px > 0) {
    e << YAML::Key << "image_width" << YAML::Value << info.width_px;
    e << YAML::Key << "image_height" << YAML::Value << info.height_px;
  }
  matrix("rotation", 3, 3, r);
  matrix("translation", 3, 1, t);
  e << YAML::Key << "baseline_m" << YAML::Value << x.t_right_left_m.norm();
  e << YAML::Key << "rms_left_px" << YAML::Value << info.rms_left_px;
  e << YAML::Key << "rms_right_px" << YAML::Value << info.rms_right_px;
  e << YAML::Key << "rms_stereo_px" << YAML::Value << info.rms_stereo_px;
  e << YAML::Key << "images_used" << YAML::Value << info.images_used;
  e << YAML::Key << "board" << YAML::Value << YAML::DoubleQuoted << info.board;
  e << YAML::Key << "square_m" << YAML::Value << info.square_m;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

StereoPair load_stereo_pair(const std::string& left_yaml, const std::string& right_yaml,
                            const std::string& stereo_yaml) {
  StereoPair pair;
  pair.left = load_calibration(left_yaml);
  pair.right = load_calibration(right_yaml);
  if (!stereo_yaml.empty()) pair.extrinsics = load_stereo_calibration(stereo_yaml).extrinsics;
  const std::string files =
      left_yaml + ", " + right_yaml + (stereo_yaml.empty() ? "" : ", " + stereo_yaml);
  try {
    pair.validate("stereo");
  } catch (const InvalidArgument& e) {
    throw CalibrationError("stereo pair (" + files + "): " + e.what());
  }
  return pair;
}

}  // namespace encircle::geometry
