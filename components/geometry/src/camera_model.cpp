#include "encircle/geometry/camera_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "camera_rules.hpp"
#include "encircle/core/check.hpp"

namespace encircle::geometry {
namespace {

constexpr double kExactTol = 1e-9;     // entries that must be exactly 0 or 1 (K, P last rows)
constexpr double kRotationTol = 1e-5;  // |R Rᵀ - I| per entry: files print ~8 significant digits
// Undistortion (an iteration in OpenCV) is accepted when distorting its result gives back the
// input within this, in normalised image coordinates (~1e-6 px at f = 1000 px) ...
constexpr double kUndistortTolerance = 1e-9;
// ... after at most this many iterations (OpenCV's fixed-point iteration converges linearly,
// slowly in the corners of a strong lens: ~400 iterations for k1 = -0.26, k2 = -0.03 at the
// corner of a 640x480 image with f = 560 px), stopping once the error is below 1e-12.
constexpr int kUndistortMaxIterations = 1000;
constexpr double kUndistortEpsilon = 1e-12;

cv::TermCriteria undistort_criteria() {
  return {cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kUndistortMaxIterations,
          kUndistortEpsilon};
}

const cv::Matx33d kIdentity = cv::Matx33d::eye();

// cv::undistortPoints (plumb_bob, rational_polynomial) or cv::fisheye::undistortPoints
// (equidistant) of normalised coordinates (K = R = P = I): src and dst are CV_64FC2.
void cv_undistort_normalized(const CameraModel& c, cv::InputArray src, cv::OutputArray dst) {
  const auto d = c.distortion();
  const cv::Mat D(1, static_cast<int>(d.size()), CV_64F, const_cast<double*>(d.data()));
  if (c.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::undistortPoints(src, dst, kIdentity, D, kIdentity, kIdentity,
                                 undistort_criteria());
  } else {
    cv::undistortPoints(src, dst, kIdentity, D, kIdentity, kIdentity, undistort_criteria());
  }
}

}  // namespace

const char* to_string(DistortionModel model) {
  switch (model) {
    case DistortionModel::kPlumbBob:
      return "plumb_bob";
    case DistortionModel::kRationalPolynomial:
      return "rational_polynomial";
    case DistortionModel::kEquidistant:
      return "equidistant";
  }
  return "unknown";
}

std::optional<DistortionModel> distortion_model_from_string(std::string_view name) {
  if (name == "plumb_bob") return DistortionModel::kPlumbBob;
  if (name == "rational_polynomial") return DistortionModel::kRationalPolynomial;
  if (name == "equidistant") return DistortionModel::kEquidistant;
  return std::nullopt;
}

int distortion_coefficient_count(DistortionModel model) {
  switch (model) {
    case DistortionModel::kPlumbBob:
      return 5;
    case DistortionModel::kRationalPolynomial:
      return 8;
    case DistortionModel::kEquidistant:
      return 4;
  }
  return 0;
}

CameraModel CameraModel::pinhole(int width_px, int height_px, double fx_px, double fy_px,
                                 double cx_px, double cy_px, std::string camera_name) {
  CameraModel c;
  c.width_px = width_px;
  c.height_px = height_px;
  c.distortion_model = DistortionModel::kPlumbBob;
  c.d.fill(0.0);
  c.k = {fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1};
  c.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  c.p = {fx_px, 0, cx_px, 0, 0, fy_px, cy_px, 0, 0, 0, 1, 0};
  c.camera_name = std::move(camera_name);
  return c;
}

void CameraModel::set_distortion(DistortionModel model, std::span<const double> coefficients,
                                 const std::string& scope) {
  const auto n = static_cast<std::size_t>(distortion_coefficient_count(model));
  const bool opencv_four = model == DistortionModel::kPlumbBob && coefficients.size() == 4;
  if (!coefficients.empty() && coefficients.size() != n && !opencv_four) {
    throw InvalidArgument(scope + ".d: model " + to_string(model) + " needs " + std::to_string(n) +
                          " coefficients, found " + std::to_string(coefficients.size()));
  }
  distortion_model = model;
  d.fill(0.0);
  std::copy(coefficients.begin(), coefficients.end(), d.begin());
}

Eigen::Vector2d CameraModel::distort_normalized(const Eigen::Vector2d& xy) const {
  const double x = xy.x(), y = xy.y();
  if (distortion_model == DistortionModel::kEquidistant) {
    // cv::fisheye::projectPoints: θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸), θ = atan(r).
    const double radius = std::sqrt(x * x + y * y);
    const double theta = std::atan(radius);
    const double theta2 = theta * theta, theta4 = theta2 * theta2, theta6 = theta4 * theta2,
                 theta8 = theta4 * theta4;
    const double theta_d =
        theta * (1 + d[0] * theta2 + d[1] * theta4 + d[2] * theta6 + d[3] * theta8);
    const double inv_r = radius > 1e-8 ? 1.0 / radius : 1.0;
    const double cdist = radius > 1e-8 ? theta_d * inv_r : 1.0;
    return {x * cdist, y * cdist};
  }
  // cv::projectPoints (plumb_bob: k4 = k5 = k6 = 0), in its order of operations.
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double a1 = 2 * x * y, a2 = r2 + 2 * x * x, a3 = r2 + 2 * y * y;
  const double cdist = 1 + d[0] * r2 + d[1] * r4 + d[4] * r6;
  const double icdist2 = 1. / (1 + d[5] * r2 + d[6] * r4 + d[7] * r6);
  return {x * cdist * icdist2 + d[2] * a1 + d[3] * a2, y * cdist * icdist2 + d[2] * a3 + d[3] * a1};
}

std::optional<Eigen::Vector2d> CameraModel::undistort_normalized(
    const Eigen::Vector2d& xy_distorted) const {
  if (!has_distortion()) return xy_distorted;
  if (!xy_distorted.allFinite()) return std::nullopt;
  double in[2] = {xy_distorted.x(), xy_distorted.y()}, out[2] = {0.0, 0.0};
  cv::Mat dst(1, 1, CV_64FC2, out);  // OpenCV writes into it (same size and type): no allocation
  cv_undistort_normalized(*this, cv::Mat(1, 1, CV_64FC2, in), dst);
  const cv::Vec2d out_xy = dst.at<cv::Vec2d>(0, 0);
  const Eigen::Vector2d xy(out_xy[0], out_xy[1]);
  if (!xy.allFinite() || (distort_normalized(xy) - xy_distorted).norm() > kUndistortTolerance)
    return std::nullopt;
  return xy;
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector3d& p_camera) const {
  Eigen::Vector2d xn(p_camera.x() / p_camera.z(), p_camera.y() / p_camera.z());
  if (has_distortion()) xn = distort_normalized(xn);
  return {k[0] * xn.x() + k[2], k[4] * xn.y() + k[5]};
}

std::optional<Eigen::Vector3d> CameraModel::ray(const Eigen::Vector2d& uv_px) const {
  const Eigen::Vector3d ideal_ray = ray_ideal(uv_px);
  if (!has_distortion()) return ideal_ray;
  const auto xy = undistort_normalized(ideal_ray.head<2>());
  if (!xy) return std::nullopt;
  return Eigen::Vector3d(xy->x(), xy->y(), 1.0);
}

std::optional<Eigen::Vector2d> CameraModel::undistort_px(const Eigen::Vector2d& uv_raw_px) const {
  if (!has_distortion()) return uv_raw_px;
  const auto raw_ray = ray(uv_raw_px);
  if (!raw_ray) return std::nullopt;
  return Eigen::Vector2d(k[0] * raw_ray->x() + k[2], k[4] * raw_ray->y() + k[5]);
}

std::vector<Eigen::Vector2d> CameraModel::undistort_px(
    std::span<const Eigen::Vector2d> uv_raw_px) const {
  std::vector<Eigen::Vector2d> out(uv_raw_px.begin(), uv_raw_px.end());
  if (!has_distortion() || uv_raw_px.empty()) return out;
  // Normalised as ray_ideal() does, one OpenCV call, checked, then through K: the same numbers
  // as undistort_px() of each point.
  std::vector<Eigen::Vector2d> xy_d(uv_raw_px.size());
  std::vector<cv::Point2d> src(uv_raw_px.size()), dst;
  for (std::size_t i = 0; i < src.size(); ++i) {
    xy_d[i] = ray_ideal(uv_raw_px[i]).head<2>();
    src[i] = {xy_d[i].x(), xy_d[i].y()};
  }
  cv_undistort_normalized(*this, src, dst);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < dst.size(); ++i) {
    const Eigen::Vector2d xy(dst[i].x, dst[i].y);
    const bool ok = xy_d[i].allFinite() && xy.allFinite() &&
                    (distort_normalized(xy) - xy_d[i]).norm() <= kUndistortTolerance;
    out[i] = ok ? Eigen::Vector2d(k[0] * xy.x() + k[2], k[4] * xy.y() + k[5])
                : Eigen::Vector2d(kNaN, kNaN);
  }
  return out;
}

