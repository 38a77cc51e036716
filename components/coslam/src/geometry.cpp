#include "encircle/coslam/geometry.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "encircle/core/check.hpp"

namespace encircle::coslam {

Eigen::Matrix<double, 2, 3> projection_jacobian(const geometry::CameraModel& K,
                                                const Eigen::Vector3d& p) {
  const double iz = 1.0 / p.z();
  const double fx = K.fx_px(), fy = K.fy_px();
  Eigen::Matrix<double, 2, 3> J;
  J << fx * iz, 0.0, -fx * p.x() * iz * iz, 0.0, fy * iz, -fy * p.y() * iz * iz;
  return J;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-12) return Eigen::Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Isometry3d orthonormalized(const Eigen::Isometry3d& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(Eigen::Matrix3d(T.linear())).normalized().toRotationMatrix();
  out.translation() = T.translation();
  return out;
}

Eigen::Isometry3d perturb_left(const Eigen::Isometry3d& T, const Vector6d& delta) {
  const Eigen::Matrix3d dR = so3_exp(delta.head<3>());
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = dR * T.linear();
  out.translation() = dR * T.translation() + delta.tail<3>();
  return orthonormalized(out);
}

std::optional<Eigen::Vector2d> reprojection_residual(const View& view,
                                                     const Eigen::Vector3d& p_world,
                                                     double min_depth_m) {
  const Eigen::Vector3d p_c = view.T_camera_world * p_world;
  if (!(p_c.z() > min_depth_m)) return std::nullopt;
  return view.camera->project_ideal(p_c) - view.uv_px;
}

double reprojection_chi2(const View& view, const Eigen::Vector3d& p_world,
                         const Eigen::Matrix3d& cov_world_m2, double pixel_sigma_px) {
  const Eigen::Vector3d p_c = view.T_camera_world * p_world;
  if (!(p_c.z() > 1e-9)) return std::numeric_limits<double>::infinity();
  const Eigen::Vector2d e = view.camera->project_ideal(p_c) - view.uv_px;
  const Eigen::Matrix<double, 2, 3> J =
      projection_jacobian(*view.camera, p_c) * view.T_camera_world.linear();
  const Eigen::Matrix2d S = pixel_sigma_px * pixel_sigma_px * Eigen::Matrix2d::Identity() +
                            J * cov_world_m2 * J.transpose();
  return e.dot(S.inverse() * e);
}

bool in_front(const Eigen::Isometry3d& T_camera_world, const Eigen::Vector3d& p_world,
              double min_depth_m) {
  return (T_camera_world * p_world).z() > min_depth_m;
}

double max_parallax_rad(std::span<const View> views, const Eigen::Vector3d& p_world) {
  double best = 0.0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Eigen::Vector3d ci = views[i].T_camera_world.inverse().translation();
    const Eigen::Vector3d ri = (p_world - ci).normalized();
    for (std::size_t j = i + 1; j < views.size(); ++j) {
      const Eigen::Vector3d cj = views[j].T_camera_world.inverse().translation();
      const Eigen::Vector3d rj = (p_world - cj).normalized();
      best = std::max(best, std::atan2(ri.cross(rj).norm(), ri.dot(rj)));
    }
  }
  return best;
}

void TriangulationOptions::validate() const {
  OptionChecker c("coslam.triangulation");
  c.gt("pixel_sigma_px", pixel_sigma_px, 0.0).finite("pixel_sigma_px", pixel_sigma_px);
  c.ge("max_iterations", max_iterations, 0).ge("min_depth_m", min_depth_m, 0.0);
  c.throw_if_any();
}

const char* to_string(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk:
      return "ok";
    case TriangulationStatus::kTooFewViews:
      return "too_few_views";
    case TriangulationStatus::kDegenerate:
      return "degenerate";
    case TriangulationStatus::kBehindCamera:
      return "behind_camera";
  }
  return "unknown";
}

