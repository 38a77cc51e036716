// Texture richness for the tracker (FAST + KLT, seed 000 §III-A.2): many corners spread over the
// whole image in typical views; textures distinct per plane and not periodic (KLT must not lock
// onto a shifted copy).
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "test_support.hpp"

namespace encircle::sim_camera {
namespace {

using test::test_scene;

TEST(SimCameraTexture, FastFindsAThousandCornersSpreadOverTypicalViews) {
  // Eight robot positions on the 1.92 m orbit around the target (default renderer: colour,
  // mild noise), FAST threshold 20 with non-maximum suppression on the grey image: ≥ 1000
  // corners, and each cell of a 4×4 grid holds ≥ 15 of them (no empty region).
  constexpr int kMinCorners = 1000, kMinPerCell = 15;
  Renderer r(test_scene(), RendererOptions{});
  const geometry::Pose2D target{1.5, 0.5, 0.7};
  for (int k = 0; k < 8; ++k) {
    const double angle = -kPi / 2 + 2 * kPi * k / 8;
    FrameInputs in;
    in.target = target;
    const RenderedFrame f =
        r.render(geometry::camera_pose_in_world(test::orbit_robot(target, 1.92, angle),
                                                geometry::CameraMount{}),
                 in, Time::from_seconds(1.0 + k));
    std::vector<cv::KeyPoint> kps;
    cv::FAST(test::to_grey(f.image), kps, 20, true);
    EXPECT_GE(static_cast<int>(kps.size()), kMinCorners) << "view " << k;
    int cells[4][4] = {};
    for (const auto& kp : kps)
      ++cells[static_cast<int>(kp.pt.y * 4 / 480)][static_cast<int>(kp.pt.x * 4 / 640)];
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j)
        EXPECT_GE(cells[i][j], kMinPerCell) << "view " << k << " cell " << i << "," << j;
    }
  }
}

TEST(SimCameraTexture, TargetCarriesItsOwnCorners) {
  // The target must give dynamic points: ≥ 100 FAST corners inside its label at 1.92 m.
  Renderer r(test_scene(), RendererOptions{});
  const geometry::Pose2D target{1.5, 0.0, 0.0};
  FrameInputs in;
  in.target = target;
  const RenderedFrame f =
      r.render(geometry::camera_pose_in_world(test::orbit_robot(target, 1.92, -kPi / 2),
                                              geometry::CameraMount{}),
               in, Time::from_seconds(1.0));
  std::vector<cv::KeyPoint> kps;
  cv::FAST(test::to_grey(f.image), kps, 20, true);
  int on_target = 0;
  for (const auto& kp : kps) {
    on_target += f.labels.at<std::uint8_t>(cvRound(kp.pt.y), cvRound(kp.pt.x)) ==
                 static_cast<int>(PixelLabel::kTarget);
  }
  EXPECT_GE(on_target, 100);
}

// High-pass (minus a σ = 8 texel blur) 400×400 patch at texel (40, 40): the fine structure the
// tracker sees, with enough independent samples that unrelated textures give NCC ≈ 0
// (standard deviation ≈ 1/sqrt(400²/16²) = 0.04).
cv::Mat high_pass_patch(const Texture& t) {
  cv::Mat p, blur;
  t.levels[0](cv::Rect(40, 40, 400, 400)).convertTo(p, CV_32F);
  cv::GaussianBlur(p, blur, cv::Size(0, 0), 8.0);
  return p - blur;
}

std::vector<const Texture*> scene_textures() {
  std::vector<const Texture*> textures;
  for (const auto& s : test_scene().static_surfaces()) textures.push_back(s.texture);
  textures.push_back(&test_scene().target_side_texture());
  return textures;
}

TEST(SimCameraTexture, PlanesHaveDistinctTextures) {
  // Every pair of room planes and the target: |NCC| < 0.15 (≈ 4 standard deviations).
  const auto textures = scene_textures();
  for (std::size_t i = 0; i < textures.size(); ++i) {
    for (std::size_t j = i + 1; j < textures.size(); ++j) {
      cv::Mat res;
      cv::matchTemplate(high_pass_patch(*textures[i]), high_pass_patch(*textures[j]), res,
                        cv::TM_CCOEFF_NORMED);
      EXPECT_LT(std::abs(res.at<float>(0, 0)), 0.15) << i << " vs " << j;
    }
  }
}

