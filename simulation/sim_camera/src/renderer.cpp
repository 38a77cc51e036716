#include "encircle/sim_camera/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "encircle/core/check.hpp"
#include "encircle/sim_camera/encoding.hpp"
#include "texture.hpp"

namespace encircle::sim_camera {
namespace {

constexpr std::uint16_t kNoSurface = 65535;
constexpr std::size_t kNoiseTableSize =
    std::size_t{1} << 21;  // >= 2 frames of 640×480×3: a frame reads a random window

// BGR gains per Material; luminance (0.114 B + 0.587 G + 0.299 R) ≈ 1 so the grey an image
// tracker sees is the grey texture.
constexpr std::array<std::array<float, 3>, static_cast<int>(Material::kCount)> kTints = {{
    {0.0f, 0.0f, 0.0f},     // none (nothing hit)
    {0.85f, 0.95f, 1.15f},  // floor: warm grey
    {1.15f, 1.00f, 0.85f},  // north wall: bluish
    {0.90f, 1.10f, 0.85f},  // south wall: greenish
    {1.00f, 0.90f, 1.20f},  // east wall: pinkish
    {0.70f, 1.05f, 1.10f},  // west wall: yellowish
    {1.00f, 1.00f, 1.00f},  // ceiling
    {0.70f, 0.95f, 1.30f},  // target: teddy-bear brown
    {1.00f, 1.00f, 1.00f},  // marker: black and white
    {1.00f, 1.00f, 1.00f},  // marker back
    {1.05f, 1.00f, 0.95f},  // robot
}};

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a ^ (b + 0x9E3779B97F4A7C15ull + (a << 6) + (a >> 2));
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
constexpr std::uint64_t kStreamTiming = 0x74696d696e67ull;    // "timing"
constexpr std::uint64_t kStreamNoise = 0x6e6f697365ull;       // "noise"
constexpr std::uint64_t kStreamExposure = 0x6578706f7375ull;  // "exposu"

// CPU time of the calling thread, ms (the diagnostics measure cost, not the neighbours' load).
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

bool is_rigid(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = T.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
         R.determinant() > 0.0;
}

// Sutherland–Hodgman against the plane z = near (keeps z >= near). Camera-frame vertices.
int clip_near(const Eigen::Vector3d* in, int n, double near, Eigen::Vector3d* out) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % n];
    const bool a_in = a.z() >= near, b_in = b.z() >= near;
    if (a_in) out[m++] = a;
    if (a_in != b_in) {
      const double s = (near - a.z()) / (b.z() - a.z());
      out[m] = a + s * (b - a);
      out[m].z() = near;
      ++m;
    }
  }
  return m;
}

// Largest singular value of the 2×2 Jacobian of a homography (pixel -> texel) at (x, y):
// texels per pixel along the most minified direction.
double texels_per_pixel(const Eigen::Matrix3d& M, double x, double y) {
  const double w = M(2, 0) * x + M(2, 1) * y + M(2, 2);
  if (std::abs(w) < 1e-15) return std::numeric_limits<double>::infinity();
  const double X = (M(0, 0) * x + M(0, 1) * y + M(0, 2)) / w;
  const double Y = (M(1, 0) * x + M(1, 1) * y + M(1, 2)) / w;
  const double a = (M(0, 0) - X * M(2, 0)) / w, b = (M(0, 1) - X * M(2, 1)) / w;
  const double c = (M(1, 0) - Y * M(2, 0)) / w, d = (M(1, 1) - Y * M(2, 1)) / w;
  const double t = a * a + b * b + c * c + d * d, det = a * d - b * c;
  return std::sqrt(0.5 * (t + std::sqrt(std::max(0.0, t * t - 4.0 * det * det))));
}

}  // namespace

void RendererOptions::validate() const {
  OptionChecker c("sim_camera.renderer");
  c.in("camera.width_px", camera.width_px, 1, 8192)
      .in("camera.height_px", camera.height_px, 1, 8192);
  c.gt("near_plane_m", near_plane_m, 0.0).finite("near_plane_m", near_plane_m);
  c.in("texture_lod_bias", texture_lod_bias, -4.0, 4.0);
  c.in("noise_sigma_dn", noise_sigma_dn, 0.0, 25.0);
  c.in("exposure_gain_amplitude", exposure_gain_amplitude, 0.0, 0.95);
  c.in("exposure_offset_amplitude_dn", exposure_offset_amplitude_dn, 0.0, 128.0);
  c.gt("exposure_period_s", exposure_period_s, 0.0).finite("exposure_period_s", exposure_period_s);
  c.in("exposure_time_s", exposure_time_s, 0.0, 1.0);
  c.in("max_blur_px", max_blur_px, 1.0, 200.0);
  c.in("psf_sigma_px", psf_sigma_px, 0.0, 20.0);
  c.in("jpeg_quality", jpeg_quality, 1, 100);
  c.in("frame_drop_probability", frame_drop_probability, 0.0, 1.0);
  c.in("timestamp_jitter_sigma_s", timestamp_jitter_sigma_s, 0.0, 1.0);
  c.nested([&] { camera.validate("sim_camera.renderer.camera"); });
  c.throw_if_any();
}