Eigen::Vector2d CameraModel::distort_px(const Eigen::Vector2d& uv_ideal_px) const {
  if (!has_distortion()) return uv_ideal_px;
  const Eigen::Vector2d xy = distort_normalized(ray_ideal(uv_ideal_px).head<2>());
  return {k[0] * xy.x() + k[2], k[4] * xy.y() + k[5]};
}

std::optional<Eigen::Vector2d> CameraModel::rectify_px(const Eigen::Vector2d& uv_raw_px) const {
  // cv::undistortPoints(K, D, R, P): the undistorted normalised ray rotated by R, projected by
  // the left 3×3 of P.
  const auto ray_raw = ray(uv_raw_px);
  if (!ray_raw) return std::nullopt;
  const Eigen::Vector3d X = rectification_matrix() * *ray_raw;
  const Eigen::Vector3d uvw = projection_matrix().leftCols<3>() * X;
  return Eigen::Vector2d(uvw.x() / uvw.z(), uvw.y() / uvw.z());
}

CameraModel CameraModel::ideal() const {
  return pinhole(width_px, height_px, k[0], k[4], k[2], k[5], camera_name);
}

CameraModel CameraModel::rectified() const {
  CameraModel c = *this;
  c.d.fill(0.0);
  c.distortion_model = DistortionModel::kPlumbBob;
  c.k = {p[0], p[1], p[2], p[4], p[5], p[6], p[8], p[9], p[10]};
  c.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  return c;
}

