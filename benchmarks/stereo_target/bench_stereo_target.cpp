// Cost of seed 001 §8–9 per stereo pair at 640×480 on one core: detection (3 balls by HSV + Hough,
// ArUco markers, same-row matching) and the triangulation with the full covariance of every
// target, on a rendered pair (tests/support rendered_pair.hpp) with 3 balls and 2 markers between
// 1.5 and 3 m; and the same with the JPEG decoding of both images the component does first.
// Goal (issue 11): detection + triangulation ≤ 5 ms per pair. Baseline printed alongside: one
// cv::cvtColor(BGR2HSV) of the full left image, the least any HSV detector does per pair.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>

#include "encircle/camera/jpeg.hpp"
#include "encircle/stereo_target/detector.hpp"
#include "encircle/stereo_target/pair_targets.hpp"
#include "encircle/test/rendered_pair.hpp"

namespace st = encircle::stereo_target;
namespace t = encircle::test;

namespace {

const t::RenderedPairOptions kRig{};

st::DetectorOptions options() {
  st::DetectorOptions o;
  o.balls = {{"ball/red", {170, 10, 120, 255, 60, 255}, 0.04},
             {"ball/green", {45, 80, 120, 255, 60, 255}, 0.04},
             {"ball/blue", {105, 130, 120, 255, 60, 255}, 0.04}};
  o.marker_ids = {0, 1};
  return o;
}

const t::RenderedPair& scene() {
  static const t::RenderedPair p =
      t::render_pair(kRig,
                     {{Eigen::Vector3d(-0.5, 0.1, 2.0), 0.02, cv::Vec3b(40, 40, 210)},
                      {Eigen::Vector3d(0.0, 0.2, 3.0), 0.02, cv::Vec3b(50, 190, 40)},
                      {Eigen::Vector3d(0.4, 0.0, 1.5), 0.02, cv::Vec3b(200, 80, 30)}},
                     {{0, Eigen::Vector3d(-0.3, -0.25, 2.5), 0.3, 0.2},
                      {1, Eigen::Vector3d(0.5, -0.3, 2.8), -0.2, 0.2}});
  return p;
}

void detect_and_triangulate(const cv::Mat& l, const cv::Mat& r, st::StereoDetector& det,
                            benchmark::State& state) {
  const auto res = det.detect(l, r, {kRig.f_px, kRig.cx_px, kRig.cy_px});
  std::vector<st::PairObservation> obs;
  for (const auto& m : res.matched)
    obs.push_back({m.id, m.kind, m.left_px, m.right_px, 0.2, 0.0, m.size_px});
  const auto targets = st::triangulate_pair(
      obs, kRig.f_px, kRig.cx_px, kRig.cy_px, kRig.baseline_m, 0.0, {},
      Eigen::Isometry3d::Identity(), encircle::stereo::isotropic_pose_covariance(0.002, 0.002));
  if (targets.targets.size() != 5) state.SkipWithError("expected 5 targets");
  benchmark::DoNotOptimize(targets);
}

void BM_DetectAndTriangulate(benchmark::State& state) {
  st::StereoDetector det(options());
  const auto& p = scene();
  for (auto _ : state) detect_and_triangulate(p.left, p.right, det, state);
}
BENCHMARK(BM_DetectAndTriangulate)->Unit(benchmark::kMillisecond);

void BM_DecodeDetectAndTriangulate(benchmark::State& state) {
  st::StereoDetector det(options());
  const auto& p = scene();
  const auto l = encircle::camera::JpegEncoder(90).encode(p.left);
  const auto r = encircle::camera::JpegEncoder(90).encode(p.right);
  for (auto _ : state) {
    const cv::Mat a = encircle::camera::decode_image(l), b = encircle::camera::decode_image(r);
    detect_and_triangulate(a, b, det, state);
  }
}
BENCHMARK(BM_DecodeDetectAndTriangulate)->Unit(benchmark::kMillisecond);

// Baseline: the HSV conversion of one full image.
void BM_BaselineHsvOfOneImage(benchmark::State& state) {
  const auto& p = scene();
  cv::Mat hsv;
  for (auto _ : state) {
    cv::cvtColor(p.left, hsv, cv::COLOR_BGR2HSV);
    benchmark::DoNotOptimize(hsv.data);
  }
}
BENCHMARK(BM_BaselineHsvOfOneImage)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core (the goal is per core)
  std::string cpu = "?";
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  double load = 0;
  std::ifstream("/proc/loadavg") >> load;
  std::printf("machine: %s, %u hardware threads, load average %.1f; OpenCV threads 1\n",
              cpu.c_str(), std::thread::hardware_concurrency(), load);
  std::printf("goal: detection + triangulation <= 5 ms per 640x480 pair (issue 11)\n");
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
