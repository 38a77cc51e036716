#pragma once
/// @file
/// Rendered rectified stereo pairs with exact ground truth, for stereo_target's tests, its noise
/// measurement and its benchmark: balls (spheres, ray-cast with 4×4 supersampling and Lambert
/// shading) and ArUco markers (the marker's image warped by the exact homography of its plane,
/// with a white quiet zone, 4×4 supersampled) over a textured grey background, sensor noise and
/// optionally a JPEG round trip (what the component receives). Two pinhole cameras of the same
/// f, cx, cy, the right one b to the right of the left one (a rectified pair), rig frame as in
/// stereo/triangulation.hpp: the midpoint of the baseline, z forward, x right, y down.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

namespace encircle::test {

/// A sphere in the rig frame, BGR colour at full illumination.
struct RenderBall {
  Eigen::Vector3d centre_rig_m = Eigen::Vector3d(0, 0, 2);
  double radius_m = 0.02;
  cv::Vec3b bgr{30, 30, 220};
};

/// A square ArUco marker in the rig frame: centre, facing the rig (normal = −z rotated by yaw
/// about the vertical y axis), side of the black square.
struct RenderMarker {
  int id = 0;
  Eigen::Vector3d centre_rig_m = Eigen::Vector3d(0, 0, 2);
  double yaw_rad = 0.0;
  double side_m = 0.10;
  /// Corner i (cv::aruco order: top-left, top-right, bottom-right, bottom-left as seen from the
  /// front) scaled by `scale` (1 = the black square, 1 + 2/6 = with a one-cell quiet zone of a
  /// 4×4 marker's 6 cells).
  Eigen::Vector3d corner(int i, double scale = 1.0) const {
    const double h = 0.5 * side_m * scale;
    const double sx[4] = {-h, h, h, -h}, sy[4] = {-h, -h, h, h};
    // In the marker's frame x right, y down as seen by a viewer in front (looking along +z).
    const Eigen::Vector3d local(sx[i], sy[i], 0.0);
    return centre_rig_m + Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()) * local;
  }
};

struct RenderedPairOptions {
  int width = 640, height = 480;
  double f_px = 700.0, cx_px = 319.5, cy_px = 239.5, baseline_m = 0.20;
  double noise_sigma_dn = 1.5;  ///< Gaussian sensor noise
  int jpeg_quality = 90;        ///< 0 = no JPEG round trip
  std::uint64_t seed = 1;
};

/// The rendered pair.
struct RenderedPair {
  cv::Mat left, right;  ///< BGR8
};

