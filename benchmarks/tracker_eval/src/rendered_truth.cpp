#include "encircle/tracker_eval/rendered_truth.hpp"

#include <algorithm>
#include <cmath>

#include "encircle/core/check.hpp"

namespace encircle::tracker_eval {
namespace {

using feature_tracker::Projection;
using feature_tracker::SurfacePoint;
using sim_camera::PixelLabel;

// Body frame of a planar pose: x along the heading, y to its left, z up.
Eigen::Vector3d world_to_body(const geometry::Pose2D& pose, const Eigen::Vector3d& p_world) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  const double dx = p_world.x() - pose.x_m, dy = p_world.y() - pose.y_m;
  return {c * dx + s * dy, -s * dx + c * dy, p_world.z()};
}
Eigen::Vector3d body_to_world(const geometry::Pose2D& pose, const Eigen::Vector3d& p_body) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  return {pose.x_m + c * p_body.x() - s * p_body.y(), pose.y_m + s * p_body.x() + c * p_body.y(),
          p_body.z()};
}

}  // namespace

RenderedTruth::RenderedTruth(const sim_camera::Renderer& renderer,
                             const sim_camera::RenderedFrame& frame,
                             const sim_camera::FrameInputs& inputs)
    : renderer_(&renderer), frame_(&frame), inputs_(&inputs) {
  if (frame.dropped || frame.labels.empty() || frame.depth_m.empty()) {
    throw InvalidArgument("tracker_eval.RenderedTruth: the frame at t = " +
                          std::to_string(frame.capture_time.seconds()) +
                          " s has no ground-truth buffers (dropped frame)");
  }
  moving_labels_ = cv::Mat::zeros(frame.labels.size(), CV_8UC1);
  for (int y = 0; y < frame.labels.rows; ++y) {
    const std::uint8_t* l = frame.labels.ptr<std::uint8_t>(y);
    std::uint8_t* m = moving_labels_.ptr<std::uint8_t>(y);
    for (int x = 0; x < frame.labels.cols; ++x) {
      const auto label = static_cast<PixelLabel>(l[x]);
      if (label == PixelLabel::kTarget || label == PixelLabel::kRobot) m[x] = l[x];
      if (label == PixelLabel::kTarget) ++target_pixels_;
    }
  }
  boundary_distance_px_ = feature_tracker::label_boundary_distance(moving_labels_);
}

std::optional<SurfacePoint> RenderedTruth::lift(cv::Point2d pixel) const {
  const auto& cam = renderer_->options().camera;
  if (!(pixel.x >= -0.5 && pixel.x < cam.width_px - 0.5 && pixel.y >= -0.5 &&
        pixel.y < cam.height_px - 0.5)) {
    return std::nullopt;
  }
  // Exact sub-pixel truth: the pixel's ray against the surfaces the frame was drawn from.
  // pixel_truth() would round to the pixel centre and bias the anchor by up to 0.7 px.
  const auto hit = renderer_->raycast(*frame_, pixel.x, pixel.y);
  if (!hit) return std::nullopt;
  SurfacePoint p;
  Eigen::Vector3d coords = hit->p_world;
  switch (hit->label) {
    case PixelLabel::kBackground:
      p.surface = kSurfaceStatic;
      break;
    case PixelLabel::kMarker:
      p.surface = kSurfaceMarker;
      break;
    case PixelLabel::kTarget:
      if (!inputs_->target) return std::nullopt;
      p.surface = kSurfaceTarget;
      coords = world_to_body(*inputs_->target, hit->p_world);
      break;
    case PixelLabel::kRobot: {
      const auto i = static_cast<std::size_t>(hit->object_index);
      if (hit->object_index < 0 || i >= inputs_->other_robots.size()) return std::nullopt;
      p.surface = kSurfaceRobotBase + hit->object_index;
      coords = world_to_body(inputs_->other_robots[i], hit->p_world);
      break;
    }
    case PixelLabel::kBall:  // balls are drawn over the planes, never a plane's raycast hit
      return std::nullopt;
  }
  p.u = coords.x();
  p.v = coords.y();
  p.w = coords.z();
  return p;
}

std::optional<Eigen::Vector3d> RenderedTruth::to_world(const SurfacePoint& p) const {
  const Eigen::Vector3d c(p.u, p.v, p.w);
  if (p.surface == kSurfaceStatic || p.surface == kSurfaceMarker) return c;
  if (p.surface == kSurfaceTarget) {
    if (!inputs_->target) return std::nullopt;
    return body_to_world(*inputs_->target, c);
  }
  const int i = p.surface - kSurfaceRobotBase;
  if (i < 0 || static_cast<std::size_t>(i) >= inputs_->other_robots.size()) return std::nullopt;
  return body_to_world(inputs_->other_robots[static_cast<std::size_t>(i)], c);
}

std::optional<Projection> RenderedTruth::project(const SurfacePoint& p) const {
  const auto w = to_world(p);
  if (!w) return std::nullopt;
  const auto pp = renderer_->project(*frame_, *w);
  if (!pp.in_front) return std::nullopt;
  return Projection{cv::Point2d(pp.uv_px.x(), pp.uv_px.y()), pp.visible};
}

feature_tracker::FrameTruth RenderedTruth::frame_truth() const {
  feature_tracker::FrameTruth t;
  t.lift = [this](cv::Point2d px) { return lift(px); };
  t.project = [this](const SurfacePoint& p) { return project(p); };
  t.labels = moving_labels_;
  return t;
}

bool RenderedTruth::near_moving_object(cv::Point2d pixel, double band_px) const {
  const int x = std::clamp(static_cast<int>(std::lround(pixel.x)), 0, moving_labels_.cols - 1);
  const int y = std::clamp(static_cast<int>(std::lround(pixel.y)), 0, moving_labels_.rows - 1);
  if (moving_labels_.at<std::uint8_t>(y, x) != 0) return true;
  return boundary_distance_px_.at<float>(y, x) <= static_cast<float>(band_px);
}

}  // namespace encircle::tracker_eval
