#include "encircle/feature_tracker/occlusion_scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <opencv2/imgproc.hpp>

#include "encircle/core/check.hpp"

namespace encircle::feature_tracker {

void OcclusionSceneOptions::validate() const {
  OptionChecker c("occlusion_scene");
  c.in("width_px", width_px, 32, 8192);
  c.in("height_px", height_px, 32, 8192);
  c.in("max_frames", max_frames, 0, 100000);
  c.finite("background_velocity_px.x", background_velocity_px.x);
  c.finite("background_velocity_px.y", background_velocity_px.y);
  c.finite("jitter_amplitude_px", jitter_amplitude_px)
      .ge("jitter_amplitude_px", jitter_amplitude_px, 0.0);
  c.finite("jitter_period_frames", jitter_period_frames)
      .gt("jitter_period_frames", jitter_period_frames, 0.0);
  c.in("occluder_size_px.width", occluder_size_px.width, 1, 8192);
  c.in("occluder_size_px.height", occluder_size_px.height, 1, 8192);
  c.finite("occluder_start_px.x", occluder_start_px.x);
  c.finite("occluder_start_px.y", occluder_start_px.y);
  c.finite("occluder_velocity_px.x", occluder_velocity_px.x);
  c.finite("occluder_velocity_px.y", occluder_velocity_px.y);
  c.finite("texture_blur_px", texture_blur_px).in("texture_blur_px", texture_blur_px, 0.0, 20.0);
  c.finite("noise_sigma", noise_sigma).in("noise_sigma", noise_sigma, 0.0, 100.0);
  c.throw_if_any();
}

cv::Mat make_corner_texture(cv::Size size, std::uint32_t seed, int grey_lo, int grey_hi,
                            int shape_lo_px, int shape_hi_px, double blur_px) {
  cv::RNG rng(0x9E3779B97F4A7C15ULL ^ seed);
  cv::Mat img(size, CV_8UC1, cv::Scalar((grey_lo + grey_hi) / 2));
  const double mean_side = 0.5 * (shape_lo_px + shape_hi_px);
  // About three layers of shapes over every pixel: corners everywhere, few flat areas.
  const int count = static_cast<int>(3.0 * size.area() / (mean_side * mean_side)) + 1;
  for (int i = 0; i < count; ++i) {
    const double cx = rng.uniform(-shape_hi_px, size.width + shape_hi_px);
    const double cy = rng.uniform(-shape_hi_px, size.height + shape_hi_px);
    const double s =
        rng.uniform(static_cast<double>(shape_lo_px), static_cast<double>(shape_hi_px));
    const double a = rng.uniform(0.0, std::numbers::pi);
    const int grey = rng.uniform(grey_lo, grey_hi + 1);
    const int corners = rng.uniform(0, 2) == 0 ? 3 : 4;
    std::vector<cv::Point> poly;
    for (int k = 0; k < corners; ++k) {
      // Irregular polygon: jittered radius per vertex.
      const double ang = a + 2.0 * std::numbers::pi * k / corners + rng.uniform(-0.3, 0.3);
      const double r = 0.5 * s * rng.uniform(0.6, 1.0);
      poly.emplace_back(cvRound((cx + r * std::cos(ang)) * 16),
                        cvRound((cy + r * std::sin(ang)) * 16));
    }
    cv::fillConvexPoly(img, poly, cv::Scalar(grey), cv::LINE_AA, 4);
  }
  cv::Mat f;
  img.convertTo(f, CV_32F);
  if (blur_px > 0.0)
    cv::GaussianBlur(f, f, cv::Size(0, 0), blur_px, blur_px, cv::BORDER_REFLECT_101);
  return f;
}

OcclusionScene::OcclusionScene(const OcclusionSceneOptions& options) : options_(options) {
  options_.validate();
  const auto& o = options_;
  const double travel =
      std::max(std::abs(o.background_velocity_px.x), std::abs(o.background_velocity_px.y)) *
          o.max_frames +
      o.jitter_amplitude_px;
  const int margin = static_cast<int>(std::ceil(travel)) + 8;
  background_ = make_corner_texture(cv::Size(o.width_px + 2 * margin, o.height_px + 2 * margin),
                                    o.background_seed, 60, 230, 6, 34, o.texture_blur_px);
  background_origin_ = cv::Point2d(margin, margin);
  occluder_margin_ = 4;
  // The occluder's own texture: darker palette, smaller shapes.
  occluder_ = make_corner_texture(cv::Size(o.occluder_size_px.width + 2 * occluder_margin_,
                                           o.occluder_size_px.height + 2 * occluder_margin_),
                                  o.occluder_seed, 0, 150, 4, 22, o.texture_blur_px);
}

void OcclusionScene::check_frame(int k) const {
  if (k < 0 || k > options_.max_frames) {
    throw InvalidArgument("occlusion_scene: frame " + std::to_string(k) + " outside [0, " +
                          std::to_string(options_.max_frames) + "]");
  }
}

cv::Point2d OcclusionScene::background_offset(int k) const {
  const auto& o = options_;
  const double ph = 2.0 * std::numbers::pi * k / o.jitter_period_frames;
  return {o.background_velocity_px.x * k + o.jitter_amplitude_px * std::sin(ph),
          o.background_velocity_px.y * k + o.jitter_amplitude_px * std::sin(0.7 * ph + 1.0)};
}

cv::Point2d OcclusionScene::occluder_origin(int k) const {
  return options_.occluder_start_px + options_.occluder_velocity_px * static_cast<double>(k);
}

bool OcclusionScene::on_occluder(int k, cv::Point2d p) const {
  const cv::Point2d o = occluder_origin(k);
  return p.x >= o.x && p.y >= o.y && p.x < o.x + options_.occluder_size_px.width &&
         p.y < o.y + options_.occluder_size_px.height;
}

cv::Mat OcclusionScene::render(int k) const {
  check_frame(k);
  const auto& o = options_;
  const cv::Size view(o.width_px, o.height_px);
  // dst(x) = background(x - d(k) + origin): the point seen at x in frame k was at x - d(k) in frame
  // 0.
  const cv::Point2d d = background_offset(k);
  cv::Mat m_bg = (cv::Mat_<double>(2, 3) << 1, 0, background_origin_.x - d.x, 0, 1,
                  background_origin_.y - d.y);
  cv::Mat bg;
  cv::warpAffine(background_, bg, m_bg, view, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT_101);
  const cv::Point2d oc = occluder_origin(k);
  cv::Mat m_occ =
      (cv::Mat_<double>(2, 3) << 1, 0, occluder_margin_ - oc.x, 0, 1, occluder_margin_ - oc.y);
  cv::Mat occ;
  cv::warpAffine(occluder_, occ, m_occ, view, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT_101);
  // Anti-aliased edges: coverage of pixel [x-0.5, x+0.5] by [o.x, o.x + W], per axis.
  std::vector<float> ax(static_cast<std::size_t>(view.width)),
      ay(static_cast<std::size_t>(view.height));
  const double w = o.occluder_size_px.width, h = o.occluder_size_px.height;
  for (int x = 0; x < view.width; ++x) {
    ax[static_cast<std::size_t>(x)] = static_cast<float>(
        std::clamp(std::min(x + 0.5, oc.x + w) - std::max(x - 0.5, oc.x), 0.0, 1.0));
  }
  for (int y = 0; y < view.height; ++y) {
    ay[static_cast<std::size_t>(y)] = static_cast<float>(
        std::clamp(std::min(y + 0.5, oc.y + h) - std::max(y - 0.5, oc.y), 0.0, 1.0));
  }
  cv::Mat out(view, CV_32FC1);
  for (int y = 0; y < view.height; ++y) {
    const float* b = bg.ptr<float>(y);
    const float* c = occ.ptr<float>(y);
    float* dst = out.ptr<float>(y);
    const float a_y = ay[static_cast<std::size_t>(y)];
    for (int x = 0; x < view.width; ++x) {
      const float a = a_y * ax[static_cast<std::size_t>(x)];
      dst[x] = (1.0f - a) * b[x] + a * c[x];
    }
  }
  if (o.noise_sigma > 0.0) {
    cv::Mat noise(view, CV_32FC1);
    cv::RNG rng(0xC0FFEEULL + 7919ULL * static_cast<std::uint64_t>(k));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma);
    out += noise;
  }
  cv::Mat img;
  out.convertTo(img, CV_8U);
  return img;
}