Renderer::Renderer(const Scene& scene, RendererOptions options)
    : scene_(&scene), options_(std::move(options)) {
  options_.validate();
  const auto& cam = options_.camera;
  distorted_ = cam.has_distortion();
  canvas_camera_ = cam;
  if (distorted_) {
    // The raster is an ideal pinhole image large enough to hold every output pixel's
    // undistorted position; the output is resampled from it through a fixed map.
    distort_map_x_.create(cam.height_px, cam.width_px, CV_32FC1);
    distort_map_y_.create(cam.height_px, cam.width_px, CV_32FC1);
    std::vector<Eigen::Vector2d> ideal(static_cast<std::size_t>(cam.width_px) * cam.height_px);
    for (int v = 0; v < cam.height_px; ++v) {
      for (int u = 0; u < cam.width_px; ++u)
        ideal[static_cast<std::size_t>(v) * cam.width_px + u] = Eigen::Vector2d(u, v);
    }
    ideal = cam.undistort_px(ideal);  // raw pixel -> ideal pixel; NaN where not invertible
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (std::size_t i = 0; i < ideal.size(); ++i) {
      const Eigen::Vector2d& p = ideal[i];
      if (!p.allFinite()) {
        throw InvalidArgument(
            "sim_camera.renderer.camera.d: the distortion cannot be inverted "
            "at pixel (" +
            std::to_string(i % static_cast<std::size_t>(cam.width_px)) + ", " +
            std::to_string(i / static_cast<std::size_t>(cam.width_px)) +
            "): too strong for this image size");
      }
      umin = std::min(umin, p.x()), umax = std::max(umax, p.x());
      vmin = std::min(vmin, p.y()), vmax = std::max(vmax, p.y());
    }
    constexpr int kMargin = 2;
    const double sx = kMargin - std::floor(umin), sy = kMargin - std::floor(vmin);
    const double w = std::ceil(umax) + sx + kMargin + 1, h = std::ceil(vmax) + sy + kMargin + 1;
    if (w > 4.0 * cam.width_px || h > 4.0 * cam.height_px) {
      throw InvalidArgument("sim_camera.renderer.camera.d: the undistorted image would be " +
                            std::to_string(w) + "x" + std::to_string(h) +
                            " px (more than 4x the image): too strong");
    }
    canvas_camera_ =
        geometry::CameraModel::pinhole(static_cast<int>(w), static_cast<int>(h), cam.fx_px(),
                                       cam.fy_px(), cam.cx_px() + sx, cam.cy_px() + sy);
    for (int v = 0; v < cam.height_px; ++v) {
      for (int u = 0; u < cam.width_px; ++u) {
        const auto& p = ideal[static_cast<std::size_t>(v) * cam.width_px + u];
        distort_map_x_.at<float>(v, u) = static_cast<float>(p.x() + sx);
        distort_map_y_.at<float>(v, u) = static_cast<float>(p.y() + sy);
      }
    }
  }
  const cv::Size canvas(canvas_camera_.width_px, canvas_camera_.height_px);
  grey_.create(canvas, CV_8UC1);
  inv_depth_.create(canvas, CV_32FC1);
  surface_index_.create(canvas, CV_16UC1);
  warp_buf_.create(canvas, CV_8UC1);

  if (options_.noise_sigma_dn > 0.0) {
    const std::size_t values =
        static_cast<std::size_t>(cam.width_px) * cam.height_px * (options_.colour ? 3 : 1);
    const std::size_t size = std::max<std::size_t>(kNoiseTableSize, 2 * values);
    detail::Rng rng(mix(options_.seed, kStreamNoise));
    std::vector<double> normal(size);
    double sum = 0.0, sum2 = 0.0;
    for (auto& n : normal) {
      n = rng.normal();
      sum += n;
    }
    const double mean = sum / static_cast<double>(size);
    for (double n : normal) sum2 += (n - mean) * (n - mean);
    const double inv_std = 1.0 / std::sqrt(sum2 / static_cast<double>(size));
    noise_q8_.resize(size);
    for (std::size_t i = 0; i < size;
         ++i) {  // σ·n in 8.8 fixed point, n with exact N(0, 1) moments
      noise_q8_[i] = static_cast<std::int16_t>(
          std::clamp(std::lround(256.0 * options_.noise_sigma_dn * (normal[i] - mean) * inv_std),
                     -32767L, 32767L));
    }
  }

  detail::Rng phases(mix(options_.seed, kStreamExposure));
  gain_phase_rad_ = phases.uniform(0.0, 2.0 * kPi);
  offset_phase_rad_ = phases.uniform(0.0, 2.0 * kPi);
}

std::uint64_t Renderer::frame_seed(Time t) const {
  return mix(options_.seed, static_cast<std::uint64_t>(t.ns));
}

FrameTiming Renderer::frame_timing(Time t) const {
  detail::Rng rng(mix(frame_seed(t), kStreamTiming));
  const double u = rng.uniform();
  const double n = rng.normal();
  FrameTiming out;
  out.dropped = u < options_.frame_drop_probability;
  out.stamp = t + seconds_to_duration(n * options_.timestamp_jitter_sigma_s);
  return out;
}