std::optional<Eigen::Vector3d> triangulate_dlt(std::span<const View> views) {
  if (views.size() < 2) return std::nullopt;
  Eigen::MatrixXd A(2 * views.size(), 4);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Eigen::Vector3d x = views[i].camera->ray_ideal(views[i].uv_px);
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = views[i].T_camera_world.linear();
    P.col(3) = views[i].T_camera_world.translation();
    Eigen::RowVector4d r0 = x.x() * P.row(2) - P.row(0);
    Eigen::RowVector4d r1 = x.y() * P.row(2) - P.row(1);
    const double n0 = r0.norm(), n1 = r1.norm();
    if (n0 > 0.0) r0 /= n0;
    if (n1 > 0.0) r1 /= n1;
    A.row(2 * i) = r0;
    A.row(2 * i + 1) = r1;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (!X.allFinite() || std::abs(X(3)) < 1e-12 * X.head<3>().norm() || X(3) == 0.0)
    return std::nullopt;
  return Eigen::Vector3d(X.head<3>() / X(3));
}

namespace {

// Normal equations of the point-only reprojection problem at p. Returns false if a view is
// behind its camera.
bool point_normal_equations(std::span<const View> views, const Eigen::Vector3d& p,
                            Eigen::Matrix3d& H, Eigen::Vector3d& g, double& cost,
                            double min_depth) {
  H.setZero();
  g.setZero();
  cost = 0.0;
  bool all_front = true;
  for (const View& v : views) {
    const Eigen::Vector3d p_c = v.T_camera_world * p;
    if (!(p_c.z() > min_depth)) {
      all_front = false;
      continue;
    }
    const Eigen::Vector2d r = v.camera->project_ideal(p_c) - v.uv_px;
    const Eigen::Matrix<double, 2, 3> J =
        projection_jacobian(*v.camera, p_c) * v.T_camera_world.linear();
    H.noalias() += J.transpose() * J;
    g.noalias() += J.transpose() * r;
    cost += r.squaredNorm();
  }
  return all_front;
}

}  // namespace

Triangulation triangulate(std::span<const View> views, const TriangulationOptions& options) {
  Triangulation out;
  for (const View& v : views) {
    if (v.camera == nullptr) throw InvalidArgument("coslam.triangulate: a view without a camera");
    if (!v.uv_px.allFinite() || !v.T_camera_world.matrix().allFinite()) {
      throw InvalidArgument("coslam.triangulate: non-finite observation or camera pose");
    }
  }
  if (views.size() < 2) return out;
  const auto dlt = triangulate_dlt(views);
  if (!dlt) {
    out.status = TriangulationStatus::kDegenerate;
    return out;
  }
  Eigen::Vector3d p = *dlt;
  Eigen::Matrix3d H;
  Eigen::Vector3d g;
  double cost = 0.0;
  bool front = point_normal_equations(views, p, H, g, cost, options.min_depth_m);
  // Gauss–Newton; a step that raises the cost is halved (up to 4 times), then we stop.
  for (int it = 0; it < options.max_iterations && front; ++it) {
    const Eigen::Vector3d step = -H.ldlt().solve(g);
    if (!step.allFinite()) break;
    double scale = 1.0;
    bool accepted = false;
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d q = p + scale * step;
      Eigen::Matrix3d Hq;
      Eigen::Vector3d gq;
      double cq = 0.0;
      if (point_normal_equations(views, q, Hq, gq, cq, options.min_depth_m) && cq <= cost) {
        p = q;
        H = Hq;
        g = gq;
        cost = cq;
        accepted = true;
        break;
      }
      scale *= 0.5;
    }
    out.iterations = it + 1;
    if (!accepted || scale * step.norm() <= 1e-12 * (1.0 + p.norm())) break;
  }
  out.p_world = p;
  // Final fit and cheirality at the refined point.
  front = point_normal_equations(views, p, H, g, cost, options.min_depth_m);
  if (!front) {
    out.status = TriangulationStatus::kBehindCamera;
    return out;
  }
  double max_err = 0.0;
  for (const View& v : views) {
    max_err = std::max(max_err, (v.camera->project_ideal(v.T_camera_world * p) - v.uv_px).norm());
  }
  out.max_error_px = max_err;
  out.rms_px = std::sqrt(cost / (2.0 * static_cast<double>(views.size())));
  out.chi2 = cost / (options.pixel_sigma_px * options.pixel_sigma_px);
  out.parallax_rad = max_parallax_rad(views, p);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(H);
  const double lmin = eig.eigenvalues()(0), lmax = eig.eigenvalues()(2);
  if (!(lmin > 0.0) || !(lmax / lmin < 1e14)) {
    out.status = TriangulationStatus::kDegenerate;
    return out;
  }
  const double s2 = options.pixel_sigma_px * options.pixel_sigma_px;
  out.covariance_m2 = s2 * eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
                      eig.eigenvectors().transpose();
  out.status = TriangulationStatus::kOk;
  return out;
}

