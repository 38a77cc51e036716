// Detection noise of stereo_target's detector per target kind against distance, measured on
// rendered rectified pairs (tests/support rendered_pair.hpp: f = 700 px, b = 0.2 m, 640×480,
// sensor noise 1.5 DN, JPEG 90) against the exact projections of the targets; the fit of the
// covariance model's DetectionNoise σ_d² = σ₀² + (k·size_px)² (stereo/covariance.hpp) by least
// squares on σ² against size², and the left/right correlation ρ of the column errors. These are
// the stereo_target component's ball_/marker_detection_* defaults (docs/results.md).
// Usage: stereo_detection_noise [pairs_per_distance (default 30)]
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "encircle/stereo_target/detector.hpp"
#include "encircle/test/rendered_pair.hpp"

namespace st = encircle::stereo_target;
namespace t = encircle::test;

namespace {

struct Stats {
  double z = 0;
  int n = 0, missed = 0;
  double sxx = 0, syy = 0, sxlxr = 0, size = 0;  // sums
  double sigma_px() const {
    return std::sqrt(0.5 * (sxx + syy) / (2.0 * n));
  }  // per coordinate, pooled
  double rho() const { return sxlxr / (0.5 * sxx); }
  double mean_size() const { return size / n; }
};

}  // namespace

int main(int argc, char** argv) {
  const int pairs = argc > 1 ? std::atoi(argv[1]) : 30;
  if (pairs < 2) {
    std::fprintf(stderr, "stereo_detection_noise: pairs_per_distance must be >= 2\n");
    return 2;
  }
  t::RenderedPairOptions ro;
  st::DetectorOptions o;
  o.balls = {{"ball/red", {170, 10, 120, 255, 60, 255}, 0.04}};
  o.marker_ids = {3};
  st::StereoDetector det(o);
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> lat(-0.25, 0.25), yaw(-0.6, 0.6);
  const std::vector<double> depths = {1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0};
  std::vector<Stats> ball, marker;
  for (double z : depths) {
    Stats b{z}, m{z};
    for (int i = 0; i < pairs; ++i) {
      ro.seed = static_cast<std::uint64_t>(1000 * z + i);
      const Eigen::Vector3d pb(-0.25 * z + 0.1 * z * lat(rng), z * lat(rng), z);
      const Eigen::Vector3d pm(0.25 * z + 0.1 * z * lat(rng), z * lat(rng), z);
      const auto pair =
          t::render_pair(ro, {{pb, 0.02, cv::Vec3b(40, 40, 210)}}, {{3, pm, yaw(rng), 0.2}});
      const auto r = det.detect(pair.left, pair.right, {ro.f_px, ro.cx_px, ro.cy_px});
      for (auto [id, truth, s] :
           {std::tuple<const char*, Eigen::Vector3d, Stats*>{"ball/red", pb, &b},
            {"aruco/3", pm, &m}}) {
        const st::PairDetection* d = nullptr;
        for (const auto& x : r.matched) {
          if (x.id == id) d = &x;
        }
        if (!d) {
          ++s->missed;
          continue;
        }
        const Eigen::Vector2d el = d->left_px - t::project_left(ro, truth);
        const Eigen::Vector2d er = d->right_px - t::project_right(ro, truth);
        ++s->n;
        s->sxx += el.x() * el.x() + er.x() * er.x();
        s->syy += el.y() * el.y() + er.y() * er.y();
        s->sxlxr += el.x() * er.x();
        s->size += d->size_px;
      }
    }
    ball.push_back(b);
    marker.push_back(m);
  }
  std::printf(
      "detection noise on rendered pairs: f = %.0f px, b = %.2f m, %dx%d, noise %.1f DN, JPEG %d, "
      "%d pairs "
      "per distance\n",
      ro.f_px, ro.baseline_m, ro.width, ro.height, ro.noise_sigma_dn, ro.jpeg_quality, pairs);
  for (auto [name, v] : {std::pair<const char*, std::vector<Stats>*>{"ball (40 mm)", &ball},
                         {"marker (0.2 m)", &marker}}) {
    std::printf("\n%s\n  z_m  found missed size_px sigma_px   rho\n", name);
    Eigen::MatrixXd A(static_cast<Eigen::Index>(v->size()), 2);
    Eigen::VectorXd y(static_cast<Eigen::Index>(v->size()));
    double rho_sum = 0;
    int rows = 0;
    for (const auto& s : *v) {
      if (s.n < 2) {
        std::printf("  %.1f  %5d %6d   (too few)\n", s.z, s.n, s.missed);
        continue;
      }
      std::printf("  %.1f  %5d %6d %7.1f %8.3f %+6.2f\n", s.z, s.n, s.missed, s.mean_size(),
                  s.sigma_px(), s.rho());
      A(rows, 0) = 1.0;
      A(rows, 1) = s.mean_size() * s.mean_size();
      y(rows) = s.sigma_px() * s.sigma_px();
      rho_sum += s.rho();
      ++rows;
    }
    if (rows < 2) continue;
    const Eigen::Vector2d c = A.topRows(rows).colPivHouseholderQr().solve(y.head(rows));
    const double s0 = std::sqrt(std::max(0.0, c(0))), k = std::sqrt(std::max(0.0, c(1)));
    std::printf(
        "  fit sigma_d^2 = s0^2 + (k size_px)^2: s0 = %.3f px, k = %.4f; mean rho = %+.2f\n", s0, k,
        rho_sum / rows);
  }
  return 0;
}
