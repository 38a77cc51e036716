#pragma once
/// @file
/// The feature_tracker evaluator's FrameTruth for a rendered simulation frame: a track's birth
/// pixel is lifted to the 3D surface point the renderer drew there, and in every later frame that
/// point is projected with the depth test of the renderer (sim_camera::Renderer::project).
///
/// Surface ids (SurfacePoint::surface) and coordinates (u, v, w):
///  - kSurfaceStatic (room): world x, y, z, m;
///  - kSurfaceTarget: the target's body frame (x along its heading, y left, z up), m, so the
///    point moves with the target;
///  - kSurfaceMarker: world, m (the boards stand still);
///  - kSurfaceRobotBase + i: the body frame of FrameInputs::other_robots[i], m.
/// The label image given to the evaluator marks only the moving objects (target, robots), so its
/// "near a boundary" means near the boundary of a moving occluder (seed 000 Fig. 3: false tracks
/// gather on the target's boundary), not near a static marker board's edge.
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "encircle/feature_tracker/evaluation.hpp"
#include "encircle/sim_camera/renderer.hpp"

namespace encircle::tracker_eval {

inline constexpr int kSurfaceStatic = 0;
inline constexpr int kSurfaceTarget = 1;
inline constexpr int kSurfaceMarker = 2;
inline constexpr int kSurfaceRobotBase = 3;

/// True for surfaces that move (the target, the robots).
inline bool is_dynamic_surface(int surface) {
  return surface == kSurfaceTarget || surface >= kSurfaceRobotBase;
}

/// Ground truth of one rendered frame. Keeps references to the renderer, the frame and the
/// inputs: all must outlive this object and the FrameTruth it hands out.
class RenderedTruth {
 public:
  /// Builds the moving-object label image and its boundary distance (once per frame).
  /// Throws encircle::InvalidArgument when the frame was dropped (no buffers).
  RenderedTruth(const sim_camera::Renderer& renderer, const sim_camera::RenderedFrame& frame,
                const sim_camera::FrameInputs& inputs);

  /// The surface point drawn through pixel (x, y) (exact ray cast against the frame's surfaces,
  /// sub-pixel); nullopt where nothing was hit or the pixel is outside the image.
  std::optional<feature_tracker::SurfacePoint> lift(cv::Point2d pixel) const;
  /// Image of a surface point in this frame, visible when it passes the renderer's depth test;
  /// nullopt when it is behind the camera or its object is not in the frame.
  std::optional<feature_tracker::Projection> project(const feature_tracker::SurfacePoint& p) const;
  /// The surface point in world coordinates in this frame; nullopt as for project().
  std::optional<Eigen::Vector3d> to_world(const feature_tracker::SurfacePoint& p) const;

  /// lift / project bound to this object, labels = moving_labels().
  feature_tracker::FrameTruth frame_truth() const;

  /// CV_8UC1: 0 on static surfaces (room, markers) and where nothing was drawn, 1 on the target,
  /// 3 on another robot (sim_camera::PixelLabel values).
  const cv::Mat& moving_labels() const { return moving_labels_; }
  /// CV_32FC1: px from each pixel to the nearest boundary of moving_labels() (infinite if none).
  const cv::Mat& moving_boundary_distance_px() const { return boundary_distance_px_; }
  /// True when pixel (x, y) (rounded, clamped) is on a moving object or within band_px of the
  /// boundary of one.
  bool near_moving_object(cv::Point2d pixel, double band_px) const;
  /// Pixels on which the target was drawn.
  int target_pixel_count() const { return target_pixels_; }

 private:
  const sim_camera::Renderer* renderer_;
  const sim_camera::RenderedFrame* frame_;
  const sim_camera::FrameInputs* inputs_;
  cv::Mat moving_labels_;
  cv::Mat boundary_distance_px_;
  int target_pixels_ = 0;
};

}  // namespace encircle::tracker_eval