Exposure Renderer::exposure_at(Time t) const {
  const double s = t.seconds(), T = options_.exposure_period_s;
  Exposure e;
  e.gain = 1.0 + options_.exposure_gain_amplitude * std::sin(2.0 * kPi * s / T + gain_phase_rad_);
  e.offset_dn = options_.exposure_offset_amplitude_dn *
                std::sin(2.0 * kPi * s / (1.618 * T) + offset_phase_rad_);
  return e;
}

RenderedFrame Renderer::render(const Eigen::Isometry3d& T_world_camera, const FrameInputs& inputs,
                               Time t) {
  if (!is_rigid(T_world_camera)) {
    throw InvalidArgument(
        "sim_camera.render: T_world_camera must be a finite rigid transform (orthonormal "
        "rotation)");
  }
  if (inputs.previous && !is_rigid(inputs.previous->T_world_camera)) {
    throw InvalidArgument(
        "sim_camera.render: inputs.previous.T_world_camera must be a finite rigid transform");
  }
  RenderedFrame frame;
  frame.capture_time = t;
  frame.T_world_camera = T_world_camera;
  const FrameTiming timing = frame_timing(t);
  frame.stamp = timing.stamp;
  frame.dropped = timing.dropped;
  if (frame.dropped) return frame;

  frame.surfaces.assign(scene_->static_surfaces().begin(), scene_->static_surfaces().end());
  scene_->append_dynamic_surfaces(inputs, t, frame.surfaces);
  if (frame.surfaces.size() >= kNoSurface) {
    throw InvalidArgument("sim_camera.render: " + std::to_string(frame.surfaces.size()) +
                          " surfaces (max 65534)");
  }
  const double t0 = thread_cpu_ms();
  rasterise(T_world_camera, frame.surfaces, frame.diagnostics);
  const double t1 = thread_cpu_ms();
  finish_geometry(frame);
  const double t2 = thread_cpu_ms();
  shade(frame, inputs, mix(frame_seed(t), kStreamNoise));
  frame.diagnostics.rasterise_ms = t1 - t0;
  frame.diagnostics.geometry_ms = t2 - t1;
  frame.diagnostics.shade_ms = thread_cpu_ms() - t2;
  return frame;
}

