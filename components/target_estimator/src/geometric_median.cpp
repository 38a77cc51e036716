#include "encircle/target_estimator/geometric_median.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "encircle/core/check.hpp"

namespace encircle::target_estimator {

void GeometricMedianOptions::validate() const {
  OptionChecker c("geometric_median");
  c.ge("max_iterations", max_iterations, 1);
  c.gt("tolerance_m", tolerance_m, 0.0).finite("tolerance_m", tolerance_m);
  c.gt("coincidence_tolerance_m", coincidence_tolerance_m, 0.0)
      .finite("coincidence_tolerance_m", coincidence_tolerance_m);
  c.throw_if_any();
}

namespace {

// η (points within `tol` of y) and ‖Σ_{others} (x_i − y)/‖x_i − y‖‖ at y.
struct PullAt {
  double coincident = 0.0;
  double pull = 0.0;
};
PullAt pull_at(std::span<const Eigen::Vector3d> points, const Eigen::Vector3d& y, double tol) {
  PullAt out;
  Eigen::Vector3d pull = Eigen::Vector3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d diff = p - y;
    const double dist = diff.norm();
    if (dist <= tol) {
      out.coincident += 1.0;
    } else {
      pull += diff / dist;
    }
  }
  out.pull = pull.norm();
  return out;
}

}  // namespace

double sum_of_distances(std::span<const Eigen::Vector3d> points, const Eigen::Vector3d& y) {
  double s = 0.0;
  for (const auto& p : points) s += (p - y).norm();
  return s;
}

GeometricMedianResult geometric_median(std::span<const Eigen::Vector3d> points,
                                       const GeometricMedianOptions& options) {
  options.validate();
  if (points.empty()) throw InvalidArgument("geometric_median: points is empty");
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw InvalidArgument("geometric_median: points[" + std::to_string(i) +
                            "] is not finite (filter NaN/inf before calling)");
    }
    centroid += points[i];
  }
  centroid /= static_cast<double>(points.size());

  GeometricMedianResult out;
  Eigen::Vector3d y = centroid;
  std::size_t last_checked = points.size();  // data point last tested for optimality
  for (int it = 0; it < options.max_iterations; ++it) {
    out.iterations = it + 1;
    double coincident = 0.0;  // η: data points sitting on y
    double inv_sum = 0.0;     // Σ 1/‖x_i − y‖ over the others
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();  // Σ x_i/‖x_i − y‖
    Eigen::Vector3d pull = Eigen::Vector3d::Zero();      // Σ (x_i − y)/‖x_i − y‖
    std::size_t nearest = 0;
    double nearest_dist = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d diff = points[i] - y;
      const double dist = diff.norm();
      if (dist <= options.coincidence_tolerance_m) {
        coincident += 1.0;
        continue;
      }
      if (dist < nearest_dist) {
        nearest_dist = dist;
        nearest = i;
      }
      const double w = 1.0 / dist;
      inv_sum += w;
      weighted += w * points[i];
      pull += w * diff;
    }
    if (inv_sum == 0.0) {  // every point coincides with y: y is the median
      out.converged = true;
      break;
    }
    if (coincident > 0.0 && pull.norm() <= coincident) {  // optimality on a data point (Vardi–Zhang)
      out.converged = true;
      break;
    }
    // Weiszfeld converges only linearly (ratio r/η per step) to a median that is a data point, which
    // can take thousands of steps: test the nearest data point directly once per new candidate.
    if (coincident == 0.0 && nearest != last_checked) {
      last_checked = nearest;
      const PullAt at = pull_at(points, points[nearest], options.coincidence_tolerance_m);
      if (at.pull <= at.coincident) {
        y = points[nearest];
        out.converged = true;
        break;
      }
    }
    const Eigen::Vector3d t = weighted / inv_sum;  // plain Weiszfeld step
    Eigen::Vector3d next = t;
    if (coincident > 0.0) {
      const double g = coincident / pull.norm();  // in (0, 1): the optimality test failed above
      next = (1.0 - g) * t + g * y;
    }
    const double step = (next - y).norm();
    y = next;
    if (step < options.tolerance_m) {
      out.converged = true;
      break;
    }
  }
  out.median = y;
  out.sum_of_distances = sum_of_distances(points, y);
  return out;
}

}  // namespace encircle::target_estimator