namespace detail {

inline cv::Mat background(const RenderedPairOptions& o, std::mt19937_64& rng) {
  // Low-contrast grey texture (blurred noise) so that nothing in it is coloured like a ball.
  cv::Mat n(o.height / 8 + 1, o.width / 8 + 1, CV_8UC1);
  std::uniform_int_distribution<int> u(90, 150);
  for (int r = 0; r < n.rows; ++r) {
    for (int c = 0; c < n.cols; ++c) n.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(u(rng));
  }
  cv::Mat big;
  cv::resize(n, big, cv::Size(o.width, o.height), 0, 0, cv::INTER_CUBIC);
  cv::Mat bgr;
  cv::cvtColor(big, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

// Renders one view: camera centre at `cam_x_m` on the rig's x axis.
inline void render_view(cv::Mat& img, double cam_x_m, const RenderedPairOptions& o,
                        const std::vector<RenderBall>& balls,
                        const std::vector<RenderMarker>& markers) {
  constexpr int kSs = 4;
  const Eigen::Vector3d cam(cam_x_m, 0.0, 0.0);
  // Markers: exact homography of the board (black square + quiet zone) into the image.
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  for (const auto& m : markers) {
    const int cells = 6, px_per_cell = 40, border = px_per_cell;  // 4×4 + 1-cell black border
    cv::Mat square;
    cv::aruco::drawMarker(dict, m.id, cells * px_per_cell, square, 1);
    cv::Mat board(square.rows + 2 * border, square.cols + 2 * border, CV_8UC1, cv::Scalar(245));
    square.copyTo(board(cv::Rect(border, border, square.cols, square.rows)));
    const double scale = static_cast<double>(board.cols) / square.cols;
    // Texel-centre coordinates of the board's outer edges (OpenCV: pixel i spans [i-0.5, i+0.5]).
    const float w = static_cast<float>(board.cols) - 0.5f,
                hgt = static_cast<float>(board.rows) - 0.5f;
    std::vector<cv::Point2f> src = {{-0.5f, -0.5f}, {w, -0.5f}, {w, hgt}, {-0.5f, hgt}};
    std::vector<cv::Point2f> dst;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d p = m.corner(i, scale) - cam;
      // Image point u (pixel centres at integers) -> supersampled pixel index kSs(u + 0.5) - 0.5.
      dst.emplace_back(static_cast<float>(kSs * (o.f_px * p.x() / p.z() + o.cx_px + 0.5) - 0.5),
                       static_cast<float>(kSs * (o.f_px * p.y() / p.z() + o.cy_px + 0.5) - 0.5));
    }
    // Warp into the bounding box of the board only (whole pixels of the output image).
    double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
    for (const auto& q : dst) {
      u0 = std::min(u0, static_cast<double>(q.x)), u1 = std::max(u1, static_cast<double>(q.x));
      v0 = std::min(v0, static_cast<double>(q.y)), v1 = std::max(v1, static_cast<double>(q.y));
    }
    const cv::Rect roi = cv::Rect(static_cast<int>(std::floor(u0 / kSs)) - 1,
                                  static_cast<int>(std::floor(v0 / kSs)) - 1,
                                  static_cast<int>(std::ceil((u1 - u0) / kSs)) + 3,
                                  static_cast<int>(std::ceil((v1 - v0) / kSs)) + 3) &
                         cv::Rect(0, 0, img.cols, img.rows);
    if (roi.area() <= 0) continue;
    for (auto& q : dst)
      q -= cv::Point2f(static_cast<float>(kSs * roi.x), static_cast<float>(kSs * roi.y));
    const cv::Mat H = cv::getPerspectiveTransform(src, dst);
    cv::Mat warped, mask;
    const cv::Size big(roi.width * kSs, roi.height * kSs);
    cv::warpPerspective(board, warped, H, big, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                        cv::Scalar(0));
    cv::warpPerspective(cv::Mat(board.size(), CV_8UC1, cv::Scalar(255)), mask, H, big,
                        cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::Mat warped_s, mask_s;
    cv::resize(warped, warped_s, roi.size(), 0, 0, cv::INTER_AREA);
    cv::resize(mask, mask_s, roi.size(), 0, 0, cv::INTER_AREA);
    for (int r = 0; r < roi.height; ++r) {
      for (int c = 0; c < roi.width; ++c) {
        const double a = mask_s.at<std::uint8_t>(r, c) / 255.0;
        if (a <= 0.0) continue;
        // warped_s is premultiplied by coverage (black outside): divide back for the colour.
        const double v = warped_s.at<std::uint8_t>(r, c) / a;
        auto& px = img.at<cv::Vec3b>(r + roi.y, c + roi.x);
        for (int k = 0; k < 3; ++k)
          px[k] = cv::saturate_cast<std::uint8_t>((1 - a) * px[k] + a * v);
      }
    }
  }
  // Balls: ray-cast per sub-pixel, nearest first (balls drawn after markers: in front in tests).
  const Eigen::Vector3d light = Eigen::Vector3d(-0.3, -0.6, -1.0).normalized();
  for (const auto& b : balls) {
    const Eigen::Vector3d c = b.centre_rig_m - cam;
    // Bounding box of the sphere's image: project the sphere's bounding cube.
    double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d p =
          c + b.radius_m * Eigen::Vector3d((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
      if (p.z() <= 1e-3) continue;
      u0 = std::min(u0, o.f_px * p.x() / p.z() + o.cx_px);
      u1 = std::max(u1, o.f_px * p.x() / p.z() + o.cx_px);
      v0 = std::min(v0, o.f_px * p.y() / p.z() + o.cy_px);
      v1 = std::max(v1, o.f_px * p.y() / p.z() + o.cy_px);
    }
    const int c0 = std::max(0, static_cast<int>(std::floor(u0)) - 1);
    const int c1 = std::min(img.cols - 1, static_cast<int>(std::ceil(u1)) + 1);
    const int r0 = std::max(0, static_cast<int>(std::floor(v0)) - 1);
    const int r1 = std::min(img.rows - 1, static_cast<int>(std::ceil(v1)) + 1);
    for (int r = r0; r <= r1; ++r) {
      for (int col = c0; col <= c1; ++col) {
        double acc[3] = {0, 0, 0};
        int hits = 0;
        for (int sy = 0; sy < kSs; ++sy) {
          for (int sx = 0; sx < kSs; ++sx) {
            const double u = col - 0.5 + (sx + 0.5) / kSs, v = r - 0.5 + (sy + 0.5) / kSs;
            const Eigen::Vector3d d =
                Eigen::Vector3d((u - o.cx_px) / o.f_px, (v - o.cy_px) / o.f_px, 1.0).normalized();
            const double bq = d.dot(c);
            const double disc = bq * bq - (c.squaredNorm() - b.radius_m * b.radius_m);
            if (disc < 0) continue;
            const double t = bq - std::sqrt(disc);
            const Eigen::Vector3d n = (t * d - c).normalized();
            const double shade = 0.55 + 0.45 * std::max(0.0, n.dot(-light));
            for (int k = 0; k < 3; ++k) acc[k] += shade * b.bgr[k];
            ++hits;
          }
        }
        if (hits == 0) continue;
        const double a = hits / static_cast<double>(kSs * kSs);
        auto& px = img.at<cv::Vec3b>(r, col);
        for (int k = 0; k < 3; ++k) {
          px[k] = cv::saturate_cast<std::uint8_t>((1 - a) * px[k] + acc[k] / (kSs * kSs));
        }
      }
    }
  }
}

inline void finish(cv::Mat& img, const RenderedPairOptions& o, std::mt19937_64& rng) {
  if (o.noise_sigma_dn > 0) {
    std::normal_distribution<double> n(0.0, o.noise_sigma_dn);
    for (int r = 0; r < img.rows; ++r) {
      for (int c = 0; c < img.cols; ++c) {
        auto& px = img.at<cv::Vec3b>(r, c);
        for (int k = 0; k < 3; ++k) px[k] = cv::saturate_cast<std::uint8_t>(px[k] + n(rng));
      }
    }
  }
  if (o.jpeg_quality > 0) {
    std::vector<std::uint8_t> buf;
    cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality});
    img = cv::imdecode(buf, cv::IMREAD_COLOR);
  }
}

}  // namespace detail

/// Renders the pair (deterministic for a seed).
inline RenderedPair render_pair(const RenderedPairOptions& o, const std::vector<RenderBall>& balls,
                                const std::vector<RenderMarker>& markers = {}) {
  std::mt19937_64 rng(o.seed);
  RenderedPair p;
  const cv::Mat bg = detail::background(o, rng);
  p.left = bg.clone();
  p.right = bg.clone();
  // Sort balls far to near so nearer ones are drawn over farther ones.
  std::vector<RenderBall> sorted = balls;
  std::sort(sorted.begin(), sorted.end(), [](const RenderBall& a, const RenderBall& b) {
    return a.centre_rig_m.z() > b.centre_rig_m.z();
  });
  detail::render_view(p.left, -0.5 * o.baseline_m, o, sorted, markers);
  detail::render_view(p.right, 0.5 * o.baseline_m, o, sorted, markers);
  detail::finish(p.left, o, rng);
  detail::finish(p.right, o, rng);
  return p;
}

/// Exact rectified pixels (absolute, OpenCV convention) of a rig-frame point in the left and
/// right image.
inline Eigen::Vector2d project_left(const RenderedPairOptions& o, const Eigen::Vector3d& p) {
  return {o.f_px * (p.x() + 0.5 * o.baseline_m) / p.z() + o.cx_px,
          o.f_px * p.y() / p.z() + o.cy_px};
}
inline Eigen::Vector2d project_right(const RenderedPairOptions& o, const Eigen::Vector3d& p) {
  return {o.f_px * (p.x() - 0.5 * o.baseline_m) / p.z() + o.cx_px,
          o.f_px * p.y() / p.z() + o.cy_px};
}

}  // namespace encircle::test
