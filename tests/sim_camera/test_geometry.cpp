// Geometric exactness of the renderer: the rasterised z-buffer against an exact ray cast, the
// texture against the analytic texel of each pixel, two views of the same texture through the
// plane-induced homography, occlusion, near-plane clipping.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "test_support.hpp"

namespace encircle::sim_camera {
namespace {

using test::clean_options;
using test::look_at;
using test::test_scene;

constexpr double kDepthRelTol = 1e-5;  // float depth buffer vs double ray cast
constexpr double kProjectTolPx = 1e-6;

struct View {
  const char* name;
  Eigen::Isometry3d T_world_camera;
  FrameInputs inputs;
};

// Views that together show every kind of surface.
std::vector<View> plane_views() {
  const geometry::Pose2D target{1.5, 0.0, 0.3};
  FrameInputs with_target;
  with_target.target = target;
  FrameInputs with_robot = with_target;
  with_robot.other_robots = {{1.5, -0.9, 0.2}};
  return {
      {"orbit_south",
       geometry::camera_pose_in_world(test::orbit_robot(target, 1.92, -kPi / 2 - 0.3),
                                      geometry::CameraMount{}),
       with_target},
      {"from_north", look_at({1.0, 2.5, 0.45}, {1.0, 0.0, 0.45}), with_target},
      {"east_wall", look_at({0.0, 0.5, 0.45}, {6.5, 0.5, 0.8}), with_target},
      {"west_wall", look_at({3.0, 0.5, 0.45}, {-3.5, 0.5, 0.8}), with_target},
      {"ceiling", look_at({1.0, 1.0, 1.0}, {2.0, 1.5, 2.5}), with_target},
      {"target_top_and_robot", look_at({1.5, -1.9, 1.6}, {1.5, -0.3, 0.5}), with_robot},
  };
}

// A pixel whose centre and four corners (±0.5 px) see the same surface: away from every edge,
// so rasteriser and ray cast must agree exactly.
std::optional<SurfaceHit> interior_hit(const Renderer& r, const RenderedFrame& f, int u, int v) {
  const auto hit = r.raycast(f, u, v);
  if (!hit) return std::nullopt;
  for (const auto& d : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.5, -0.5),
                        Eigen::Vector2d(-0.5, 0.5), Eigen::Vector2d(0.5, 0.5)}) {
    const auto h = r.raycast(f, u + d.x(), v + d.y());
    if (!h || h->surface_index != hit->surface_index) return std::nullopt;
  }
  return hit;
}