void Renderer::rasterise(const Eigen::Isometry3d& T_world_camera,
                         const std::vector<Surface>& surfaces, RenderDiagnostics& diag) {
  const auto& cam = canvas_camera_;
  const int W = cam.width_px, H = cam.height_px;
  const double fx = cam.fx_px(), fy = cam.fy_px(), cx = cam.cx_px(), cy = cam.cy_px();
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  const Eigen::Isometry3d T_cw = T_world_camera.inverse();
  const Eigen::Matrix3d R = T_cw.linear();
  const double near = options_.near_plane_m;

  grey_.setTo(0);
  row_lo_.assign(H, 1);
  row_hi_.assign(H, 0);
  inv_depth_.setTo(0.0f);
  surface_index_.setTo(kNoSurface);
  inv_depth_coeffs_.assign(surfaces.size(), {0.0, 0.0, 0.0});

  std::array<Eigen::Vector3d, Surface::kMaxVertices> in{};
  std::array<Eigen::Vector3d, Surface::kMaxVertices + 1> poly{};
  std::array<std::array<double, 3>, Surface::kMaxVertices + 1> edges{};
  for (std::size_t k = 0; k < surfaces.size(); ++k) {
    const Surface& s = surfaces[k];
    ++diag.surfaces_considered;
    const Eigen::Vector3d o = T_cw * s.origin_world;
    const Eigen::Vector3d u = R * s.u_world, v = R * s.v_world;
    const Eigen::Vector3d f = v.cross(u);  // front normal, camera frame
    const double d = f.dot(o);             // plane: f·X = d; the camera is in front when d < 0
    if (std::abs(d) < 1e-9 || (!s.two_sided && d > 0.0)) continue;
    for (int i = 0; i < s.vertex_count; ++i) in[i] = T_cw * s.vertices_world[i];
    const int n = clip_near(in.data(), s.vertex_count, near, poly.data());
    if (n < 3) continue;

    double minx = 1e300, maxx = -1e300, miny = 1e300, maxy = -1e300;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) {
      const double px = fx * poly[i].x() / poly[i].z() + cx,
                   py = fy * poly[i].y() / poly[i].z() + cy;
      minx = std::min(minx, px), maxx = std::max(maxx, px), miny = std::min(miny, py),
      maxy = std::max(maxy, py);
      centroid += poly[i];
    }
    const int x0 = static_cast<int>(std::max(0.0, std::floor(minx))),
              x1 = static_cast<int>(std::min(W - 1.0, std::ceil(maxx)));
    const int y0 = static_cast<int>(std::max(0.0, std::floor(miny))),
              y1 = static_cast<int>(std::min(H - 1.0, std::ceil(maxy)));
    if (x0 > x1 || y0 > y1) continue;

    // Edge functions of the clipped polygon in pixel coordinates: the pixel ray r(x, y) is inside
    // when it is on the inner side of every plane through the optical centre and an edge,
    // e_i = (P_i × P_i+1)·r, affine in (x, y); normalised so that e_i is a distance in pixels.
    centroid /= n;
    double orient = 0.0;
    for (int i = 0; i < n; ++i) orient += poly[i].cross(poly[(i + 1) % n]).dot(centroid);
    const double sgn = orient >= 0.0 ? 1.0 : -1.0;
    int ne = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d m = sgn * poly[i].cross(poly[(i + 1) % n]);
      const double a = m.x() / fx, b = m.y() / fy, c = m.z() - m.x() * cx / fx - m.y() * cy / fy;
      const double len = std::hypot(a, b);
      if (len < 1e-14) continue;  // degenerate (duplicate vertices from clipping)
      edges[ne++] = {a / len, b / len, c / len};
    }
    // Inverse depth 1/z = f·r / d, affine in (x, y) (the plane equation, exact per pixel).
    const double iza = f.x() / (fx * d), izb = f.y() / (fy * d),
                 izc = (f.z() - f.x() * cx / fx - f.y() * cy / fy) / d;
    inv_depth_coeffs_[k] = {iza, izb, izc};

    // Homography pixel -> level-0 texel: pixel ~ K [u v o] (s, t, 1)ᵀ, texel = (s,t)·tpm − 0.5.
    Eigen::Matrix3d G;
    G.col(0) = K * u;
    G.col(1) = K * v;
    G.col(2) = K * o;
    const Texture& tex = *s.texture;
    const double tpm = tex.texels_per_m;
    Eigen::Matrix3d A;
    A << tpm, 0, s.texture_offset_m.x() * tpm - 0.5, 0, tpm, s.texture_offset_m.y() * tpm - 0.5, 0,
        0, 1;
    const Eigen::Matrix3d M0 = A * G.inverse();

    // The polygon's pixels, row by row (row_lo/row_hi) and column by column: pixel centres on
    // the inner side of every edge, within the bbox.
    constexpr double kEps = 1e-6;  // px: pixels exactly on a shared edge go to both neighbours
    const auto span = [&](bool rows, int at, int lo0, int hi0, int& lo_out, int& hi_out) {
      double lo = lo0, hi = hi0;
      for (int e = 0; e < ne; ++e) {
        // Along a row: a·x + (b·y + c) >= 0; along a column: b·y + (a·x + c) >= 0.
        const double a = rows ? edges[e][0] : edges[e][1];
        const double val = (rows ? edges[e][1] : edges[e][0]) * at + edges[e][2];
        if (a > 1e-12) {
          lo = std::max(lo, std::ceil(-val / a - kEps));
        } else if (a < -1e-12) {
          hi = std::min(hi, std::floor(-val / a + kEps));
        } else if (val < -kEps) {
          return false;
        }
        if (lo > hi) return false;
      }
      lo_out = static_cast<int>(lo);
      hi_out = static_cast<int>(hi);
      return true;
    };
    for (int y = y0; y <= y1; ++y) {
      if (!span(true, y, x0, x1, row_lo_[y], row_hi_[y])) row_lo_[y] = 1, row_hi_[y] = 0;
    }

    // Bands along the direction in which the inverse depth (hence the texture scale) changes
    // fastest: rows for the floor and the ceiling, columns for an oblique wall. Each band is
    // warped at one mip level, the one of its least minified point (floor(log2 ρ + bias), ρ the
    // largest singular value of the pixel -> texel Jacobian), and only over the polygon's extent
    // within the band: the warped area stays close to the drawn area.
    const int max_level = static_cast<int>(tex.levels.size()) - 1;
    const auto level_at = [&](double x, double y) {
      const double rho = texels_per_pixel(M0, x, y);
      if (!std::isfinite(rho) || rho <= 0.0) return 0;
      return std::clamp(static_cast<int>(std::floor(std::log2(rho) + options_.texture_lod_bias)), 0,
                        max_level);
    };
    const bool by_rows = std::abs(izb) >= std::abs(iza);
    const int first = by_rows ? y0 : x0, last = by_rows ? y1 : x1;
    const auto idx = static_cast<std::uint16_t>(k);
    bool drew = false;
    int b = first;
    while (b <= last) {
      // The line (row or column) b: its extent and level.
      int lo = 0, hi = -1;
      const bool ok =
          by_rows ? (lo = row_lo_[b], hi = row_hi_[b], lo <= hi) : span(false, b, y0, y1, lo, hi);
      if (!ok) {
        ++b;
        continue;
      }
      const auto line_level = [&](int at, int l, int h) {
        const double m = 0.5 * (l + h);
        return by_rows ? std::min({level_at(l, at), level_at(h, at), level_at(m, at)})
                       : std::min({level_at(at, l), level_at(at, h), level_at(at, m)});
      };
      const int level = line_level(b, lo, hi);
      int band_lo = lo, band_hi = hi, end = b;
      constexpr int kMaxBand = 48;
      while (end + 1 <= last && end + 1 - b < kMaxBand) {
        int l2 = 0, h2 = -1;
        const bool ok2 = by_rows ? (l2 = row_lo_[end + 1], h2 = row_hi_[end + 1], l2 <= h2)
                                 : span(false, end + 1, y0, y1, l2, h2);
        if (!ok2 || line_level(end + 1, l2, h2) != level) break;
        band_lo = std::min(band_lo, l2), band_hi = std::max(band_hi, h2);
        ++end;
      }
      const int rx0 = by_rows ? band_lo : b, rx1 = by_rows ? band_hi : end;
      const int ry0 = by_rows ? b : band_lo, ry1 = by_rows ? end : band_hi;
      b = end + 1;

      // Warp the band's ROI: level-L texel centre i sits on level-0 texel 2^L·i (cv::pyrDown),
      // so x_L = x_0 / 2^L; the ROI origin shifts the pixel coordinates.
      const double scale = std::ldexp(1.0, -level);
      Eigen::Matrix3d roi_shift;
      roi_shift << 1, 0, rx0, 0, 1, ry0, 0, 0, 1;
      Eigen::Matrix3d M = M0 * roi_shift;
      M.row(0) *= scale;
      M.row(1) *= scale;
      cv::Matx33d Mcv;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) Mcv(r, c) = M(r, c);
      }
      cv::Mat roi = warp_buf_(cv::Rect(0, 0, rx1 - rx0 + 1, ry1 - ry0 + 1));
      cv::warpPerspective(tex.levels[level], roi, Mcv, roi.size(),
                          cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
      diag.pixels_warped += static_cast<std::int64_t>(roi.cols) * roi.rows;

      // Composite the band through the z-buffer.
      for (int y = ry0; y <= ry1; ++y) {
        const int xl = std::max(row_lo_[y], rx0), xh = std::min(row_hi_[y], rx1);
        if (xl > xh) continue;
        float* zrow = inv_depth_.ptr<float>(y);
        std::uint8_t* grow = grey_.ptr<std::uint8_t>(y);
        std::uint16_t* srow = surface_index_.ptr<std::uint16_t>(y);
        const std::uint8_t* wrow = roi.ptr<std::uint8_t>(y - ry0) - rx0;
        const double rowc = izb * y + izc;
        int won = 0;
        for (int x = xl; x <= xh; ++x) {  // branch-free so that it vectorises
          const auto iz = static_cast<float>(iza * x + rowc);
          const bool nearer = iz > zrow[x];
          zrow[x] = nearer ? iz : zrow[x];
          grow[x] = nearer ? wrow[x] : grow[x];
          srow[x] = nearer ? idx : srow[x];
          won += nearer;
        }
        drew = drew || won > 0;
      }
    }
    if (drew) ++diag.surfaces_drawn;
  }
}

