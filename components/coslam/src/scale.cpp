#include "encircle/coslam/scale.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

#include "encircle/core/check.hpp"

namespace encircle::coslam {

const char* to_string(ScaleSignal s) {
  switch (s) {
    case ScaleSignal::kNone:
      return "none";
    case ScaleSignal::kCameraHeight:
      return "camera_height";
    case ScaleSignal::kTargetHeight:
      return "target_height";
  }
  return "unknown";
}

void ScaleCorrectionOptions::validate() const {
  OptionChecker c("coslam.scale");
  c.gt("camera_height_m", camera_height_m, 0.0).gt("target_height_m", target_height_m, 0.0);
  c.gt("target_coverage", target_coverage, 0.0).le("target_coverage", target_coverage, 1.0);
  c.gt("target_quantile", target_quantile, 0.0).lt("target_quantile", target_quantile, 0.5);
  c.ge("min_target_points", min_target_points, 3).gt("floor_inlier_m", floor_inlier_m, 0.0);
  c.gt("floor_max_range_m", floor_max_range_m, 0.0)
      .gt("max_floor_tilt_rad", max_floor_tilt_rad, 0.0);
  c.ge("min_floor_points", min_floor_points, 3).ge("interval_frames", interval_frames, 1);
  c.gt("gain", gain, 0.0)
      .le("gain", gain, 1.0)
      .gt("max_step", max_step, 0.0)
      .lt("max_step", max_step, 0.5);
  c.ge("deadband", deadband, 0.0);
  c.throw_if_any();
}

namespace {

// Least-squares plane n·x + d = 0 through points (n unit): the smallest principal axis.
bool fit_plane(const std::vector<Eigen::Vector3d>& pts, Eigen::Vector3d& n, double& d) {
  if (pts.size() < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) C += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  n = eig.eigenvectors().col(0);
  if (n.z() < 0) n = -n;
  d = -n.dot(mean);
  return n.allFinite();
}

}  // namespace

ScaleMeasurement measure_scale_from_floor(const Eigen::Vector3d& c,
                                          std::span<const Eigen::Vector3d> points,
                                          const ScaleCorrectionOptions& o) {
  ScaleMeasurement m;
  std::vector<Eigen::Vector3d> cand;
  for (const Eigen::Vector3d& p : points) {
    if (c.z() - p.z() < 0.5 * o.camera_height_m) continue;
    if ((p - c).head<2>().norm() > o.floor_max_range_m) continue;
    cand.push_back(p);
  }
  if (static_cast<int>(cand.size()) < o.min_floor_points) {
    m.failure = "too few floor candidates: " + std::to_string(cand.size());
    return m;
  }
  // RANSAC over deterministic triples (a fixed linear congruential sequence).
  std::uint64_t state = 0x9e3779b97f4a7c15ULL ^ cand.size();
  auto next = [&state](std::size_t n) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<std::size_t>((state >> 33) % n);
  };
  int best = -1;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0.0;
  for (int it = 0; it < 100; ++it) {
    const Eigen::Vector3d& a = cand[next(cand.size())];
    const Eigen::Vector3d& b = cand[next(cand.size())];
    const Eigen::Vector3d& e = cand[next(cand.size())];
    Eigen::Vector3d n = (b - a).cross(e - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    if (n.z() < 0) n = -n;
    if (std::acos(std::clamp(n.z(), -1.0, 1.0)) > o.max_floor_tilt_rad) continue;
    const double d = -n.dot(a);
    int count = 0;
    for (const auto& p : cand) count += std::abs(n.dot(p) + d) < o.floor_inlier_m;
    if (count > best) {
      best = count;
      best_n = n;
      best_d = d;
    }
  }
  if (best < o.min_floor_points) {
    m.failure = "no floor plane with enough inliers";
    return m;
  }
  std::vector<Eigen::Vector3d> inl;
  for (const auto& p : cand) {
    if (std::abs(best_n.dot(p) + best_d) < o.floor_inlier_m) inl.push_back(p);
  }
  Eigen::Vector3d n;
  double d = 0.0;
  if (!fit_plane(inl, n, d) || std::acos(std::clamp(n.z(), -1.0, 1.0)) > o.max_floor_tilt_rad) {
    m.failure = "floor plane too tilted";
    return m;
  }
  m.ok = true;
  m.num_points = static_cast<int>(inl.size());
  m.ratio = std::abs(n.dot(c) + d) / o.camera_height_m;
  return m;
}

ScaleMeasurement measure_scale_from_target(std::span<const Eigen::Vector3d> pts,
                                           const ScaleCorrectionOptions& o) {
  ScaleMeasurement m;
  if (static_cast<int>(pts.size()) < o.min_target_points) {
    m.failure = "too few target points: " + std::to_string(pts.size());
    return m;
  }
  std::vector<double> z;
  z.reserve(pts.size());
  for (const auto& p : pts) z.push_back(p.z());
  std::sort(z.begin(), z.end());
  auto q = [&z](double f) {
    const double x = f * static_cast<double>(z.size() - 1);
    const auto i = static_cast<std::size_t>(std::floor(x));
    const double t = x - static_cast<double>(i);
    return i + 1 < z.size() ? (1.0 - t) * z[i] + t * z[i + 1] : z.back();
  };
  const double extent = q(1.0 - o.target_quantile) - q(o.target_quantile);
  m.ok = extent > 0.0;
  m.num_points = static_cast<int>(pts.size());
  m.ratio = extent / (o.target_coverage * o.target_height_m);
  if (!m.ok) m.failure = "no vertical extent";
  return m;
}

double scale_correction_factor(double k, const ScaleCorrectionOptions& o) {
  if (!(k > 0.0) || !std::isfinite(k)) return 1.0;
  const double e = std::log(k);
  if (std::abs(e) < std::log1p(o.deadband)) return 1.0;
  const double step = std::clamp(-o.gain * e, -std::log1p(o.max_step), std::log1p(o.max_step));
  return std::exp(step);
}

std::optional<ScaleCorrection> plan_scale_correction(const ScaleInputs& in,
                                                     const ScaleCorrectionOptions& o) {
  if (o.signal == ScaleSignal::kNone || in.camera_centres_world.empty()) return std::nullopt;
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  for (const auto& c : in.camera_centres_world) pivot += c;
  pivot /= static_cast<int>(in.camera_centres_world.size());
  std::vector<double> ratios;
  if (o.signal == ScaleSignal::kCameraHeight) {
    for (std::size_t c = 0; c < in.camera_centres_world.size(); ++c) {
      const std::vector<Eigen::Vector3d> none;
      const auto& pts = c < in.static_points_world.size() ? in.static_points_world[c] : none;
      const ScaleMeasurement m = measure_scale_from_floor(in.camera_centres_world[c], pts, o);
      if (m.ok) ratios.push_back(m.ratio);
    }
  } else {
    const ScaleMeasurement m = measure_scale_from_target(in.target_points_world, o);
    if (m.ok) ratios.push_back(m.ratio);
  }
  if (ratios.empty()) return std::nullopt;
  std::sort(ratios.begin(), ratios.end());
  const double k = ratios[ratios.size() / 2];
  const double f = scale_correction_factor(k, o);
  if (f == 1.0) return std::nullopt;
  return ScaleCorrection{k, f, pivot, o.signal};
}

}  // namespace encircle::coslam