TEST(SimCameraGeometry, RasterAgreesWithExactRaycastOnEveryKindOfSurface) {
  // For every 4th pixel away from edges: the z-buffer holds the surface, label and depth the exact
  // ray cast finds, and the hit point projects back onto the pixel centre.
  Renderer r(test_scene(), clean_options());
  std::map<SurfaceKind, int> checked;
  int mismatches = 0;
  for (const auto& view : plane_views()) {
    const RenderedFrame f = r.render(view.T_world_camera, view.inputs, Time::from_seconds(1.0));
    for (int v = 1; v < 480; v += 4) {
      for (int u = 1; u < 640; u += 4) {
        const auto hit = interior_hit(r, f, u, v);
        if (!hit) continue;
        const PixelTruth truth = r.pixel_truth(f, u, v);
        const bool ok = truth.hit && truth.surface_index == hit->surface_index &&
                        truth.label == hit->label &&
                        std::abs(truth.depth_m - hit->distance_m) <= kDepthRelTol * hit->distance_m;
        if (!ok && ++mismatches <= 5) {
          ADD_FAILURE() << view.name << " pixel (" << u << ", " << v << "): raster surface "
                        << truth.surface_index << " depth " << truth.depth_m << ", ray cast "
                        << to_string(hit->kind) << " " << hit->surface_index << " depth "
                        << hit->distance_m;
        }
        const ProjectedPoint p = r.project(f, hit->p_world);
        EXPECT_TRUE(p.visible) << view.name << " (" << u << ", " << v << ")";
        EXPECT_NEAR(p.uv_px.x(), u, kProjectTolPx);
        EXPECT_NEAR(p.uv_px.y(), v, kProjectTolPx);
        ++checked[hit->kind];
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
  for (SurfaceKind k :
       {SurfaceKind::kFloor, SurfaceKind::kWallNorth, SurfaceKind::kWallSouth,
        SurfaceKind::kWallEast, SurfaceKind::kWallWest, SurfaceKind::kCeiling,
        SurfaceKind::kTargetSide, SurfaceKind::kTargetTop, SurfaceKind::kMarkerFront,
        SurfaceKind::kMarkerBack, SurfaceKind::kRobotSide, SurfaceKind::kRobotTop}) {
    EXPECT_GE(checked[k], 30) << to_string(k) << " was not covered by the views";
  }
}

// Texel coordinates (level 0) of a world point on a surface, per the Surface contract.
Eigen::Vector2d texel_of(const Surface& s, const Eigen::Vector3d& p) {
  const double tpm = s.texture->texels_per_m;
  const Eigen::Vector3d d = p - s.origin_world;
  return {(d.dot(s.u_world) + s.texture_offset_m.x()) * tpm - 0.5,
          (d.dot(s.v_world) + s.texture_offset_m.y()) * tpm - 0.5};
}

struct CloseView {
  SurfaceKind kind;
  Eigen::Isometry3d T_world_camera;
  bool target;
};

TEST(SimCameraGeometry, EveryPixelShowsItsSurfaceTextureAtTheAnalyticTexel) {
  // Close views (texture magnified, so mip level 0 is used): each interior pixel's grey equals the
  // level-0 texture sampled bilinearly at the texel its world point maps to. Only pixels whose
  // surface faces the camera within 35° (ρ ≤ 1.2 texels per pixel there; the renderer keeps level 0
  // up to ρ = 2^0.5 with the default lod bias). warpPerspective quantises coordinates to 1/32
  // texel: the error is at most gradient/64 + 0.5 rounding, ≤ 4 DN on the marker's 215 DN/texel
  // edges, well under 1 DN on average. The same comparison half a texel off must be much worse, or
  // the test could not see a misplaced texture.
  const std::vector<CloseView> views = {
      {SurfaceKind::kFloor, look_at({1.0, -1.0, 0.45}, {1.0, -0.7, 0.0}), false},
      {SurfaceKind::kWallNorth, look_at({1.0, 3.5, 0.8}, {1.0, 4.5, 0.9}), false},
      {SurfaceKind::kWallSouth, look_at({1.0, -2.5, 0.8}, {1.0, -3.5, 0.9}), false},
      {SurfaceKind::kWallEast, look_at({5.5, 0.5, 0.8}, {6.5, 0.5, 0.9}), false},
      {SurfaceKind::kWallWest, look_at({-2.5, 0.5, 0.8}, {-3.5, 0.5, 0.9}), false},
      {SurfaceKind::kCeiling, look_at({1.0, 1.0, 1.5}, {1.2, 1.1, 2.5}), false},
      {SurfaceKind::kTargetSide, look_at({1.5, -0.9, 0.45}, {1.5, 0.0, 0.45}), true},
      {SurfaceKind::kMarkerFront, look_at({0.95, 0.2, 0.65}, {0.95, 0.7, 0.65}), false},
  };
  constexpr double kMeanTolDn = 0.6, kP99TolDn = 4.0, kShiftedFactor = 3.0,
                   kMinFacing = std::cos(deg_to_rad(35.0));
  Renderer r(test_scene(), clean_options());
  for (const auto& view : views) {
    FrameInputs in;
    if (view.target) in.target = geometry::Pose2D{1.5, 0.0, 0.3};
    const RenderedFrame f = r.render(view.T_world_camera, in, Time::from_seconds(1.0));
    std::vector<double> err, err_shifted;
    for (int v = 1; v < 479; ++v) {
      for (int u = 1; u < 639; ++u) {
        const auto s = f.surface_index.at<std::uint16_t>(v, u);
        if (s >= f.surfaces.size() || f.surfaces[s].kind != view.kind) continue;
        if (f.surface_index.at<std::uint16_t>(v - 1, u) != s ||
            f.surface_index.at<std::uint16_t>(v + 1, u) != s ||
            f.surface_index.at<std::uint16_t>(v, u - 1) != s ||
            f.surface_index.at<std::uint16_t>(v, u + 1) != s) {
          continue;
        }
        const Surface& surf = f.surfaces[s];
        const Eigen::Vector3d p = r.pixel_truth(f, u, v).p_world;
        if (surf.front_world().dot((view.T_world_camera.translation() - p).normalized()) <
            kMinFacing)
          continue;
        const Eigen::Vector2d t = texel_of(surf, p);
        const double rendered = f.image.at<std::uint8_t>(v, u);
        err.push_back(std::abs(rendered - test::bilinear(surf.texture->levels[0], t.x(), t.y())));
        err_shifted.push_back(
            std::abs(rendered - test::bilinear(surf.texture->levels[0], t.x() + 0.5, t.y() + 0.5)));
      }
    }
    ASSERT_GT(err.size(), 5000u) << to_string(view.kind);
    const double mean = std::accumulate(err.begin(), err.end(), 0.0) / err.size();
    const double mean_shifted =
        std::accumulate(err_shifted.begin(), err_shifted.end(), 0.0) / err_shifted.size();
    std::nth_element(err.begin(), err.begin() + err.size() * 99 / 100, err.end());
    EXPECT_LE(mean, kMeanTolDn) << to_string(view.kind);
    EXPECT_LE(err[err.size() * 99 / 100], kP99TolDn) << to_string(view.kind);
    EXPECT_GE(mean_shifted, kShiftedFactor * std::max(mean, 0.1)) << to_string(view.kind);
  }
}

struct TwoViews {
  SurfaceKind kind;
  Eigen::Vector3d p_world;
  Eigen::Vector3d eye_a, eye_b;
};

// Sub-pixel position of the NCC peak of `tmpl` in `region` relative to the region's centre.
Eigen::Vector2d ncc_displacement(const cv::Mat& region, const cv::Mat& tmpl, double& peak) {
  cv::Mat res;
  cv::matchTemplate(region, tmpl, res, cv::TM_CCOEFF_NORMED);
  cv::Point loc;
  cv::minMaxLoc(res, nullptr, &peak, nullptr, &loc);
  const auto at = [&](int y, int x) { return static_cast<double>(res.at<float>(y, x)); };
  Eigen::Vector2d sub(loc.x, loc.y);
  if (loc.x > 0 && loc.x < res.cols - 1) {
    const double l = at(loc.y, loc.x - 1), c = at(loc.y, loc.x), r = at(loc.y, loc.x + 1);
    sub.x() += 0.5 * (l - r) / (l - 2 * c + r);
  }
  if (loc.y > 0 && loc.y < res.rows - 1) {
    const double l = at(loc.y - 1, loc.x), c = at(loc.y, loc.x), r = at(loc.y + 1, loc.x);
    sub.y() += 0.5 * (l - r) / (l - 2 * c + r);
  }
  return sub - Eigen::Vector2d((res.cols - 1) / 2.0, (res.rows - 1) / 2.0);
}

TEST(SimCameraGeometry, TextureLandsAtThePredictedPixelInTwoDifferentViews) {
  // View A (close) and view B (farther, oblique: another mip level and homography) of a point P.
  // Image A warped into B through the plane-induced homography must match B around P's
  // predicted pixel: the NCC peak of a 21×21 patch lies within 0.5 px of it.
  constexpr double kTolPx = 0.5;
  constexpr double kMinNcc = 0.8;
  const double apothem = 0.2 * std::cos(kPi / 8);  // face 5 of the target at yaw 22.5° faces -y
  const std::vector<TwoViews> cases = {
      {SurfaceKind::kFloor, {1.0, 0.0, 0.0}, {1.0, -1.2, 0.45}, {2.5, -2.5, 0.6}},
      {SurfaceKind::kWallNorth, {1.0, 4.5, 1.0}, {1.0, 2.5, 0.45}, {3.5, 0.0, 0.45}},
      {SurfaceKind::kWallSouth, {1.0, -3.5, 1.0}, {1.0, -1.5, 0.45}, {-1.5, 1.0, 0.45}},
      {SurfaceKind::kWallEast, {6.5, 0.5, 1.0}, {4.5, 0.5, 0.45}, {2.0, -2.0, 0.45}},
      {SurfaceKind::kWallWest, {-3.5, 0.5, 1.0}, {-1.5, 0.5, 0.45}, {1.0, 3.0, 0.45}},
      {SurfaceKind::kCeiling, {1.5, 1.0, 2.5}, {1.5, 0.5, 1.2}, {0.0, -1.0, 0.45}},
      {SurfaceKind::kTargetSide, {1.52, -apothem, 0.5}, {1.5, -1.2, 0.45}, {2.2, -2.2, 0.6}},
      {SurfaceKind::kMarkerFront, {0.95, 0.7, 0.65}, {0.95, -0.3, 0.5}, {1.6, -1.5, 0.45}},
  };
  FrameInputs in;
  in.target = geometry::Pose2D{1.5, 0.0, kPi / 8};
  Renderer r(test_scene(), clean_options());
  for (const auto& c : cases) {
    const RenderedFrame a = r.render(look_at(c.eye_a, c.p_world), in, Time::from_seconds(1.0));
    const RenderedFrame b = r.render(look_at(c.eye_b, c.p_world), in, Time::from_seconds(1.0));
    const ProjectedPoint pa = r.project(a, c.p_world), pb = r.project(b, c.p_world);
    ASSERT_TRUE(pa.visible && pb.visible) << to_string(c.kind);
    const auto hit = r.raycast(a, pa.uv_px.x(), pa.uv_px.y());
    ASSERT_TRUE(hit) << to_string(c.kind);
    ASSERT_EQ(hit->kind, c.kind);
    // Plane-induced homography A -> B from four points of the plane around P.
    const Surface& s = a.surfaces[hit->surface_index];
    std::vector<cv::Point2f> src, dst;
    for (const auto& d : {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1), Eigen::Vector2d(1, 1),
                          Eigen::Vector2d(-1, 1)}) {
      const Eigen::Vector3d q = c.p_world + 0.03 * (d.x() * s.u_world + d.y() * s.v_world);
      const auto qa = r.project(a, q).uv_px, qb = r.project(b, q).uv_px;
      src.emplace_back(static_cast<float>(qa.x()), static_cast<float>(qa.y()));
      dst.emplace_back(static_cast<float>(qb.x()), static_cast<float>(qb.y()));
    }
    cv::Mat a_in_b;
    cv::warpPerspective(a.image, a_in_b, cv::getPerspectiveTransform(src, dst), b.image.size(),
                        cv::INTER_LINEAR);
    constexpr int kHalf = 10, kSearch = 5;
    const int cx = static_cast<int>(std::lround(pb.uv_px.x())),
              cy = static_cast<int>(std::lround(pb.uv_px.y()));
    const cv::Mat tmpl = a_in_b(cv::Rect(cx - kHalf, cy - kHalf, 2 * kHalf + 1, 2 * kHalf + 1));
    const cv::Mat region = b.image(cv::Rect(cx - kHalf - kSearch, cy - kHalf - kSearch,
                                            2 * (kHalf + kSearch) + 1, 2 * (kHalf + kSearch) + 1));
    double peak = 0.0;
    const Eigen::Vector2d d = ncc_displacement(region, tmpl, peak);
    EXPECT_GE(peak, kMinNcc) << to_string(c.kind);
    EXPECT_LE(d.norm(), kTolPx) << to_string(c.kind) << ": displacement (" << d.x() << ", " << d.y()
                                << ")";
  }
}

TEST(SimCameraGeometry, TargetInFrontOfWallOwnsLabelsAndDepth) {
  // Camera at (1.5, -1.9, 0.45) looking +y; target at (1.5, 0) with yaw 22.5°, so its face 5
  // (normal at 22.5° + 45°·5.5 = 270°) faces the camera: plane y = -0.2·cos(22.5°) = -0.184776,
  // depth 1.9 - 0.184776 = 1.715224 m, half width 0.2·sin(22.5°) = 0.076537 m -> ±28.7 px around
  // u = 319.5; top 0.86 m -> v = 239.5 - 643·0.41/1.715224 = 85.8. The north wall behind it is
  // the frontal plane y = 4.5: depth 6.4 m.
  Renderer r(test_scene(), clean_options());
  FrameInputs in;
  in.target = geometry::Pose2D{1.5, 0.0, kPi / 8};
  const RenderedFrame f =
      r.render(look_at({1.5, -1.9, 0.45}, {1.5, 0.0, 0.45}), in, Time::from_seconds(1.0));
  constexpr double kDepthTol = 1e-4;
  for (int u : {300, 320, 340}) {
    for (int v : {100, 240, 300}) {
      EXPECT_EQ(f.labels.at<std::uint8_t>(v, u), static_cast<int>(PixelLabel::kTarget))
          << u << "," << v;
      EXPECT_NEAR(f.depth_m.at<float>(v, u), 1.715224, kDepthTol) << u << "," << v;
    }
  }
  EXPECT_EQ(f.labels.at<std::uint8_t>(70, 320),
            static_cast<int>(PixelLabel::kBackground));  // above the target
  EXPECT_NEAR(f.depth_m.at<float>(70, 320), 6.4, kDepthTol);
  // A wall point straight behind the target is hidden, one beside it is visible.
  EXPECT_FALSE(r.project(f, {1.5, 4.5, 0.45}).visible);
  EXPECT_TRUE(r.project(f, {0.5, 4.5, 0.45}).visible);
  EXPECT_EQ(r.project(f, {1.5, -0.184776, 0.45}).label, PixelLabel::kTarget);
}

TEST(SimCameraGeometry, CameraAgainstAWallRendersEveryPixelWithoutArtefacts) {
  // 3 cm from the north wall (near plane 2 cm), looking into it, obliquely, along it, into a
  // corner and at the floor from 3 cm: the closed room must cover every pixel, nothing closer
  // than the near plane, and the raster must agree with the ray cast away from edges.
  Renderer r(test_scene(), clean_options());
  std::vector<Eigen::Isometry3d> poses;
  for (double yaw_deg : {0.0, 30.0, 60.0, 85.0, 90.0}) {
    const double a = deg_to_rad(yaw_deg);
    const Eigen::Vector3d eye(1.0, 4.47, 0.45);
    poses.push_back(look_at(eye, eye + Eigen::Vector3d(std::sin(a), std::cos(a), 0.0)));
  }
  poses.push_back(look_at({6.47, 4.47, 0.45}, {7.0, 5.0, 0.45}));  // into the north-east corner
  poses.push_back(look_at({1.0, 1.0, 0.03}, {1.5, 1.2, 0.0}));     // grazing the floor
  poses.push_back(look_at({-3.47, 0.0, 2.47}, {-4.0, 0.5, 3.0}));  // wall, ceiling and their edge
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const RenderedFrame f = r.render(poses[i], FrameInputs{}, Time::from_seconds(1.0));
    double min_depth = 1e9;
    int empty = 0;
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) {
        const float d = f.depth_m.at<float>(v, u);
        if (d <= 0.0f)
          ++empty;
        else
          min_depth = std::min(min_depth, static_cast<double>(d));
      }
    }
    EXPECT_EQ(empty, 0) << "pose " << i;
    EXPECT_GE(min_depth, r.options().near_plane_m * (1 - 1e-6)) << "pose " << i;
    int mismatches = 0;
    for (int v = 3; v < 480; v += 8) {
      for (int u = 3; u < 640; u += 8) {
        const auto hit = interior_hit(r, f, u, v);
        if (!hit) continue;
        const PixelTruth t = r.pixel_truth(f, u, v);
        if (t.surface_index != hit->surface_index ||
            std::abs(t.depth_m - hit->distance_m) > kDepthRelTol * hit->distance_m) {
          ++mismatches;
        }
      }
    }
    EXPECT_EQ(mismatches, 0) << "pose " << i;
  }
}