double robust_weight(RobustKernel kernel, double r, double k) {
  r = std::abs(r);
  switch (kernel) {
    case RobustKernel::kNone:
      return 1.0;
    case RobustKernel::kHuber:
      return r <= k ? 1.0 : k / r;
    case RobustKernel::kTukey: {
      if (r >= k) return 0.0;
      const double u = r / k;
      return (1.0 - u * u) * (1.0 - u * u);
    }
  }
  return 1.0;
}

void PnpOptions::validate() const {
  OptionChecker c("coslam.pnp");
  c.gt("pixel_sigma_px", pixel_sigma_px, 0.0).finite("pixel_sigma_px", pixel_sigma_px);
  c.gt("ransac_iterations", ransac_iterations, 0)
      .gt("ransac_threshold_px", ransac_threshold_px, 0.0);
  c.gt("ransac_confidence", ransac_confidence, 0.0).lt("ransac_confidence", ransac_confidence, 1.0);
  c.gt("kernel_threshold_sigma", kernel_threshold_sigma, 0.0)
      .ge("max_iterations", max_iterations, 1);
  c.gt("inlier_chi2", inlier_chi2, 0.0).ge("min_inliers", min_inliers, 4);
  c.in("min_prior_inlier_ratio", min_prior_inlier_ratio, 0.0, 1.0);
  c.throw_if_any();
}

namespace {

struct IrlsOutcome {
  Eigen::Isometry3d T;
  int iterations = 0;
  bool ok = false;
};

// IRLS Gauss–Newton over the left perturbation δ = (ω, v) of T_camera_world.
IrlsOutcome irls_pose(std::span<const Eigen::Vector3d> P, std::span<const Eigen::Vector2d> uv,
                      const geometry::CameraModel& K, const PnpOptions& o, Eigen::Isometry3d T,
                      std::span<const double> wts) {
  IrlsOutcome out{T, 0, false};
  const double sigma = o.pixel_sigma_px;
  for (int it = 0; it < o.max_iterations; ++it) {
    // Two Huber iterations first: a redescending kernel needs a start near the basin.
    const RobustKernel kernel =
        (it < 2 && o.kernel == RobustKernel::kTukey) ? RobustKernel::kHuber : o.kernel;
    const double k = kernel == RobustKernel::kHuber && o.kernel == RobustKernel::kTukey
                         ? 1.345
                         : o.kernel_threshold_sigma;
    Matrix6d H = Matrix6d::Zero();
    Vector6d g = Vector6d::Zero();
    int used = 0;
    for (std::size_t i = 0; i < P.size(); ++i) {
      const Eigen::Vector3d p_c = T * P[i];
      if (!(p_c.z() > 1e-6)) continue;
      const Eigen::Vector2d r = K.project_ideal(p_c) - uv[i];
      const double wi = wts.empty() ? 1.0 : wts[i];
      const double w = wi * robust_weight(kernel, r.norm() * std::sqrt(wi) / sigma, k);
      if (w <= 0.0) continue;
      Eigen::Matrix<double, 3, 6> dp;
      dp.leftCols<3>() = -skew(p_c);
      dp.rightCols<3>().setIdentity();
      const Eigen::Matrix<double, 2, 6> J = projection_jacobian(K, p_c) * dp;
      H.noalias() += w * J.transpose() * J;
      g.noalias() += w * J.transpose() * r;
      ++used;
    }
    if (used < 3) return out;
    const Vector6d delta = -H.ldlt().solve(g);
    if (!delta.allFinite()) return out;
    T = perturb_left(T, delta);
    out.iterations = it + 1;
    if (delta.norm() < 1e-10) break;
  }
  out.T = T;
  out.ok = true;
  return out;
}

struct InlierStats {
  std::vector<std::uint8_t> mask;
  int count = 0;
  double rms_px = 0.0;
};

InlierStats count_inliers(std::span<const Eigen::Vector3d> P, std::span<const Eigen::Vector2d> uv,
                          const geometry::CameraModel& K, const Eigen::Isometry3d& T, double sigma,
                          double gate_chi2, std::span<const double> wts) {
  InlierStats s;
  s.mask.assign(P.size(), 0);
  double sum = 0.0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Eigen::Vector3d p_c = T * P[i];
    if (!(p_c.z() > 1e-6)) continue;
    const double e2 = (K.project_ideal(p_c) - uv[i]).squaredNorm();
    const double wi = wts.empty() ? 1.0 : wts[i];
    if (e2 * wi / (sigma * sigma) <= gate_chi2) {
      s.mask[i] = 1;
      ++s.count;
      sum += e2;
    }
  }
  s.rms_px = s.count > 0 ? std::sqrt(sum / (2.0 * s.count)) : 0.0;
  return s;
}

