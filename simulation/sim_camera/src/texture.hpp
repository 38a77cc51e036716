#pragma once
/// @file
/// Procedural grey textures for the simulated world (internal). Rich in trackable structure at
/// every scale (the tracker runs FAST + KLT, seed 000 §III-A.2): multi-scale noise, a
/// "dead leaves" layer of rectangles, ellipses and polygons with sharp anti-aliased edges from
/// 0.4 m down to about a centimetre, line segments, speckle, optionally a jittered grid (floor
/// tiles, ceiling panels). Random positions, never a periodic pattern. Seeded and deterministic.
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <random>

#include "encircle/sim_camera/scene.hpp"

namespace encircle::sim_camera::detail {

/// Portable random draws on std::mt19937_64 (the standard distributions differ between
/// standard libraries; these do not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  Rng(std::uint64_t a, std::uint64_t b) {
    std::seed_seq seq{static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(a >> 32),
                      static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(b >> 32)};
    engine_.seed(seq);
  }
  std::uint64_t bits() { return engine_(); }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box–Muller).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
  }

 private:
  std::mt19937_64 engine_;
};

/// Parameters of one texture family; lengths in metres, grey levels in DN (0..255).
struct TextureStyle {
  double base_grey = 128.0;
  double fractal_sigma_dn = 28.0;  ///< standard deviation of the multi-scale noise
  double fractal_largest_m = 1.0;
  double fractal_smallest_m = 0.01;
  double fractal_beta = 0.7;  ///< octave amplitude ∝ scale^beta
  double shape_coverage_per_octave = 0.10;
  double shape_largest_m = 0.4;
  double shape_smallest_m = 0.015;
  double outline_fraction = 0.2;  ///< shapes drawn as outlines instead of filled
  double lines_per_m2 = 8.0;
  double line_length_min_m = 0.05, line_length_max_m = 0.8;
  double line_width_min_m = 0.003, line_width_max_m = 0.012;
  double speckles_per_m2 = 0.0;
  double speckle_radius_min_m = 0.002, speckle_radius_max_m = 0.007;
  double grid_spacing_m = 0.0;  ///< 0 = no grid
  double grid_jitter_m = 0.0;
  double grid_line_width_m = 0.006;
  double grid_grey = 60.0;
  double grey_min = 30.0, grey_max = 225.0;
  double final_blur_texels = 0.6;  ///< band limit (Gaussian σ) of the level-0 texture
};

TextureStyle floor_style();
TextureStyle wall_style();
TextureStyle ceiling_style();
TextureStyle target_style();
TextureStyle robot_style();

/// Generates a width × height CV_8UC1 texture at texels_per_m.
cv::Mat generate_texture(int width, int height, double texels_per_m, const TextureStyle& style,
                         std::uint64_t seed);

/// The board of an ArUco marker: the marker (6 cells: 4×4 bits and a black border) inside a
/// one-cell white quiet zone, 8 × texels_per_cell texels square; black 20, white 235.
cv::Mat marker_board_texture(int dictionary, int id, int texels_per_cell);

/// Wraps a level-0 image and builds its mip pyramid (cv::pyrDown until the smaller side <= 4).
Texture make_texture(cv::Mat level0, double texels_per_m);

}  // namespace encircle::sim_camera::detail