TEST(SimCameraGeometry, SurfacesCloserThanTheNearPlaneAreClippedNotGarbage) {
  // 1 cm from the wall, looking into it: the whole wall is nearer than the 2 cm near plane and is
  // clipped away; behind it is outside the room, so nothing is drawn (depth 0, label 0).
  Renderer r(test_scene(), clean_options());
  const RenderedFrame f = r.render(look_at({1.0, 4.49, 0.45}, {1.0, 5.0, 0.45}), FrameInputs{},
                                   Time::from_seconds(1.0));
  EXPECT_EQ(cv::countNonZero(f.depth_m), 0);
  EXPECT_EQ(cv::countNonZero(f.labels), 0);
  EXPECT_EQ(cv::countNonZero(f.image), 0);
}

TEST(SimCameraGeometry, OtherRobotIsABoxWithItsOwnLabelAndOwnRobotIsInvisible) {
  // Robot box 0.34 m × 0.5 m at (1.5, -0.9), yaw 0: its -y face is the plane y = -1.07, so from
  // (1.5, -1.9, 0.45) looking +y the depth is 0.83 m at the image centre, label robot. Adding the
  // camera's own robot (the box around the camera) changes nothing: seen from inside it is culled.
  Renderer r(test_scene(), clean_options());
  const Eigen::Isometry3d T = look_at({1.5, -1.9, 0.45}, {1.5, 0.0, 0.45});
  FrameInputs in;
  in.other_robots = {{1.5, -0.9, 0.0}};
  const RenderedFrame f = r.render(T, in, Time::from_seconds(1.0));
  EXPECT_EQ(f.labels.at<std::uint8_t>(240, 320), static_cast<int>(PixelLabel::kRobot));
  EXPECT_NEAR(f.depth_m.at<float>(240, 320), 0.83, 1e-4);
  FrameInputs with_self = in;
  with_self.other_robots.push_back({1.5, -1.9, kPi / 2});
  const RenderedFrame g = r.render(T, with_self, Time::from_seconds(1.0));
  EXPECT_EQ(cv::norm(f.image, g.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f.labels, g.labels, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace encircle::sim_camera