void Renderer::finish_geometry(RenderedFrame& frame) {
  const auto& cam = options_.camera;
  std::vector<std::uint8_t> label_of(kNoSurface + 1, 0);  // kNoSurface -> background
  for (std::size_t k = 0; k < frame.surfaces.size(); ++k)
    label_of[k] = static_cast<std::uint8_t>(frame.surfaces[k].label);
  frame.labels.create(cam.height_px, cam.width_px, CV_8UC1);
  frame.depth_m.create(cam.height_px, cam.width_px, CV_32FC1);
  if (!distorted_) {
    frame.surface_index = surface_index_.clone();
  } else {
    cv::remap(surface_index_, frame.surface_index, distort_map_x_, distort_map_y_,
              cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(kNoSurface));
  }
  for (int y = 0; y < cam.height_px; ++y) {
    const std::uint16_t* srow = frame.surface_index.ptr<std::uint16_t>(y);
    std::uint8_t* lrow = frame.labels.ptr<std::uint8_t>(y);
    float* drow = frame.depth_m.ptr<float>(y);
    for (int x = 0; x < cam.width_px; ++x) lrow[x] = label_of[srow[x]];
    if (!distorted_) {
      const float* zrow = inv_depth_.ptr<float>(y);
      for (int x = 0; x < cam.width_px; ++x) drow[x] = zrow[x] > 0.0f ? 1.0f / zrow[x] : 0.0f;
      continue;
    }
    // Distorted: the exact depth of the pixel's surface at its undistorted (sub-pixel) position.
    const float* mx = distort_map_x_.ptr<float>(y);
    const float* my = distort_map_y_.ptr<float>(y);
    for (int x = 0; x < cam.width_px; ++x) {
      const std::uint16_t s = srow[x];
      double iz = 0.0;
      if (s != kNoSurface) {
        const auto& c = inv_depth_coeffs_[s];
        iz = c[0] * mx[x] + c[1] * my[x] + c[2];
      }
      drow[x] = iz > 0.0 ? static_cast<float>(1.0 / iz) : 0.0f;
    }
  }
}

