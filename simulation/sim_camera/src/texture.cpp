#include "texture.hpp"

#include <algorithm>
#include <opencv2/aruco/dictionary.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "encircle/core/check.hpp"

namespace encircle::sim_camera::detail {
namespace {

constexpr int kShift = 4;                    // sub-texel bits of the OpenCV drawing calls
constexpr double kShiftScale = 1 << kShift;  // 16

cv::Point fixed(double x, double y) {
  return {static_cast<int>(std::lround(x * kShiftScale)),
          static_cast<int>(std::lround(y * kShiftScale))};
}

cv::Mat white_noise(cv::Size size, Rng& rng) {
  cv::Mat m(size, CV_32FC1);
  for (int r = 0; r < m.rows; ++r) {
    auto* p = m.ptr<float>(r);
    for (int c = 0; c < m.cols; ++c) p[c] = static_cast<float>(rng.uniform(-1.0, 1.0));
  }
  return m;
}

// Multi-scale noise by Laplacian-pyramid synthesis: white noise at every level between the
// coarsest and the finest scale, each up-sampled (cv::pyrUp) to full size and summed with an
// amplitude ∝ scale^beta. Zero mean, normalised to sigma_dn.
cv::Mat fractal_noise(int width, int height, double texels_per_m, const TextureStyle& s, Rng& rng) {
  const int top =
      std::max(1, static_cast<int>(std::floor(std::log2(s.fractal_largest_m * texels_per_m))));
  const int bottom = std::clamp(
      static_cast<int>(std::lround(std::log2(s.fractal_smallest_m * texels_per_m))), 1, top);
  std::vector<cv::Size> sizes(top + 1);
  sizes[0] = {width, height};
  for (int k = 1; k <= top; ++k) {
    sizes[k] = {std::max(1, (sizes[k - 1].width + 1) / 2),
                std::max(1, (sizes[k - 1].height + 1) / 2)};
  }
  cv::Mat img = white_noise(sizes[top], rng) * std::pow(2.0, top * s.fractal_beta);
  for (int k = top - 1; k >= 0; --k) {
    cv::Mat up;
    cv::pyrUp(img, up, sizes[k]);
    img = up;
    if (k >= bottom) img += white_noise(sizes[k], rng) * std::pow(2.0, k * s.fractal_beta);
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(img, mean, stddev);
  const double scale = stddev[0] > 0 ? s.fractal_sigma_dn / stddev[0] : 0.0;
  img.convertTo(img, CV_32FC1, scale, -mean[0] * scale);
  return img;
}

double grey(const TextureStyle& s, Rng& rng) {
  return rng.uniform(s.grey_min, s.grey_max);
}

void draw_shape(cv::Mat& img, double cx, double cy, double size_texels, const TextureStyle& s,
                Rng& rng) {
  const cv::Scalar g(grey(s, rng));
  const bool outline = rng.uniform() < s.outline_fraction;
  const int thickness =
      outline ? std::max(1, static_cast<int>(std::lround(size_texels * rng.uniform(0.04, 0.12))))
              : cv::FILLED;
  const double angle = rng.uniform(0.0, kPi);
  const double kind = rng.uniform();
  if (kind < 0.35) {  // rotated rectangle
    const double a = 0.5 * size_texels, b = a * rng.uniform(0.25, 1.0);
    const double c = std::cos(angle), sn = std::sin(angle);
    std::vector<cv::Point> pts = {fixed(cx + a * c - b * sn, cy + a * sn + b * c),
                                  fixed(cx - a * c - b * sn, cy - a * sn + b * c),
                                  fixed(cx - a * c + b * sn, cy - a * sn - b * c),
                                  fixed(cx + a * c + b * sn, cy + a * sn - b * c)};
    if (outline) {
      cv::polylines(img, pts, true, g, thickness, cv::LINE_AA, kShift);
    } else {
      cv::fillConvexPoly(img, pts, g, cv::LINE_AA, kShift);
    }
  } else if (kind < 0.7) {  // ellipse
    const double a = 0.5 * size_texels, b = a * rng.uniform(0.3, 1.0);
    const cv::Size axes(static_cast<int>(std::lround(a * kShiftScale)),
                        static_cast<int>(std::lround(b * kShiftScale)));
    cv::ellipse(img, fixed(cx, cy), axes, angle * 180.0 / kPi, 0.0, 360.0, g, thickness,
                cv::LINE_AA, kShift);
  } else {  // polygon of 3..6 vertices at random angles (possibly non-convex)
    const int n = 3 + static_cast<int>(rng.uniform() * 4.0);
    std::vector<double> angles(n);
    for (auto& a : angles) a = rng.uniform(0.0, 2.0 * kPi);
    std::sort(angles.begin(), angles.end());
    std::vector<cv::Point> pts;
    for (double a : angles) {
      const double r = 0.5 * size_texels * rng.uniform(0.4, 1.0);
      pts.push_back(fixed(cx + r * std::cos(a), cy + r * std::sin(a)));
    }
    if (outline) {
      cv::polylines(img, pts, true, g, thickness, cv::LINE_AA, kShift);
    } else {
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, g, cv::LINE_AA, kShift);
    }
  }
}

}  // namespace

TextureStyle floor_style() {
  TextureStyle s;
  s.base_grey = 120;
  s.fractal_sigma_dn = 26;
  s.shape_coverage_per_octave = 0.07;
  s.shape_largest_m = 0.3;
  s.shape_smallest_m = 0.012;
  s.lines_per_m2 = 6;
  s.speckles_per_m2 = 250;
  s.grid_spacing_m = 0.6;  // floor tiles, jittered
  s.grid_jitter_m = 0.04;
  s.grid_grey = 70;
  return s;
}

TextureStyle wall_style() {
  TextureStyle s;
  s.base_grey = 140;
  s.fractal_sigma_dn = 30;
  s.shape_coverage_per_octave = 0.11;
  s.shape_largest_m = 0.5;
  s.shape_smallest_m = 0.016;
  s.lines_per_m2 = 10;
  s.speckles_per_m2 = 40;
  return s;
}

TextureStyle ceiling_style() {
  TextureStyle s;
  s.base_grey = 170;
  s.fractal_sigma_dn = 18;
  s.shape_coverage_per_octave = 0.05;
  s.shape_largest_m = 0.6;
  s.shape_smallest_m = 0.04;
  s.lines_per_m2 = 2;
  s.line_width_min_m = 0.01;
  s.line_width_max_m = 0.03;
  s.grid_spacing_m = 1.2;  // ceiling panels
  s.grid_jitter_m = 0.05;
  s.grid_line_width_m = 0.025;
  s.grid_grey = 90;
  s.grey_min = 60;
  return s;
}

TextureStyle target_style() {
  TextureStyle s;  // fur-like fine noise with bold patches: distinct from the room
  s.base_grey = 110;
  s.fractal_sigma_dn = 34;
  s.fractal_largest_m = 0.3;
  s.fractal_smallest_m = 0.004;
  s.shape_coverage_per_octave = 0.16;
  s.shape_largest_m = 0.16;
  s.shape_smallest_m = 0.008;
  s.outline_fraction = 0.3;
  s.lines_per_m2 = 60;
  s.line_length_min_m = 0.02;
  s.line_length_max_m = 0.15;
  s.line_width_min_m = 0.002;
  s.line_width_max_m = 0.006;
  s.speckles_per_m2 = 500;
  s.speckle_radius_min_m = 0.0015;
  s.speckle_radius_max_m = 0.004;
  s.grey_min = 20;
  s.grey_max = 235;
  return s;
}

TextureStyle robot_style() {
  TextureStyle s;
  s.base_grey = 70;
  s.fractal_sigma_dn = 15;
  s.fractal_largest_m = 0.3;
  s.shape_coverage_per_octave = 0.08;
  s.shape_largest_m = 0.15;
  s.shape_smallest_m = 0.01;
  s.lines_per_m2 = 30;
  s.grey_min = 20;
  s.grey_max = 200;
  return s;
}

cv::Mat generate_texture(int width, int height, double texels_per_m, const TextureStyle& s,
                         std::uint64_t seed) {
  if (width < 1 || height < 1 || !(texels_per_m > 0)) {
    throw InvalidArgument("sim_camera.texture: size " + std::to_string(width) + "x" +
                          std::to_string(height) + " at " + std::to_string(texels_per_m) +
                          " texels/m: must be positive");
  }
  Rng rng(seed);
  cv::Mat img;
  fractal_noise(width, height, texels_per_m, s, rng).convertTo(img, CV_8UC1, 1.0, s.base_grey);
  const double area_m2 = (width / texels_per_m) * (height / texels_per_m);
  const double w = width, h = height;

  if (s.grid_spacing_m > 0) {  // jittered grid lines (tiles, panels): never exactly periodic
    const int thick =
        std::max(1, static_cast<int>(std::lround(s.grid_line_width_m * texels_per_m)));
    for (int axis = 0; axis < 2; ++axis) {
      const double extent = axis == 0 ? w : h;
      for (double p = s.grid_spacing_m * texels_per_m * rng.uniform(0.2, 0.8); p < extent;
           p += s.grid_spacing_m * texels_per_m) {
        const double j0 = p + rng.normal() * s.grid_jitter_m * texels_per_m;
        const double j1 = p + rng.normal() * s.grid_jitter_m * texels_per_m;
        const cv::Scalar g(s.grid_grey + 15.0 * rng.normal());
        if (axis == 0) {
          cv::line(img, fixed(j0, 0), fixed(j1, h), g, thick, cv::LINE_AA, kShift);
        } else {
          cv::line(img, fixed(0, j0), fixed(w, j1), g, thick, cv::LINE_AA, kShift);
        }
      }
    }
  }

  // Dead-leaves layer, coarse to fine so that fine structure stays on top.
  for (double size_m = s.shape_largest_m; size_m >= s.shape_smallest_m * 0.999; size_m *= 0.5) {
    const auto count =
        static_cast<long>(std::lround(s.shape_coverage_per_octave * area_m2 / (size_m * size_m)));
    for (long i = 0; i < count; ++i) {
      const double size_texels = size_m * texels_per_m * rng.uniform(0.7, 1.4);
      draw_shape(img, rng.uniform(0.0, w), rng.uniform(0.0, h), size_texels, s, rng);
    }
  }

  const auto lines = static_cast<long>(std::lround(s.lines_per_m2 * area_m2));
  for (long i = 0; i < lines; ++i) {
    const double x = rng.uniform(0.0, w), y = rng.uniform(0.0, h);
    const double len = rng.uniform(s.line_length_min_m, s.line_length_max_m) * texels_per_m;
    const double a = rng.uniform(0.0, 2.0 * kPi);
    const int thick = std::max(
        1, static_cast<int>(
               std::lround(rng.uniform(s.line_width_min_m, s.line_width_max_m) * texels_per_m)));
    cv::line(img, fixed(x, y), fixed(x + len * std::cos(a), y + len * std::sin(a)),
             cv::Scalar(grey(s, rng)), thick, cv::LINE_AA, kShift);
  }

  const auto speckles = static_cast<long>(std::lround(s.speckles_per_m2 * area_m2));
  for (long i = 0; i < speckles; ++i) {
    const double r = rng.uniform(s.speckle_radius_min_m, s.speckle_radius_max_m) * texels_per_m;
    const double x = rng.uniform(0.0, w), y = rng.uniform(0.0, h);
    cv::circle(img, fixed(x, y), std::max(1, static_cast<int>(std::lround(r * kShiftScale))),
               cv::Scalar(grey(s, rng)), cv::FILLED, cv::LINE_AA, kShift);
  }

  if (s.final_blur_texels > 0) {
    cv::GaussianBlur(img, img, cv::Size(0, 0), s.final_blur_texels, 0, cv::BORDER_REFLECT);
  }
  return img;
}

cv::Mat marker_board_texture(int dictionary, int id, int texels_per_cell) {
  const auto dict = cv::aruco::getPredefinedDictionary(dictionary);
  if (id < 0 || id >= dict->bytesList.rows) {
    throw InvalidArgument("sim_camera.scene.markers: id " + std::to_string(id) +
                          " is not in ArUco dictionary " + std::to_string(dictionary) + " (0.." +
                          std::to_string(dict->bytesList.rows - 1) + ")");
  }
  const int marker_cells = dict->markerSize + 2;  // bits and a one-cell black border
  cv::Mat marker;
  dict->drawMarker(id, marker_cells * texels_per_cell, marker, 1);
  cv::Mat board(marker.rows + 2 * texels_per_cell, marker.cols + 2 * texels_per_cell, CV_8UC1,
                cv::Scalar(255));
  marker.copyTo(board(cv::Rect(texels_per_cell, texels_per_cell, marker.cols, marker.rows)));
  board.convertTo(board, CV_8UC1, (235.0 - 20.0) / 255.0, 20.0);
  return board;
}

Texture make_texture(cv::Mat level0, double texels_per_m) {
  Texture t;
  t.texels_per_m = texels_per_m;
  t.levels.push_back(std::move(level0));
  while (std::min(t.levels.back().cols, t.levels.back().rows) > 4) {
    cv::Mat next;
    cv::pyrDown(t.levels.back(), next);
    t.levels.push_back(next);
  }
  return t;
}

}  // namespace encircle::sim_camera::detail
