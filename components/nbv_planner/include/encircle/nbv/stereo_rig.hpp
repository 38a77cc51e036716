#pragma once
/// @file
/// The planner's RigModel on the stereo core (components/stereo — the one triangulation and
/// covariance model of the project): Σ(q) and ∂Σ/∂q_k from stereo::relative_covariance_derivatives
/// with the detection noise of each target's kind, and visibility from stereo::project into both
/// rectified images with a margin. The planner predicts the covariance of views it has not taken
/// with the same model the triangulation gives the views it has. The pair's geometry is
/// geometry::RectifiedStereo (what a geometry::StereoPair's rectified() gives).
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "encircle/geometry/stereo_pair.hpp"
#include "encircle/nbv/nbv.hpp"
#include "encircle/stereo/covariance.hpp"

namespace encircle::nbv {

/// A rectified stereo pair (f, cx, cy, size, baseline: geometry::RectifiedStereo) as the planner
/// needs it, with its covariance model.
struct StereoRig : geometry::RectifiedStereo {
  double margin_px = 20.0;  ///< a target counts as in view this far inside both images
  stereo::CovarianceModel covariance;
  /// Detection noise per kind (stereo::TargetKind as uint8); kinds not listed have none.
  std::map<std::uint8_t, stereo::DetectionNoise> detection;

  /// The isotropic pose covariance of the model in the rig frame.
  stereo::PoseCovariance pose_covariance() const { return covariance.pose_covariance(); }
  /// Throws encircle::InvalidArgument naming every broken rule (scope "stereo_rig").
  void validate() const;
  /// True when q (rig frame) projects into both rectified images, margin_px inside the edges.
  bool in_view(const Eigen::Vector3d& q_rig_m) const;
};

/// The RigModel of a stereo rig (copies the rig).
RigModel stereo_rig_model(const StereoRig& rig);

/// The look yaw from c (world) that centres the targets in the rectified pair's columns: the
/// leftmost right-image column and the rightmost left-image column equally far from their edges
/// (bisection within ±0.5 rad of centring_yaw; columns grow with the yaw). Unlike the middle of
/// the bearings (centring_yaw) it counts the disparity of near targets and the tangent of wide
/// angles, which decide whether a wide group fits. centring_yaw when a target is behind the rig
/// at an end of the interval, or the columns do not change sign across it.
double image_centring_yaw(const StereoRig& rig, const std::vector<PlannedTarget>& targets,
                          const Eigen::Vector3d& c_world);

}  // namespace encircle::nbv
