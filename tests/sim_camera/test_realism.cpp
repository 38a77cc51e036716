// Realism knobs do what they say (noise σ, exposure, motion blur direction and length, JPEG,
// drops, stamp jitter), and the camera is deterministic per seed.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "encircle/sim_camera/encoding.hpp"
#include "test_support.hpp"

namespace encircle::sim_camera {
namespace {

using test::clean_options;
using test::look_at;
using test::test_scene;

const geometry::Pose2D kTarget{1.5, 0.0, 0.3};

Eigen::Isometry3d typical_view() {
  return geometry::camera_pose_in_world(test::orbit_robot(kTarget, 1.92, -kPi / 2),
                                        geometry::CameraMount{});
}
FrameInputs typical_inputs() {
  FrameInputs in;
  in.target = kTarget;
  return in;
}

TEST(SimCameraRealism, SensorNoiseHasTheConfiguredSigmaAndZeroMean) {
  // noisy − clean over the unclipped pixels of one grey frame (307 200 samples): rounding adds
  // 1/12 DN² to σ² = 16, so std = sqrt(16.083) = 4.010 DN; the standard error of the estimate is
  // ≈ 4/sqrt(2·3e5) = 0.005, so ±0.04 is 8 standard errors.
  RendererOptions o = clean_options();
  Renderer clean(test_scene(), o);
  o.noise_sigma_dn = 4.0;
  Renderer noisy(test_scene(), o);
  const Time t = Time::from_seconds(2.0);
  const cv::Mat a = clean.render(typical_view(), typical_inputs(), t).image;
  const cv::Mat b = noisy.render(typical_view(), typical_inputs(), t).image;
  double sum = 0, sum2 = 0;
  long n = 0;
  for (int v = 0; v < a.rows; ++v) {
    for (int u = 0; u < a.cols; ++u) {
      const int c = a.at<std::uint8_t>(v, u);
      if (c < 20 || c > 235) continue;
      const double d = b.at<std::uint8_t>(v, u) - c;
      sum += d, sum2 += d * d, ++n;
    }
  }
  ASSERT_GT(n, 200000);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(sd, std::sqrt(16.0 + 1.0 / 12.0), 0.04);
  EXPECT_NEAR(mean, 0.0, 0.04);
}

TEST(SimCameraRealism, ExposureAppliesGainAndOffsetThatDriftSlowly) {
  // image(t) = round(gain(t)·clean + offset(t)) exactly (grey, no noise), with
  // gain(t) = 1 + 0.3·sin(2πt/T + φ) and offset(t) = 20·sin(2πt/(1.618T) + φ'); between frames
  // 1/30 s apart the gain moves at most 2π·0.3/(30·T) = 0.0031 for T = 20 s.
  RendererOptions o = clean_options();
  Renderer base(test_scene(), o);
  o.exposure_gain_amplitude = 0.3;
  o.exposure_offset_amplitude_dn = 20.0;
  Renderer drift(test_scene(), o);
  bool saw_change = false;
  for (double s : {0.0, 3.0, 7.0, 12.0}) {
    const Time t = Time::from_seconds(s);
    const Exposure e = drift.exposure_at(t);
    EXPECT_LE(std::abs(e.gain - 1.0), 0.3 + 1e-12);
    EXPECT_LE(std::abs(e.offset_dn), 20.0 + 1e-12);
    EXPECT_LE(std::abs(drift.exposure_at(t + seconds_to_duration(1.0 / 30)).gain - e.gain),
              2 * kPi * 0.3 / (30 * 20.0) + 1e-9);
    const cv::Mat clean = base.render(typical_view(), typical_inputs(), t).image;
    const RenderedFrame f = drift.render(typical_view(), typical_inputs(), t);
    EXPECT_DOUBLE_EQ(f.diagnostics.exposure.gain, e.gain);
    cv::Mat expected;
    clean.convertTo(expected, CV_8UC1, e.gain, e.offset_dn);
    // Nothing hit (none here: closed room) stays black either way; elsewhere ±1 for rounding.
    EXPECT_LE(cv::norm(f.image, expected, cv::NORM_INF), 1.0) << "t = " << s;
    saw_change = saw_change || std::abs(e.gain - 1.0) > 0.05;
  }
  EXPECT_TRUE(saw_change);
}

// Mean absolute horizontal and vertical gradients of a grey image.
std::pair<double, double> gradient_energy(const cv::Mat& image) {
  cv::Mat g = test::to_grey(image), gx, gy;
  cv::Sobel(g, gx, CV_32F, 1, 0);
  cv::Sobel(g, gy, CV_32F, 0, 1);
  return {cv::mean(cv::abs(gx))[0], cv::mean(cv::abs(gy))[0]};
}

TEST(SimCameraRealism, MotionBlurFollowsTheImageMotionWithTheExposureLength) {
  // The camera turns by 0.03 rad between frames 1/30 s apart; exposure = half the frame time.
  // Pure rotation about the image's vertical axis moves pixels horizontally by
  // fx·(1 + x²)·Δψ ≈ 643·1.08·0.03 ≈ 20.9 px on average (x = (u − cx)/fx, mean x² ≈ 0.08), so
  // the blur is ≈ 10.4 px along x: horizontal gradients drop, vertical ones stay. Tilting
  // instead (about the horizontal axis) blurs along y. A 10 px line blur also lowers the gradients
  // across it (small blobs are smeared), so the test compares the two directions.
  constexpr double kAnisotropy = 0.7;
  RendererOptions o = clean_options();
  o.exposure_time_s = 1.0 / 60;
  Renderer r(test_scene(), o);
  const Eigen::Vector3d eye(1.5, -1.9, 0.45);
  const Time t = Time::from_seconds(2.0), t_prev = Time::from_seconds(2.0 - 1.0 / 30);
  const auto turned = [&](double yaw, double pitch) {
    return look_at(eye, eye + Eigen::Vector3d(std::sin(yaw), std::cos(yaw), std::tan(pitch)));
  };
  FrameInputs sharp_in = typical_inputs();
  const RenderedFrame sharp = r.render(turned(0, 0), sharp_in, t);
  EXPECT_EQ(sharp.diagnostics.blur_length_px, 0.0);  // no previous pose: no blur
  const auto [sx, sy] = gradient_energy(sharp.image);

  FrameInputs pan = typical_inputs();
  pan.previous = FrameInputs::Previous{turned(-0.03, 0), t_prev};
  const RenderedFrame panned = r.render(turned(0, 0), pan, t);
  EXPECT_NEAR(panned.diagnostics.blur_length_px, 10.4, 1.0);
  EXPECT_LT(std::abs(std::sin(panned.diagnostics.blur_direction_rad)), 0.05);
  const auto [px, py] = gradient_energy(panned.image);
  EXPECT_LT(px / sx, 0.6);                      // measured 0.48
  EXPECT_LT(px / sx, kAnisotropy * (py / sy));  // 0.48 vs 0.81: the blur is along x

  FrameInputs tilt = typical_inputs();
  tilt.previous = FrameInputs::Previous{turned(0, -0.03), t_prev};
  const RenderedFrame tilted = r.render(turned(0, 0), tilt, t);
  EXPECT_LT(std::abs(std::cos(tilted.diagnostics.blur_direction_rad)), 0.05);
  const auto [tx, ty] = gradient_energy(tilted.image);
  EXPECT_LT(ty / sy, 0.6);                      // measured 0.42
  EXPECT_LT(ty / sy, kAnisotropy * (tx / sx));  // 0.42 vs 0.77: the blur is along y
}

TEST(SimCameraRealism, OpticalBlurSoftensBothDirectionsAlike) {
  // A Gaussian PSF of σ = 1 px lowers horizontal and vertical gradients by similar factors.
  RendererOptions o = clean_options();
  Renderer sharp(test_scene(), o);
  o.psf_sigma_px = 1.0;
  Renderer soft(test_scene(), o);
  const auto [sx, sy] = gradient_energy(
      sharp.render(typical_view(), typical_inputs(), Time::from_seconds(1.0)).image);
  const auto [bx, by] =
      gradient_energy(soft.render(typical_view(), typical_inputs(), Time::from_seconds(1.0)).image);
  EXPECT_LT(bx / sx, 0.85);
  EXPECT_LT(by / sy, 0.85);
  EXPECT_NEAR(bx / sx, by / sy, 0.1);
}

double psnr(const cv::Mat& a, const cv::Mat& b) {
  const double mse = std::pow(cv::norm(a, b, cv::NORM_L2), 2) / (a.total() * a.channels());
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

TEST(SimCameraRealism, JpegQualityTradesBytesForFidelity) {
  // Lower quality: fewer bytes and lower PSNR; the default (90) keeps the texture (> 32 dB).
  Renderer r(test_scene(), RendererOptions{});
  const RenderedFrame f = r.render(typical_view(), typical_inputs(), Time::from_seconds(1.0));
  const auto q50 = encode_jpeg(f.image, 50), q95 = encode_jpeg(f.image, 95), def = r.encode(f);
  EXPECT_LT(q50.size(), def.size());
  EXPECT_LT(def.size(), q95.size());
  const double p50 = psnr(decode_image(q50), f.image), pdef = psnr(decode_image(def), f.image);
  EXPECT_LT(p50, pdef);
  EXPECT_GT(pdef, 32.0);
  EXPECT_EQ(decode_image(def).size(), f.image.size());
}

TEST(SimCameraRealism, FramesAreDroppedAtTheConfiguredRate) {
  // 20 000 frames at p = 0.2: the fraction is within 4 standard errors (4·sqrt(0.16/20000) =
  // 0.011).
  RendererOptions o = clean_options();
  o.frame_drop_probability = 0.2;
  Renderer r(test_scene(), o);
  int dropped = 0;
  constexpr int kFrames = 20000;
  Time dropped_at{-1}, kept_at{-1};
  for (int k = 0; k < kFrames; ++k) {
    const Time t = Time::from_seconds(k / 30.0);
    if (r.frame_timing(t).dropped) {
      ++dropped;
      dropped_at = t;
    } else {
      kept_at = t;
    }
  }
  EXPECT_NEAR(static_cast<double>(dropped) / kFrames, 0.2, 0.011);
  const RenderedFrame d = r.render(typical_view(), typical_inputs(), dropped_at);
  EXPECT_TRUE(d.dropped);
  EXPECT_TRUE(d.image.empty());
  const RenderedFrame k = r.render(typical_view(), typical_inputs(), kept_at);
  EXPECT_FALSE(k.dropped);
  EXPECT_FALSE(k.image.empty());
}

TEST(SimCameraRealism, StampJitterHasTheConfiguredSigma) {
  // stamp − capture time over 20 000 frames: σ = 2 ms within 3 % (standard error 0.5 %), mean 0
  // within 4 standard errors (4·2 ms/sqrt(20000) = 0.057 ms); without jitter the stamp is exact.
  RendererOptions o = clean_options();
  o.timestamp_jitter_sigma_s = 0.002;
  Renderer r(test_scene(), o);
  double sum = 0, sum2 = 0;
  constexpr int kFrames = 20000;
  for (int k = 0; k < kFrames; ++k) {
    const Time t = Time::from_seconds(k / 30.0);
    const double e = to_seconds(r.frame_timing(t).stamp - t);
    sum += e, sum2 += e * e;
  }
  const double mean = sum / kFrames, sd = std::sqrt(sum2 / kFrames - mean * mean);
  EXPECT_NEAR(sd, 0.002, 0.002 * 0.03);
  EXPECT_NEAR(mean, 0.0, 0.057e-3);
  const Time t = Time::from_seconds(3.0);
  EXPECT_EQ(r.render(typical_view(), typical_inputs(), t).stamp, r.frame_timing(t).stamp);
  Renderer exact(test_scene(), clean_options());
  EXPECT_EQ(exact.frame_timing(t).stamp, t);
}

TEST(SimCameraRealism, SameSeedGivesIdenticalBytesAndAnotherSeedOnlyOtherNoise) {
  // Two renderers with the same options (one on a separately built scene) give byte-identical
  // images, labels, depth and JPEG; rendering the same instant again gives the same bytes
  // (history-independent). Another seed changes the noise but not the ground truth.
  RendererOptions o;
  o.exposure_gain_amplitude = 0.1;
  o.timestamp_jitter_sigma_s = 0.001;
  Renderer a(test_scene(), o);
  const Scene other_scene(test::test_scene_options());
  Renderer b(other_scene, o);
  const Time t = Time::from_seconds(4.2);
  const RenderedFrame fa = a.render(typical_view(), typical_inputs(), t);
  a.render(typical_view(), typical_inputs(), t + seconds_to_duration(0.5));  // some history
  const RenderedFrame fa2 = a.render(typical_view(), typical_inputs(), t);
  const RenderedFrame fb = b.render(typical_view(), typical_inputs(), t);
  for (const RenderedFrame* f : {&fa2, &fb}) {
    EXPECT_EQ(cv::norm(fa.image, f->image, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(fa.labels, f->labels, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(fa.depth_m, f->depth_m, cv::NORM_INF), 0.0);
    EXPECT_EQ(fa.stamp, f->stamp);
  }
  EXPECT_EQ(a.encode(fa), b.encode(fb));
  o.seed = 2;
  Renderer c(test_scene(), o);
  const RenderedFrame fc = c.render(typical_view(), typical_inputs(), t);
  EXPECT_GT(cv::norm(fa.image, fc.image, cv::NORM_L1), 1e5);
  EXPECT_EQ(cv::norm(fa.depth_m, fc.depth_m, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace encircle::sim_camera