void Renderer::shade(RenderedFrame& frame, const FrameInputs& inputs, std::uint64_t noise_seed) {
  const auto& cam = options_.camera;
  cv::Mat grey;
  if (distorted_) {
    cv::remap(grey_, grey, distort_map_x_, distort_map_y_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  } else {
    grey = grey_;
  }
  const Exposure ex = exposure_at(frame.capture_time);
  frame.diagnostics.exposure = ex;

  // Colour and exposure through one table per material: out = gain · tint · grey + offset.
  const int channels = options_.colour ? 3 : 1;
  constexpr int kMaterials = static_cast<int>(Material::kCount);
  std::vector<std::uint8_t> lut(static_cast<std::size_t>(kMaterials) * channels * 256);
  for (int m = 0; m < kMaterials; ++m) {
    for (int c = 0; c < channels; ++c) {
      const double tint = channels == 3 ? kTints[m][c] : (m == 0 ? 0.0 : 1.0);
      for (int g = 0; g < 256; ++g) {
        lut[(static_cast<std::size_t>(m) * channels + c) * 256 + g] =
            cv::saturate_cast<std::uint8_t>(ex.gain * tint * g + ex.offset_dn);
      }
    }
  }
  std::vector<std::uint8_t> material_of(kNoSurface + 1, 0);
  for (std::size_t k = 0; k < frame.surfaces.size(); ++k)
    material_of[k] = static_cast<std::uint8_t>(frame.surfaces[k].material);
  frame.image.create(cam.height_px, cam.width_px, channels == 3 ? CV_8UC3 : CV_8UC1);
  for (int y = 0; y < cam.height_px; ++y) {
    const std::uint8_t* grow = grey.ptr<std::uint8_t>(y);
    const std::uint16_t* srow = frame.surface_index.ptr<std::uint16_t>(y);
    std::uint8_t* out = frame.image.ptr<std::uint8_t>(y);
    if (channels == 3) {
      for (int x = 0; x < cam.width_px; ++x) {
        const std::uint8_t* l = &lut[static_cast<std::size_t>(material_of[srow[x]]) * 768];
        const int g = grow[x];
        out[3 * x] = l[g];
        out[3 * x + 1] = l[256 + g];
        out[3 * x + 2] = l[512 + g];
      }
    } else {
      for (int x = 0; x < cam.width_px; ++x)
        out[x] = lut[static_cast<std::size_t>(material_of[srow[x]]) * 256 + grow[x]];
    }
  }

  draw_balls(frame, ex);

  // Motion blur: a line kernel along the mean image motion, as long as the motion during the
  // exposure (the image shows the mid-exposure instant). Scene assumed static for this.
  if (options_.exposure_time_s > 0.0 && inputs.previous) {
    const double dt = to_seconds(frame.capture_time - inputs.previous->time);
    if (dt > 0.0) {
      const Eigen::Isometry3d T_prev_cw = inputs.previous->T_world_camera.inverse();
      Eigen::Vector2d flow = Eigen::Vector2d::Zero();
      int samples = 0;
      constexpr int kGx = 16, kGy = 12;
      for (int j = 0; j < kGy; ++j) {
        for (int i = 0; i < kGx; ++i) {
          const int u = (2 * i + 1) * cam.width_px / (2 * kGx),
                    v = (2 * j + 1) * cam.height_px / (2 * kGy);
          const float z = frame.depth_m.at<float>(v, u);
          if (z <= 0.0f) continue;
          const Eigen::Vector3d p_world = frame.T_world_camera * (z * pixel_ray(u, v));
          const auto prev = project_camera_point(T_prev_cw * p_world);
          if (!prev) continue;
          flow += Eigen::Vector2d(u, v) - *prev;
          ++samples;
        }
      }
      if (samples > 0) {
        flow /= samples;
        const double length =
            std::min(options_.max_blur_px, flow.norm() * options_.exposure_time_s / dt);
        if (length >= 0.5) {
          const double theta = std::atan2(flow.y(), flow.x());
          const int half = static_cast<int>(std::ceil(0.5 * length));
          const int size = 2 * half + 1;
          cv::Mat kernel = cv::Mat::zeros(size, size, CV_32FC1);
          const int steps = std::max(2, static_cast<int>(std::ceil(4.0 * length)));
          for (int sidx = 0; sidx <= steps; ++sidx) {
            const double along = length * (static_cast<double>(sidx) / steps - 0.5);
            const double px = half + along * std::cos(theta), py = half + along * std::sin(theta);
            const int ix = std::clamp(static_cast<int>(std::floor(px)), 0, size - 2);
            const int iy = std::clamp(static_cast<int>(std::floor(py)), 0, size - 2);
            const double fx = px - ix, fy = py - iy;
            kernel.at<float>(iy, ix) += static_cast<float>((1 - fx) * (1 - fy));
            kernel.at<float>(iy, ix + 1) += static_cast<float>(fx * (1 - fy));
            kernel.at<float>(iy + 1, ix) += static_cast<float>((1 - fx) * fy);
            kernel.at<float>(iy + 1, ix + 1) += static_cast<float>(fx * fy);
          }
          kernel /= cv::sum(kernel)[0];
          cv::filter2D(frame.image, frame.image, -1, kernel, cv::Point(-1, -1), 0.0,
                       cv::BORDER_REPLICATE);
          frame.diagnostics.blur_length_px = length;
          frame.diagnostics.blur_direction_rad = theta;
        }
      }
    }
  }
  if (options_.psf_sigma_px > 0.0) {
    cv::GaussianBlur(frame.image, frame.image, cv::Size(0, 0), options_.psf_sigma_px, 0.0,
                     cv::BORDER_REPLICATE);
  }

  // Sensor noise: N(0, σ²) per pixel and channel, read from a table of 2^21 (at least twice a
  // frame) normal samples with exact moments, σ·n in 8.8 fixed point, at a random window per
  // frame (the frame's mt19937_64). Within a frame the samples are i.i.d.; two frames see
  // different windows of the same table (independent per pixel, a shifted copy as a whole).
  if (options_.noise_sigma_dn > 0.0) {
    detail::Rng rng(noise_seed);
    const std::size_t n = frame.image.total() * channels;
    const std::int16_t* q = noise_q8_.data() + rng.bits() % (noise_q8_.size() - n + 1);
    std::uint8_t* p = frame.image.ptr<std::uint8_t>(0);  // continuous: created above
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t v =
          (static_cast<std::int32_t>(p[i]) * 256 + q[i] + 128) >> 8;  // round(p + σ·n)
      p[i] = static_cast<std::uint8_t>(std::clamp(v, 0, 255));
    }
  }
}