std::optional<Eigen::Isometry3d> ransac_pose(std::span<const Eigen::Vector3d> P,
                                             std::span<const Eigen::Vector2d> uv,
                                             const geometry::CameraModel& K, const PnpOptions& o) {
  std::vector<cv::Point3d> obj(P.size());
  std::vector<cv::Point2d> img(P.size());
  for (std::size_t i = 0; i < P.size(); ++i) {
    obj[i] = {P[i].x(), P[i].y(), P[i].z()};
    img[i] = {uv[i].x(), uv[i].y()};
  }
  const cv::Matx33d Kcv(K.fx_px(), 0, K.cx_px(), 0, K.fy_px(), K.cy_px(), 0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int> inl;
  bool ok = false;
  try {
    ok = cv::solvePnPRansac(obj, img, Kcv, cv::noArray(), rvec, tvec, false, o.ransac_iterations,
                            static_cast<float>(o.ransac_threshold_px), o.ransac_confidence, inl,
                            cv::SOLVEPNP_EPNP);
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  if (!ok || rvec.empty()) return std::nullopt;
  const Eigen::Vector3d w(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3_exp(w);
  T.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  if (!T.matrix().allFinite()) return std::nullopt;
  return T;
}

}  // namespace

PnpResult solve_pnp(std::span<const Eigen::Vector3d> p_world,
                    std::span<const Eigen::Vector2d> uv_px, const geometry::CameraModel& K,
                    const PnpOptions& o, const std::optional<Eigen::Isometry3d>& prior,
                    std::span<const double> wts) {
  if (!wts.empty() && wts.size() != p_world.size()) {
    throw InvalidArgument("coslam.solve_pnp: " + std::to_string(wts.size()) + " weights for " +
                          std::to_string(p_world.size()) + " points");
  }
  for (double w : wts) {
    if (!(w > 0.0 && w <= 1.0))
      throw InvalidArgument("coslam.solve_pnp: weights must be in (0, 1]");
  }
  if (p_world.size() != uv_px.size()) {
    throw InvalidArgument("coslam.solve_pnp: " + std::to_string(p_world.size()) + " points but " +
                          std::to_string(uv_px.size()) + " observations");
  }
  for (std::size_t i = 0; i < p_world.size(); ++i) {
    if (!p_world[i].allFinite() || !uv_px[i].allFinite()) {
      throw InvalidArgument("coslam.solve_pnp: correspondence " + std::to_string(i) +
                            " is not finite");
    }
  }
  if (prior && !prior->matrix().allFinite())
    throw InvalidArgument("coslam.solve_pnp: prior pose is not finite");
  PnpResult res;
  const int n = static_cast<int>(p_world.size());
  if (n < std::max(o.min_inliers, 4)) {
    res.failure =
        "too few points: " + std::to_string(n) + " < " + std::to_string(std::max(o.min_inliers, 4));
    return res;
  }
  const double sigma = o.pixel_sigma_px;
  std::optional<Eigen::Isometry3d> T;
  InlierStats stats;
  if (prior) {
    const IrlsOutcome r = irls_pose(p_world, uv_px, K, o, *prior, wts);
    if (r.ok) {
      stats = count_inliers(p_world, uv_px, K, r.T, sigma, o.inlier_chi2, wts);
      res.iterations = r.iterations;
      if (stats.count >= o.min_inliers && stats.count >= o.min_prior_inlier_ratio * n) T = r.T;
    }
  }
  if (!T && o.use_ransac) {
    const auto seed = ransac_pose(p_world, uv_px, K, o);
    if (seed) {
      res.used_ransac = true;
      const IrlsOutcome r = irls_pose(p_world, uv_px, K, o, *seed, wts);
      if (r.ok) {
        const InlierStats s = count_inliers(p_world, uv_px, K, r.T, sigma, o.inlier_chi2, wts);
        res.iterations = r.iterations;
        if (!T || s.count > stats.count) {
          T = r.T;
          stats = s;
        }
      }
    }
  }
  if (!T) {
    res.failure = prior ? "no pose: refinement from the prior and RANSAC both failed"
                        : "no pose: RANSAC failed";
    return res;
  }
  // Final Gauss–Newton polish over the inliers only (no kernel), then the covariance there.
  {
    std::vector<Eigen::Vector3d> Pi;
    std::vector<Eigen::Vector2d> ui;
    std::vector<double> wi;
    for (int i = 0; i < n; ++i) {
      if (stats.mask[static_cast<std::size_t>(i)]) {
        Pi.push_back(p_world[static_cast<std::size_t>(i)]);
        ui.push_back(uv_px[static_cast<std::size_t>(i)]);
        if (!wts.empty()) wi.push_back(wts[static_cast<std::size_t>(i)]);
      }
    }
    if (static_cast<int>(Pi.size()) >= 4) {
      PnpOptions plain = o;
      plain.kernel = RobustKernel::kNone;
      plain.max_iterations = 3;
      const IrlsOutcome r = irls_pose(Pi, ui, K, plain, *T, wi);
      if (r.ok) {
        const InlierStats s = count_inliers(p_world, uv_px, K, r.T, sigma, o.inlier_chi2, wts);
        if (s.count >= stats.count) {
          T = r.T;
          stats = s;
        }
      }
    }
  }
  res.T_camera_world = *T;
  res.inliers = stats.mask;
  res.num_inliers = stats.count;
  res.rms_px = stats.rms_px;
  if (stats.count < o.min_inliers) {
    res.failure =
        "too few inliers: " + std::to_string(stats.count) + " < " + std::to_string(o.min_inliers);
    return res;
  }
  Matrix6d H = Matrix6d::Zero();
  for (int i = 0; i < n; ++i) {
    if (!stats.mask[static_cast<std::size_t>(i)]) continue;
    const Eigen::Vector3d p_c = *T * p_world[static_cast<std::size_t>(i)];
    Eigen::Matrix<double, 3, 6> dp;
    dp.leftCols<3>() = -skew(p_c);
    dp.rightCols<3>().setIdentity();
    const Eigen::Matrix<double, 2, 6> J = projection_jacobian(K, p_c) * dp;
    H.noalias() += (wts.empty() ? 1.0 : wts[static_cast<std::size_t>(i)]) * J.transpose() * J;
  }
  const Eigen::FullPivLU<Matrix6d> lu(H);
  if (!lu.isInvertible()) {
    res.failure = "degenerate geometry: pose information matrix is singular";
    return res;
  }
  const Matrix6d cov_delta = sigma * sigma * lu.inverse();
  // δ = (ω, v) left perturbation of T_camera_world → (δp, δθ) of T_world_camera:
  // δp = −R_wc·v, δθ = −R_wc·ω (first order).
  const Eigen::Matrix3d R_wc = T->linear().transpose();
  Matrix6d J = Matrix6d::Zero();
  J.block<3, 3>(0, 3) = -R_wc;
  J.block<3, 3>(3, 0) = -R_wc;
  res.covariance = J * cov_delta * J.transpose();
  res.ok = true;
  return res;
}

RotationFit fit_rotation(std::span<const Eigen::Vector3d> b0, std::span<const Eigen::Vector3d> b1,
                         double gate_rad, int iterations) {
  if (b0.size() != b1.size()) {
    throw InvalidArgument("coslam.fit_rotation: " + std::to_string(b0.size()) + " bearings then, " +
                          std::to_string(b1.size()) + " now");
  }
  if (b0.size() < 2)
    throw InvalidArgument("coslam.fit_rotation: needs 2 or more bearings, got " +
                          std::to_string(b0.size()));
  if (!(gate_rad > 0.0) || iterations < 1)
    throw InvalidArgument("coslam.fit_rotation: gate_rad and iterations must be positive");
  for (std::size_t i = 0; i < b0.size(); ++i) {
    if (!b0[i].allFinite() || !b1[i].allFinite() || !(b0[i].norm() > 0.0) || !(b1[i].norm() > 0.0))
      throw InvalidArgument("coslam.fit_rotation: bearing " + std::to_string(i) +
                            " is not finite and non-zero");
  }
  const std::size_t n = b0.size();
  std::vector<Eigen::Vector3d> u0(n), u1(n);
  for (std::size_t i = 0; i < n; ++i) {
    u0[i] = b0[i].normalized();
    u1[i] = b1[i].normalized();
  }
  // Kabsch: the rotation maximising Σ u1ᵀ·R·u0 over the chosen tracks.
  const auto kabsch = [&](const std::vector<std::size_t>& idx) {
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (std::size_t i : idx) M += u1[i] * u0[i].transpose();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
    return Eigen::Matrix3d(svd.matrixU() * D * svd.matrixV().transpose());
  };
  const auto within = [&](const Eigen::Matrix3d& R) {
    std::vector<std::size_t> in;
    for (std::size_t i = 0; i < n; ++i)
      if ((u1[i] - R * u0[i]).norm() < gate_rad) in.push_back(i);
    return in;
  };
  std::uint64_t state = 0x9e3779b97f4a7c15ULL;  // a 64-bit LCG (Knuth's MMIX constants)
  const auto pick = [&]() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<std::size_t>((state >> 33) % n);
  };
  RotationFit fit;  // R = identity: the first hypothesis
  std::vector<std::size_t> best = within(fit.R);
  for (int k = 0; k < iterations; ++k) {
    const std::size_t i = pick(), j = pick();
    if (i == j) continue;
    const Eigen::Matrix3d R = kabsch({i, j});
    std::vector<std::size_t> in = within(R);
    if (in.size() > best.size()) {
      best = std::move(in);
      fit.R = R;
    }
  }
  // Refitted on its inliers when that explains at least as many.
  if (best.size() >= 2) {
    const Eigen::Matrix3d R = kabsch(best);
    if (within(R).size() >= best.size()) fit.R = R;
  }
  fit.residual_rad.resize(n);
  std::size_t explained = 0;
  for (std::size_t i = 0; i < n; ++i) {
    fit.residual_rad[i] = (u1[i] - fit.R * u0[i]).norm();
    explained += fit.residual_rad[i] < gate_rad ? 1 : 0;
  }
  fit.explained_share = static_cast<double>(explained) / static_cast<double>(n);
  std::vector<double> r = fit.residual_rad;
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(n / 2), r.end());
  fit.median_residual_rad = r[n / 2];
  return fit;
}