// Secondary peaks of self-similarity where the tracker looks: for 100 seeded FAST corners of a
// texture, the 21×21 KLT-sized patch around it is matched (NCC) against its ±32 texel
// surroundings; the largest local maximum farther than 4 texels from zero shift is recorded.
std::vector<double> secondary_peaks(const cv::Mat& t, cv::RNG& rng) {
  std::vector<cv::KeyPoint> kps;
  cv::FAST(t, kps, 20, true);
  constexpr int kPatch = 21, kSearch = 32, kCore = 4;
  std::vector<double> out;
  for (int trial = 0; trial < 400 && out.size() < 100 && !kps.empty(); ++trial) {
    const auto& kp = kps[rng.uniform(0, static_cast<int>(kps.size()))];
    const int x = cvRound(kp.pt.x) - kPatch / 2, y = cvRound(kp.pt.y) - kPatch / 2;
    if (x < kSearch || y < kSearch || x + kPatch + kSearch > t.cols ||
        y + kPatch + kSearch > t.rows)
      continue;
    cv::Mat res;
    cv::matchTemplate(
        t(cv::Rect(x - kSearch, y - kSearch, kPatch + 2 * kSearch, kPatch + 2 * kSearch)),
        t(cv::Rect(x, y, kPatch, kPatch)), res, cv::TM_CCOEFF_NORMED);
    double best = -1.0;
    for (int dy = 1; dy < res.rows - 1; ++dy) {
      for (int dx = 1; dx < res.cols - 1; ++dx) {
        if (std::abs(dx - kSearch) <= kCore && std::abs(dy - kSearch) <= kCore) continue;
        const float v = res.at<float>(dy, dx);
        bool local_max = true;
        for (int a = -1; a <= 1; ++a) {
          for (int b = -1; b <= 1; ++b)
            local_max = local_max && ((a == 0 && b == 0) || res.at<float>(dy + a, dx + b) <= v);
        }
        if (local_max) best = std::max(best, static_cast<double>(v));
      }
    }
    out.push_back(best);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(SimCameraTexture, TexturesAreNotPeriodic) {
  // Random (dead-leaves) textures: the median secondary peak stays below 0.8 and fewer than 5 %
  // of the corners have a near-copy (> 0.95) in reach of a KLT search (measured: medians
  // 0.64–0.70, 1–2 % above 0.95). A periodic texture (a 16×16 random tile repeated) gives
  // secondary peaks of 1 everywhere: the same measure must flag it.
  cv::RNG rng(7);
  for (const Texture* t : scene_textures()) {
    const auto peaks = secondary_peaks(t->levels[0], rng);
    ASSERT_EQ(peaks.size(), 100u);
    EXPECT_LT(peaks[peaks.size() / 2], 0.8);
    const auto copies =
        std::count_if(peaks.begin(), peaks.end(), [](double p) { return p > 0.95; });
    EXPECT_LT(copies, 5);
  }
  cv::Mat tile(16, 16, CV_8UC1), periodic;
  rng.fill(tile, cv::RNG::UNIFORM, 0, 256);
  cv::repeat(tile, 40, 40, periodic);
  cv::GaussianBlur(periodic, periodic, cv::Size(0, 0), 0.8);
  const auto peaks = secondary_peaks(periodic, rng);
  ASSERT_FALSE(peaks.empty());
  EXPECT_GT(peaks[peaks.size() / 2], 0.95);
}

TEST(SimCameraTexture, SceneTexturesAreDeterministicPerSeed) {
  SceneOptions o = test::test_scene_options();
  const Scene again(o);
  o.texture_seed = 2;
  const Scene other(o);
  const auto& a = test_scene().static_surfaces()[0].texture->levels[0];
  EXPECT_EQ(cv::norm(a, again.static_surfaces()[0].texture->levels[0], cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, other.static_surfaces()[0].texture->levels[0], cv::NORM_L1), 1e6);
}

}  // namespace
}  // namespace encircle::sim_camera