void Renderer::draw_balls(RenderedFrame& frame, const Exposure& ex) {
  const auto& balls = scene_->options().balls;
  if (balls.empty()) return;
  const auto& cam = options_.camera;
  const Eigen::Isometry3d T_cw = frame.T_world_camera.inverse();
  const Eigen::Matrix3d R_wc = frame.T_world_camera.linear();
  const double near = options_.near_plane_m;
  // The light travels down and slightly along +x, +y (world): both cameras of a rig see the same
  // shading.
  const Eigen::Vector3d light_world = Eigen::Vector3d(0.3, 0.2, -1.0).normalized();
  // Far to near, so that a nearer ball is composited over a farther one (and its depth wins).
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t i = 0; i < balls.size(); ++i) {
    const Eigen::Vector3d c = T_cw * balls[i].centre_world;
    if (c.z() - balls[i].radius_m > near) order.emplace_back(c.norm(), i);
  }
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  const int channels = frame.image.channels();
  constexpr int kSs = 4;
  const double fx = cam.fx_px(), fy = cam.fy_px(), cx = cam.cx_px(), cy = cam.cy_px();
  for (const auto& entry : order) {
    const Ball& ball = balls[entry.second];
    const Eigen::Vector3d c = T_cw * ball.centre_world;
    const double r = ball.radius_m;
    // Bounding box of the image: the sphere's bounding cube projected (all corners in front).
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
    bool all_front = true;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d p =
          c + r * Eigen::Vector3d((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
      const auto uv = project_camera_point(p);
      if (!uv) {
        all_front = false;
        break;
      }
      u0 = std::min(u0, uv->x()), u1 = std::max(u1, uv->x());
      v0 = std::min(v0, uv->y()), v1 = std::max(v1, uv->y());
    }
    if (!all_front) continue;  // straddles the near plane: not drawn
    const int c0 = std::max(0, static_cast<int>(std::floor(u0)) - 1);
    const int c1 = std::min(cam.width_px - 1, static_cast<int>(std::ceil(u1)) + 1);
    const int r0 = std::max(0, static_cast<int>(std::floor(v0)) - 1);
    const int r1 = std::min(cam.height_px - 1, static_cast<int>(std::ceil(v1)) + 1);
    if (c0 > c1 || r0 > r1) continue;
    // Colour at full illumination through the exposure (grey: the luminance).
    const double b = ball.bgr[0], g = ball.bgr[1], rd = ball.bgr[2];
    const double colour[3] = {b, g, rd};
    const double lum = 0.114 * b + 0.587 * g + 0.299 * rd;
    for (int y = r0; y <= r1; ++y) {
      for (int x = c0; x <= c1; ++x) {
        const float behind = frame.depth_m.at<float>(y, x);  // 0: nothing drawn there
        double shade_sum = 0.0, nearest = std::numeric_limits<double>::infinity();
        int hits = 0;
        for (int sy = 0; sy < kSs; ++sy) {
          for (int sx = 0; sx < kSs; ++sx) {
            const double u = x - 0.5 + (sx + 0.5) / kSs, v = y - 0.5 + (sy + 0.5) / kSs;
            const Eigen::Vector3d ray =
                distorted_ ? pixel_ray(u, v) : Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1.0);
            const Eigen::Vector3d d = ray.normalized();
            const double bq = d.dot(c);
            const double disc = bq * bq - (c.squaredNorm() - r * r);
            if (disc < 0.0) continue;
            const double t = bq - std::sqrt(disc);
            const double z = t * d.z();
            if (!(z > near) || (behind > 0.0f && z > behind)) continue;  // hidden by a surface
            const Eigen::Vector3d n_world = R_wc * ((t * d - c) / r);
            shade_sum += 0.55 + 0.45 * std::max(0.0, -n_world.dot(light_world));
            nearest = std::min(nearest, z);
            ++hits;
          }
        }
        if (hits == 0) continue;
        const double a = hits / static_cast<double>(kSs * kSs);
        const double mean_shade = shade_sum / hits;
        std::uint8_t* px =
            frame.image.ptr<std::uint8_t>(y) + static_cast<std::ptrdiff_t>(x) * channels;
        for (int k = 0; k < channels; ++k) {
          const double value =
              ex.gain * mean_shade * (channels == 3 ? colour[k] : lum) + ex.offset_dn;
          px[k] = cv::saturate_cast<std::uint8_t>((1.0 - a) * px[k] + a * value);
        }
        if (2 * hits >= kSs * kSs) {
          frame.labels.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(PixelLabel::kBall);
          frame.depth_m.at<float>(y, x) = static_cast<float>(nearest);
        }
      }
    }
  }
}