Eigen::Isometry3d Similarity3::apply_to_pose(const Eigen::Isometry3d& T_src_camera) const {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = R * T_src_camera.linear();
  out.translation() = apply(T_src_camera.translation());
  return out;
}

Similarity3 Similarity3::inverse() const {
  Similarity3 inv;
  inv.scale = 1.0 / scale;
  inv.R = R.transpose();
  inv.t = -(inv.scale * (inv.R * t));
  return inv;
}

SimilarityFit fit_similarity(std::span<const Eigen::Vector3d> src,
                             std::span<const Eigen::Vector3d> dst) {
  if (src.size() != dst.size()) {
    throw InvalidArgument("coslam.fit_similarity: " + std::to_string(src.size()) + " source but " +
                          std::to_string(dst.size()) + " destination points");
  }
  if (src.size() < 3) throw InvalidArgument("coslam.fit_similarity: needs at least 3 point pairs");
  const auto n = static_cast<Eigen::Index>(src.size());
  Eigen::Matrix3Xd S(3, n), D(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!src[k].allFinite() || !dst[k].allFinite()) {
      throw InvalidArgument("coslam.fit_similarity: pair " + std::to_string(i) + " is not finite");
    }
    S.col(i) = src[k];
    D.col(i) = dst[k];
  }
  const Eigen::Matrix3Xd Sc = S.colwise() - S.rowwise().mean();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(Sc * Sc.transpose());
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv(0) > 0.0) || sv(1) < 1e-10 * sv(0)) {
    throw InvalidArgument("coslam.fit_similarity: source points are collinear (or coincident)");
  }
  const Eigen::Matrix4d M = Eigen::umeyama(S, D, true);
  SimilarityFit fit;
  const Eigen::Matrix3d sR = M.topLeftCorner<3, 3>();
  fit.transform.scale = std::cbrt(sR.determinant());
  fit.transform.R = sR / fit.transform.scale;
  fit.transform.t = M.topRightCorner<3, 1>();
  double sum = 0.0;
  fit.residuals.resize(src.size());
  for (std::size_t i = 0; i < src.size(); ++i) {
    const double r = (fit.transform.apply(src[i]) - dst[i]).norm();
    fit.residuals[i] = r;
    sum += r * r;
    fit.max_residual = std::max(fit.max_residual, r);
  }
  fit.rms = std::sqrt(sum / static_cast<double>(src.size()));
  return fit;
}

