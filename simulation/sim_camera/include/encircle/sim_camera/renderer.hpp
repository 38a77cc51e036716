#pragma once
/// @file
/// The simulated camera (seed 000 §III-A.1, §IV): renders a Scene through a pinhole camera by one
/// homography warp per textured plane (exact and cheap), with a z-buffer of analytic inverse
/// depth, per-pixel ground truth (label, depth along the optical axis) and the realism knobs of a
/// real robot camera (sensor noise, exposure drift, motion blur, JPEG, frame drops, stamp jitter).
///
/// Threading: a Renderer owns scratch buffers, so one thread per Renderer; several Renderers may
/// share one Scene. Deterministic: a frame depends only on (options, seed, scene, pose, inputs,
/// time): the per-frame random stream is seeded from (seed, t), not from the call history.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/sim_camera/scene.hpp"

namespace encircle::sim_camera {

/// Renderer options. Realism knobs are off by default except mild sensor noise.
struct RendererOptions {
  /// The camera as calibrated, lens distortion included (any ROS model); what camera_info
  /// publishes. Default: 640×480, fx = fy = 643 px, c = (319.5, 239.5), no distortion.
  geometry::CameraModel camera;
  bool colour = true;             ///< BGR8 output (grey texture × per-material tint), else MONO8
  double near_plane_m = 0.02;     ///< surfaces are clipped at this depth (in 3D, before projecting)
  double texture_lod_bias = 0.5;  ///< mip level = floor(log2(texels per pixel) + bias)
  double noise_sigma_dn = 1.5;    ///< Gaussian sensor noise, grey levels (0 = off, max 25)
  double exposure_gain_amplitude = 0.0;       ///< gain(t) = 1 + a·sin(2πt/T + φ), fraction
  double exposure_offset_amplitude_dn = 0.0;  ///< offset(t) = b·sin(2πt/(φ_g·T) + φ'), grey levels
  double exposure_period_s = 20.0;            ///< T above (the offset's period is 1.618·T)
  double exposure_time_s = 0.0;         ///< motion blur: image motion during this time (0 = off)
  double max_blur_px = 40.0;            ///< cap on the blur length
  double psf_sigma_px = 0.0;            ///< optical blur (Gaussian), px (0 = off)
  int jpeg_quality = 90;                ///< encode(): cv::IMWRITE_JPEG_QUALITY, 1..100
  double frame_drop_probability = 0.0;  ///< a frame is dropped (not rendered) with this probability
  double timestamp_jitter_sigma_s = 0.0;  ///< reported stamp = capture time + N(0, σ²)
  std::uint64_t seed = 1;                 ///< seed of every random draw (give each camera its own)

  /// Throws InvalidArgument naming every broken rule ("sim_camera.renderer.jpeg_quality = 0: ...").
  void validate() const;
};

/// Camera exposure at one instant: image = gain · radiance + offset.
struct Exposure {
  double gain = 1.0;
  double offset_dn = 0.0;
};

/// Whether a frame is dropped and the stamp it reports; a pure function of (seed, time).
struct FrameTiming {
  bool dropped = false;
  Time stamp;  ///< capture time + jitter
};

/// Numbers that describe how a frame was made.
struct RenderDiagnostics {
  int surfaces_considered = 0;
  int surfaces_drawn = 0;           ///< surfaces that covered at least one pixel
  std::int64_t pixels_warped = 0;   ///< sum of the warped ROI areas (cost indicator)
  double blur_length_px = 0.0;      ///< motion blur applied (0 = none)
  double blur_direction_rad = 0.0;  ///< direction of the mean image motion, atan2(dv, du)
  Exposure exposure;
  double rasterise_ms = 0.0;  ///< CPU time of the calling thread: warps and z-buffer
  double geometry_ms = 0.0;   ///< CPU time: labels, depth, surface indices
  double shade_ms = 0.0;      ///< CPU time: colour, exposure, blur, noise
};

/// One rendered frame with its ground truth.
struct RenderedFrame {
  Time capture_time;     ///< the instant the image shows (mid-exposure)
  Time stamp;            ///< the stamp a real camera would report (capture time + jitter)
  bool dropped = false;  ///< dropped frames carry no images
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  cv::Mat image;          ///< CV_8UC3 BGR or CV_8UC1, the camera size
  cv::Mat labels;         ///< CV_8UC1 PixelLabel per pixel (kBall where a ball covers half of it)
  cv::Mat depth_m;        ///< CV_32FC1 depth along the optical axis, m; 0 where nothing was hit
                          ///< (a ball's nearest depth where it covers half of the pixel)
  cv::Mat surface_index;  ///< CV_16UC1 index into `surfaces` (65535 where nothing was hit); under
                          ///< a ball: the planar surface behind it
  std::vector<Surface> surfaces;  ///< the surfaces the frame was rendered from (static + dynamic)
  RenderDiagnostics diagnostics;
};

/// Ground truth of one pixel, read from a frame's buffers.
struct PixelTruth {
  bool hit = false;  ///< false where no surface was drawn
  PixelLabel label = PixelLabel::kBackground;
  double depth_m = 0.0;  ///< along the optical axis
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  int surface_index = -1;  ///< index into RenderedFrame::surfaces
};

/// Where a world point appears in a frame.
struct ProjectedPoint {
  bool in_front = false;  ///< depth > near plane
  bool in_image = false;  ///< projects inside the image
  bool visible = false;   ///< in the image and not hidden (depth-buffer test)
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();  ///< distorted pixel coordinates
  double depth_m = 0.0;                             ///< the point's depth along the optical axis
  PixelLabel label = PixelLabel::kBackground;       ///< label at the nearest pixel (if in image)
};

/// The simulated camera.
class Renderer {
 public:
  /// Keeps a reference to `scene` (which must outlive the renderer). Validates the options.
  Renderer(const Scene& scene, RendererOptions options);