cv::Mat OcclusionScene::labels(int k) const {
  check_frame(k);
  cv::Mat l(options_.height_px, options_.width_px, CV_8UC1, cv::Scalar(kBackground));
  // Pixel centres x with o.x <= x < o.x + W, i.e. x in [ceil(o.x), ceil(o.x + W) - 1].
  const cv::Point2d o = occluder_origin(k);
  const int x0 = std::max(static_cast<int>(std::ceil(o.x)), 0);
  const int x1 =
      std::min(static_cast<int>(std::ceil(o.x + options_.occluder_size_px.width)), l.cols);
  const int y0 = std::max(static_cast<int>(std::ceil(o.y)), 0);
  const int y1 =
      std::min(static_cast<int>(std::ceil(o.y + options_.occluder_size_px.height)), l.rows);
  if (x1 > x0 && y1 > y0) l(cv::Rect(x0, y0, x1 - x0, y1 - y0)).setTo(kOccluder);
  return l;
}

FrameTruth OcclusionScene::truth(int k) const {
  check_frame(k);
  const cv::Point2d d = background_offset(k);
  const cv::Point2d oc = occluder_origin(k);
  const cv::Size occ = options_.occluder_size_px;
  const cv::Size view(options_.width_px, options_.height_px);
  auto inside_occ = [oc, occ](cv::Point2d p) {
    return p.x >= oc.x && p.y >= oc.y && p.x < oc.x + occ.width && p.y < oc.y + occ.height;
  };
  auto in_view = [view](cv::Point2d p) {
    return p.x >= -0.5 && p.y >= -0.5 && p.x < view.width - 0.5 && p.y < view.height - 0.5;
  };
  FrameTruth t;
  // A track's point is decided by the pixel centre nearest to where it was born.
  t.lift = [=](cv::Point2d p) -> std::optional<SurfacePoint> {
    if (!in_view(p)) return std::nullopt;
    const cv::Point2d c(std::round(p.x), std::round(p.y));
    if (inside_occ(c)) return SurfacePoint{kOccluder, p.x - oc.x, p.y - oc.y, 0.0};
    return SurfacePoint{kBackground, p.x - d.x, p.y - d.y, 0.0};
  };
  t.project = [=](const SurfacePoint& s) -> std::optional<Projection> {
    if (s.surface == kOccluder) {
      const cv::Point2d px(s.u + oc.x, s.v + oc.y);
      return Projection{px, in_view(px)};
    }
    const cv::Point2d px(s.u + d.x, s.v + d.y);
    return Projection{px,
                      in_view(px) && !inside_occ(cv::Point2d(std::round(px.x), std::round(px.y)))};
  };
  t.labels = labels(k);
  return t;
}

}  // namespace encircle::feature_tracker
