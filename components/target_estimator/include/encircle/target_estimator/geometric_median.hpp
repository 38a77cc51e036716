#pragma once
/// @file
/// Geometric median (spatial median, Fermat–Weber point) of a 3D point set: the point y that
/// minimises Σ‖x_i − y‖. seed 000 §III-A.3 uses it as the target position from the dynamic points
/// (the SFU code used the medoid, the data point with the smallest summed distance).
///
/// Algorithm: Weiszfeld's iteration with the Vardi–Zhang (2000) modification, which is what keeps
/// it correct when an iterate lands exactly on a data point (plain Weiszfeld divides by zero there,
/// or stalls on a data point that is not the median). With η = the number of data points that
/// coincide with the iterate y (‖x_i − y‖ ≤ coincidence_tolerance_m) and the others weighted by
/// 1/‖x_i − y‖:
///   T(y) = Σ_{x_i≠y} x_i/‖x_i − y‖ / Σ_{x_i≠y} 1/‖x_i − y‖     (the Weiszfeld step)
///   r(y) = ‖Σ_{x_i≠y} (x_i − y)/‖x_i − y‖‖                    (the pull of the other points)
///   y⁺   = max(0, 1 − η/r)·T(y) + min(1, η/r)·y
/// If η > 0 and r ≤ η, y is the median (the optimality condition of a data point) and the
/// iteration stops there. With η = 0 this is plain Weiszfeld. The sum of distances decreases
/// monotonically and the iteration converges to the (unique, unless the points are collinear)
/// median from any start; it starts at the centroid. Convergence to a median that is a data point
/// is only linear (ratio r/η per step, thousands of steps when r ≈ η), so each iteration also tests
/// the optimality condition at the nearest data point (once per new nearest point, O(n)) and
/// returns that point exactly when it holds.
#include <Eigen/Core>
#include <span>

namespace encircle::target_estimator {

/// Options of geometric_median().
struct GeometricMedianOptions {
  int max_iterations = 200;               ///< cap on Weiszfeld iterations
  double tolerance_m = 1e-7;              ///< stop when an iteration moves less than this, m
  double coincidence_tolerance_m = 1e-12; ///< a data point closer than this to y coincides with y, m

  /// Throws InvalidArgument naming the broken field.
  void validate() const;
};

/// Result of geometric_median().
struct GeometricMedianResult {
  Eigen::Vector3d median = Eigen::Vector3d::Zero();  ///< the geometric median (same frame/units as the input)
  int iterations = 0;                                ///< iterations run
  bool converged = false;                            ///< moved less than tolerance_m, or the optimality test held on a data point
  double sum_of_distances = 0.0;                     ///< Σ‖x_i − median‖ (same units as the input)
};

/// Geometric median of `points` (Weiszfeld with the Vardi–Zhang modification, see the file brief).
/// Throws InvalidArgument if `points` is empty or holds a non-finite coordinate (the caller
/// filters NaN/inf points first; the target estimator counts them).
GeometricMedianResult geometric_median(std::span<const Eigen::Vector3d> points,
                                       const GeometricMedianOptions& options = {});

/// Σ‖x_i − y‖, the objective the geometric median minimises.
double sum_of_distances(std::span<const Eigen::Vector3d> points, const Eigen::Vector3d& y);

}  // namespace encircle::target_estimator