double regularized_gamma_p(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0))
    throw InvalidArgument("coslam.regularized_gamma_p: needs a > 0 and x >= 0");
  if (x == 0.0) return 0.0;
  const double gln = std::lgamma(a);
  if (x < a + 1.0) {
    // Series: P = e^{-x} x^a / Γ(a) Σ x^n / (a (a+1) … (a+n)).
    double ap = a, sum = 1.0 / a, del = sum;
    for (int n = 0; n < 1000; ++n) {
      ap += 1.0;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-15) break;
    }
    return sum * std::exp(-x + a * std::log(x) - gln);
  }
  // Continued fraction for Q (modified Lentz), P = 1 − Q.
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return 1.0 - std::exp(-x + a * std::log(x) - gln) * h;
}

double chi2_quantile(int dof, double p) {
  if (dof < 1)
    throw InvalidArgument("coslam.chi2_quantile: dof = " + std::to_string(dof) + ": must be >= 1");
  if (!(p > 0.0 && p < 1.0)) throw InvalidArgument("coslam.chi2_quantile: p must be in (0, 1)");
  const double a = 0.5 * dof;
  double lo = 0.0, hi = std::max(1.0, 2.0 * dof);
  while (regularized_gamma_p(a, 0.5 * hi) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (regularized_gamma_p(a, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace encircle::coslam