std::vector<std::uint8_t> Renderer::encode(const RenderedFrame& frame) const {
  return encode_jpeg(frame.image, options_.jpeg_quality);
}

std::optional<Eigen::Vector2d> Renderer::project_camera_point(const Eigen::Vector3d& p) const {
  if (!(p.z() > options_.near_plane_m)) return std::nullopt;
  return options_.camera.project(p);
}

Eigen::Vector3d Renderer::pixel_ray(double u_px, double v_px) const {
  const auto ray = options_.camera.ray({u_px, v_px});
  if (!ray) {
    throw InvalidArgument("sim_camera.pixel_ray: cannot undistort pixel (" + std::to_string(u_px) +
                          ", " + std::to_string(v_px) + ")");
  }
  return *ray;
}

ProjectedPoint Renderer::project(const RenderedFrame& frame, const Eigen::Vector3d& p_world,
                                 double tol_m, double tol_rel) const {
  ProjectedPoint out;
  const Eigen::Vector3d p = frame.T_world_camera.inverse() * p_world;
  out.depth_m = p.z();
  const auto uv = project_camera_point(p);
  if (!uv) return out;
  out.in_front = true;
  out.uv_px = *uv;
  const auto& cam = options_.camera;
  out.in_image = uv->x() >= -0.5 && uv->x() < cam.width_px - 0.5 && uv->y() >= -0.5 &&
                 uv->y() < cam.height_px - 0.5;
  if (!out.in_image || frame.depth_m.empty()) return out;
  const int xn = std::clamp(static_cast<int>(std::lround(uv->x())), 0, cam.width_px - 1);
  const int yn = std::clamp(static_cast<int>(std::lround(uv->y())), 0, cam.height_px - 1);
  out.label = static_cast<PixelLabel>(frame.labels.at<std::uint8_t>(yn, xn));
  // Deepest surface among the 2×2 pixels around the point (nothing drawn = unbounded).
  const int xa = std::clamp(static_cast<int>(std::floor(uv->x())), 0, cam.width_px - 1);
  const int ya = std::clamp(static_cast<int>(std::floor(uv->y())), 0, cam.height_px - 1);
  double deepest = 0.0;
  for (int dy = 0; dy <= 1; ++dy) {
    for (int dx = 0; dx <= 1; ++dx) {
      const float z = frame.depth_m.at<float>(std::min(ya + dy, cam.height_px - 1),
                                              std::min(xa + dx, cam.width_px - 1));
      deepest = std::max(
          deepest, z <= 0.0f ? std::numeric_limits<double>::infinity() : static_cast<double>(z));
    }
  }
  out.visible = out.depth_m <= deepest + std::max(tol_m, tol_rel * out.depth_m);
  return out;
}

PixelTruth Renderer::pixel_truth(const RenderedFrame& frame, int u, int v) const {
  const auto& cam = options_.camera;
  if (u < 0 || v < 0 || u >= cam.width_px || v >= cam.height_px) {
    throw InvalidArgument("sim_camera.pixel_truth: pixel (" + std::to_string(u) + ", " +
                          std::to_string(v) + ") is outside the " + std::to_string(cam.width_px) +
                          "x" + std::to_string(cam.height_px) + " image");
  }
  PixelTruth out;
  if (frame.surface_index.empty()) return out;
  const std::uint16_t s = frame.surface_index.at<std::uint16_t>(v, u);
  if (s == kNoSurface) return out;
  out.hit = true;
  out.surface_index = s;
  out.label = static_cast<PixelLabel>(frame.labels.at<std::uint8_t>(v, u));
  out.depth_m = frame.depth_m.at<float>(v, u);
  out.p_world = frame.T_world_camera * (out.depth_m * pixel_ray(u, v));
  return out;
}

std::optional<SurfaceHit> Renderer::raycast(const RenderedFrame& frame, double u, double v) const {
  const Eigen::Vector3d dir =
      frame.T_world_camera.linear() * pixel_ray(u, v);  // z = 1: λ is the depth
  return Scene::raycast(frame.surfaces, frame.T_world_camera.translation(), dir,
                        options_.near_plane_m);
}

cv::Matx33d Renderer::camera_matrix() const {
  const auto& cam = options_.camera;
  return {cam.fx_px(), 0, cam.cx_px(), 0, cam.fy_px(), cam.cy_px(), 0, 0, 1};
}

}  // namespace encircle::sim_camera
