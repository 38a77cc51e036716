// JPEG cost and image-stream bandwidth of the camera component for a 640x480 frame at quality
// 50 / 75 / 90: encode and decode time per frame, bytes per frame, and the stream's bandwidth at
// 30 Hz (seed 000 §III-A.1: robots stream compressed frames over WiFi to the base station).
//
// Baselines it is compared against:
//  - time: the 33.3 ms frame period at 30 Hz (encode runs on the robot per frame; decode on the
//    base station once per robot per frame, before FAST/KLT): counter period_share;
//  - bandwidth: raw BGR8 640x480 at 30 Hz (221 Mbit/s): counter vs_raw (the stream's share of
//    it); and a budget of ~20 Mbit/s of useful 802.11g throughput shared by 3 robots (the SFU
//    setup: 3 robots, commodity WiFi): counter x3_robots_Mbps.
//
// Content: frames of a real video (Debian opencv-doc's vtest.avi, scaled to 640x480: every 10th
// of its first 300 frames) when installed, else building.jpg, and always a synthetic textured
// frame with sensor-like noise (sigma 12 grey levels: a pessimistic case, noise costs JPEG bytes).
//
// Google Benchmark: BM_Encode/<content>/<quality> and BM_Decode/<content>/<quality>, content 0 =
// natural, 1 = synthetic; one iteration = one frame (cycling through the content's frames). CPU
// time of the thread (cv::setNumThreads(1); the machine is shared); the median and p90 over
// repetitions: bench_camera --benchmark_repetitions=5 (p90 is a statistic of its own).
// Counters: KB_per_frame, Mbps_30Hz, x3_robots_Mbps, vs_raw, PSNR_dB (of the decoded frames).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <string>
#include <vector>

#include "encircle/camera/jpeg.hpp"
#include "encircle/core/quantile.hpp"

namespace {

const cv::Size kSize(640, 480);

std::vector<cv::Mat> natural_frames(int n, std::string& what) {
  std::vector<cv::Mat> out;
  const std::string video = "/usr/share/doc/opencv-doc/examples/data/vtest.avi";
  const std::string still = "/usr/share/doc/opencv-doc/examples/data/building.jpg";
  if (std::filesystem::exists(video)) {
    cv::VideoCapture cap(video);
    cv::Mat f;
    // Every 10th frame: different content across the set.
    for (int i = 0; static_cast<int>(out.size()) < n && cap.read(f); ++i) {
      if (i % 10 != 0) continue;
      cv::Mat r;
      cv::resize(f, r, kSize, 0, 0, cv::INTER_AREA);
      out.push_back(r);
    }
    what = "vtest.avi (surveillance video), every 10th frame, scaled to 640x480";
  }
  if (out.empty() && std::filesystem::exists(still)) {
    cv::Mat r;
    cv::resize(cv::imread(still, cv::IMREAD_COLOR), r, kSize, 0, 0, cv::INTER_AREA);
    out.push_back(r);
    what = "building.jpg scaled to 640x480";
  }
  return out;
}

cv::Mat synthetic_frame() {
  cv::Mat img(kSize, CV_8UC3);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 12.0);
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const double base =
          128 + 60 * std::sin(x * 0.05) * std::cos(y * 0.07) + 30 * ((x / 16 + y / 16) % 2);
      auto& px = img.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c)
        px[c] = cv::saturate_cast<std::uint8_t>(base + 10 * c + noise(rng));
    }
  }
  return img;
}

constexpr double kRateHz = 30.0;
constexpr double kPeriodS = 1.0 / kRateHz;
constexpr double kRawMbps = 640.0 * 480 * 3 * 8 * kRateHz / 1e6;
constexpr double kWifiBudgetMbps = 20.0;
constexpr int kNaturalFrames = 30;

struct Content {
  std::string what;
  std::vector<cv::Mat> frames;
};