  /// Renders the view from T_world_camera (camera optical frame -> world; see
  /// geometry::camera_pose_in_world) at time t. A dropped frame (frame_drop_probability) is not
  /// rendered: its `dropped` is true and its images are empty. Throws InvalidArgument on a
  /// non-finite or non-rigid pose or non-finite inputs.
  RenderedFrame render(const Eigen::Isometry3d& T_world_camera, const FrameInputs& inputs, Time t);

  /// Encodes the frame's image as JPEG at options().jpeg_quality.
  std::vector<std::uint8_t> encode(const RenderedFrame& frame) const;

  /// Drop decision and reported stamp of the frame at time t (what render() will use).
  FrameTiming frame_timing(Time t) const;
  /// Gain and offset at time t (what render() will use).
  Exposure exposure_at(Time t) const;

  /// Pixel coordinates of a point given in the optical frame, with distortion; nullopt when
  /// it is not in front of the near plane.
  std::optional<Eigen::Vector2d> project_camera_point(const Eigen::Vector3d& p_camera) const;
  /// Ray (optical frame) through the (distorted) pixel coordinates, scaled to z = 1 so that
  /// depth · ray is the 3D point.
  Eigen::Vector3d pixel_ray(double u_px, double v_px) const;

  /// Projection of a world point into the frame, with a visibility test against its depth
  /// buffer: visible when the point is no deeper than the deepest of the 2×2 pixels around it
  /// plus max(depth_tolerance_m, depth_tolerance_rel · depth).
  ProjectedPoint project(const RenderedFrame& frame, const Eigen::Vector3d& p_world,
                         double depth_tolerance_m = 0.01, double depth_tolerance_rel = 0.01) const;
  /// Label, depth and world point of pixel (u, v) from the frame's buffers.
  PixelTruth pixel_truth(const RenderedFrame& frame, int u_px, int v_px) const;
  /// Exact ground truth through any (sub)pixel: casts the pixel's ray against the frame's
  /// surfaces (no rasterisation involved). nullopt when nothing is hit beyond the near plane.
  std::optional<SurfaceHit> raycast(const RenderedFrame& frame, double u_px, double v_px) const;

  /// The camera model (what rt/<r>/camera/camera_info carries: dds::to_camera_info).
  const geometry::CameraModel& camera() const { return options_.camera; }
  /// K as a 3×3 matrix (CV_64F).
  cv::Matx33d camera_matrix() const;
  const RendererOptions& options() const { return options_; }
  const Scene& scene() const { return *scene_; }

 private:
  void rasterise(const Eigen::Isometry3d& T_world_camera, const std::vector<Surface>& surfaces,
                 RenderDiagnostics& diag);
  void finish_geometry(RenderedFrame& frame);
  void shade(RenderedFrame& frame, const FrameInputs& inputs, std::uint64_t noise_seed);
  void draw_balls(RenderedFrame& frame, const Exposure& exposure);
  std::uint64_t frame_seed(Time t) const;

  const Scene* scene_;
  RendererOptions options_;
  bool distorted_ = false;
  geometry::CameraModel canvas_camera_;    // ideal pinhole of the raster (larger when distorted)
  cv::Mat distort_map_x_, distort_map_y_;  // output pixel -> canvas pixel (CV_32FC1)
  std::vector<std::int16_t> noise_q8_;     // σ·N(0, 1) samples in 8.8 fixed point, exact moments
  double gain_phase_rad_ = 0.0;
  double offset_phase_rad_ = 0.0;
  // Scratch buffers (canvas size).
  cv::Mat grey_, inv_depth_, surface_index_, warp_buf_;
  std::vector<int> row_lo_, row_hi_;  // per canvas row: the current polygon's pixel span
  std::vector<std::array<double, 3>> inv_depth_coeffs_;  // per surface: 1/z = a·x + b·y + c
};

}  // namespace encircle::sim_camera