double CameraModel::horizontal_fov_rad() const {
  return 2.0 * std::atan(0.5 * width_px / k[0]);
}

double CameraModel::vertical_fov_rad() const {
  return 2.0 * std::atan(0.5 * height_px / k[4]);
}

Eigen::Matrix3d CameraModel::camera_matrix() const {
  Eigen::Matrix3d K;
  K << k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8];
  return K;
}

Eigen::Matrix3d CameraModel::rectification_matrix() const {
  Eigen::Matrix3d R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return R;
}

Eigen::Matrix<double, 3, 4> CameraModel::projection_matrix() const {
  Eigen::Matrix<double, 3, 4> P;
  P << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11];
  return P;
}

void CameraModel::validate(const std::string& scope) const {
  const auto problems = detail::camera_problems(*this);
  if (problems.empty()) return;
  static const char* const kNames[] = {"width_px", "height_px", "d", "k", "r", "p"};
  std::vector<OptionIssue> issues;  // OptionError: each names its field, for the manifest line
  for (const auto& problem : problems) {
    const std::string field = kNames[static_cast<int>(problem.field)];
    issues.push_back(
        {scope, field, detail::format_problem(problem, {scope + "." + field, field, ""})});
  }
  throw OptionError(std::move(issues));
}

namespace detail {

std::string format_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::string format_problem(const CameraProblem& p, const FieldNames& n) {
  const std::string rule = ": " + p.rule;
  if (p.index < 0) return n.prefix + (p.value.empty() ? rule : " = " + p.value + rule);
  const std::string elem = "[" + std::to_string(p.index) + "] = " + p.value;
  if (p.label.empty()) return n.prefix + n.element_path + elem + rule;
  return n.prefix + ": " + p.label + " = " + n.element + elem + rule;
}

std::vector<CameraProblem> camera_problems(const CameraModel& c) {
  std::vector<CameraProblem> out;
  auto add = [&](CameraField f, int index, std::string label, std::string value, std::string rule) {
    out.push_back({f, index, std::move(label), std::move(value), std::move(rule)});
  };
  if (c.width_px <= 0) add(CameraField::kWidth, -1, "", std::to_string(c.width_px), "must be > 0");
  if (c.height_px <= 0)
    add(CameraField::kHeight, -1, "", std::to_string(c.height_px), "must be > 0");
  const int n = distortion_coefficient_count(c.distortion_model);
  if (n == 0) {
    add(CameraField::kDistortion, -1, "", "",
        "unknown distortion model " + std::to_string(static_cast<int>(c.distortion_model)));
    return out;
  }
  for (int i = n; i < static_cast<int>(c.d.size()); ++i) {
    if (c.d[static_cast<std::size_t>(i)] != 0.0) {
      add(CameraField::kDistortion, i, "", format_number(c.d[static_cast<std::size_t>(i)]),
          std::string("model ") + to_string(c.distortion_model) + " uses " + std::to_string(n) +
              " coefficients: the rest must be 0");
    }
  }
  bool finite = true;
  auto finite_all = [&](CameraField f, const double* v, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
      if (!std::isfinite(v[i])) {
        add(f, static_cast<int>(i), "", format_number(v[i]), "must be finite");
        finite = false;
      }
    }
  };
  finite_all(CameraField::kK, c.k.data(), c.k.size());
  finite_all(CameraField::kDistortion, c.d.data(), static_cast<std::size_t>(n));
  finite_all(CameraField::kR, c.r.data(), c.r.size());
  finite_all(CameraField::kP, c.p.data(), c.p.size());
  if (!finite) return out;  // the rules below would only repeat these
  const auto& k = c.k;
  if (!(k[0] > 0)) add(CameraField::kK, 0, "fx", format_number(k[0]), "focal length must be > 0");
  if (!(k[4] > 0)) add(CameraField::kK, 4, "fy", format_number(k[4]), "focal length must be > 0");
  if (std::abs(k[3]) > kExactTol || std::abs(k[6]) > kExactTol || std::abs(k[7]) > kExactTol ||
      std::abs(k[8] - 1.0) > kExactTol) {
    add(CameraField::kK, -1, "", "", "must have the form [fx s cx; 0 fy cy; 0 0 1]");
  }
  if (!(k[2] >= 0 && k[2] <= c.width_px)) {
    add(CameraField::kK, 2, "cx", format_number(k[2]),
        "principal point must be inside the image [0, " + std::to_string(c.width_px) + "]");
  }
  if (!(k[5] >= 0 && k[5] <= c.height_px)) {
    add(CameraField::kK, 5, "cy", format_number(k[5]),
        "principal point must be inside the image [0, " + std::to_string(c.height_px) + "]");
  }
  const auto& r = c.r;
  bool orthonormal = true;
  for (int i = 0; i < 3 && orthonormal; ++i) {
    for (int j = 0; j < 3 && orthonormal; ++j) {
      double dot = 0;
      for (int m = 0; m < 3; ++m) dot += r[3 * i + m] * r[3 * j + m];
      orthonormal = std::abs(dot - (i == j ? 1.0 : 0.0)) <= kRotationTol;
    }
  }
  if (!orthonormal) add(CameraField::kR, -1, "", "", "must be a rotation (R Rᵀ = I)");
  const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                     r[2] * (r[3] * r[7] - r[4] * r[6]);
  if (orthonormal && det <= 0)
    add(CameraField::kR, -1, "", "", "must be a rotation (det = +1), det = " + format_number(det));
  const auto& p = c.p;
  if (!(p[0] > 0)) add(CameraField::kP, 0, "fx'", format_number(p[0]), "focal length must be > 0");
  if (!(p[5] > 0)) add(CameraField::kP, 5, "fy'", format_number(p[5]), "focal length must be > 0");
  if (std::abs(p[4]) > kExactTol || std::abs(p[8]) > kExactTol || std::abs(p[9]) > kExactTol ||
      std::abs(p[10] - 1.0) > kExactTol || std::abs(p[11]) > kExactTol) {
    add(CameraField::kP, -1, "", "", "must have the form [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]");
  }
  return out;
}

}  // namespace detail
}  // namespace encircle::geometry