/// 0: natural (empty when opencv-doc is not installed), 1: synthetic.
const Content& content(int which) {
  static const std::vector<Content> c = [] {
    std::vector<Content> out(2);
    out[0].frames = natural_frames(kNaturalFrames, out[0].what);
    out[1].what = "synthetic: gradients + checker + Gaussian noise sigma 12";
    out[1].frames = {synthetic_frame()};
    return out;
  }();
  return c.at(static_cast<std::size_t>(which));
}

/// Bytes per frame, bandwidth and PSNR of one content at one quality (untimed).
void stream_counters(benchmark::State& state, const Content& c, int quality) {
  encircle::camera::JpegEncoder enc(quality);
  double bytes = 0, psnr = 0;
  for (const auto& f : c.frames) {
    const auto& b = enc.encode(f);
    const std::vector<std::uint8_t> copy(b.begin(), b.end());
    bytes += static_cast<double>(copy.size());
    psnr += cv::PSNR(f, encircle::camera::decode_image(copy));
  }
  const double n = static_cast<double>(c.frames.size());
  const double mbps = bytes / n * 8 * kRateHz / 1e6;
  state.counters["KB_per_frame"] = bytes / n / 1024.0;
  state.counters["Mbps_30Hz"] = mbps;
  state.counters["x3_robots_Mbps"] = 3 * mbps;
  state.counters["vs_raw"] = mbps / kRawMbps;
  state.counters["PSNR_dB"] = psnr / n;
  // CPU time per frame as a share of the 33.3 ms frame period.
  state.counters["period_share"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kPeriodS,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel(c.what);
}

bool skip_without(benchmark::State& state, const Content& c) {
  if (!c.frames.empty()) return false;
  state.SkipWithError("no opencv-doc sample data: natural content skipped");
  return true;
}

void BM_Encode(benchmark::State& state) {
  const Content& c = content(static_cast<int>(state.range(0)));
  if (skip_without(state, c)) return;
  const int quality = static_cast<int>(state.range(1));
  encircle::camera::JpegEncoder enc(quality);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(enc.encode(c.frames[i++ % c.frames.size()]).size());
  stream_counters(state, c, quality);
}

void BM_Decode(benchmark::State& state) {
  const Content& c = content(static_cast<int>(state.range(0)));
  if (skip_without(state, c)) return;
  const int quality = static_cast<int>(state.range(1));
  encircle::camera::JpegEncoder enc(quality);
  std::vector<std::vector<std::uint8_t>> jpegs;
  for (const auto& f : c.frames) {
    const auto& b = enc.encode(f);
    jpegs.emplace_back(b.begin(), b.end());
  }
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(encircle::camera::decode_image(jpegs[i++ % jpegs.size()]).data);
  stream_counters(state, c, quality);
}

double p90(const std::vector<double>& v) {
  return encircle::quantile(v, 0.9, encircle::QuantileRule::kSample);
}

void codec_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"synthetic", "quality"});
  for (int content = 0; content < 2; ++content) {
    for (int q : {50, 75, 90}) b->Args({content, q});
  }
  b->Unit(benchmark::kMillisecond)->ComputeStatistics("p90", p90);
}
BENCHMARK(BM_Encode)->Apply(codec_args);
BENCHMARK(BM_Decode)->Apply(codec_args);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  cv::setNumThreads(1);
  std::printf(
      "bench_camera: JPEG (cv::imencode / imdecode, OpenCV %s), 640x480 BGR8, 1 thread, CPU time; "
      "natural: %s\nbaselines: frame period %.1f ms; raw BGR8 640x480 @30 Hz = %.0f Mbit/s; WiFi "
      "budget ~%.0f Mbit/s for 3 robots\n",
      CV_VERSION,
      content(0).frames.empty() ? "(no opencv-doc sample data)" : content(0).what.c_str(),
      kPeriodS * 1e3, kRawMbps, kWifiBudgetMbps);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
