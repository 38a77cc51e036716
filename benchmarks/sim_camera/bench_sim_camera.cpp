// Cost of the simulated camera per 640×480 frame: render (warps + z-buffer, ground truth,
// shading), JPEG encode/decode at the default quality, label/depth PNG encoding.
// Budget it is compared against: 3 cameras × 30 Hz on 2 cores = 22 ms of one core per frame for
// everything (and CoSLAM wants those cores too), so the render should stay at a few ms: counter
// budget_share (the CPU time per frame over those 22 ms).
//
// Google Benchmark, CPU time (cv::setNumThreads(1) unless --threads: one camera per core is how
// the simulation runs). One iteration = one frame; the views go once around the target in
// --frames steps (default 300): a robot on the 1.92 m orbit (seed 000 §IV-B) looking at the
// target on its rectangle, two neighbours 30° away on the same circle.
//   BM_SceneConstruction          the scene with all its textures
//   BM_Render/colour:<0|1>        MONO8 / BGR8; counters: the stages' CPU time per frame
//                                 (rasterise_ms = warps + z-buffer, geometry_ms = labels + depth,
//                                 shade_ms = colour + noise), warped_area (pixels warped over the
//                                 image area), fast_corners (FAST(20) on the decoded frame: green
//                                 channel / grey)
//   BM_JpegEncode/colour:<0|1>    at the renderer's default quality; kB_per_frame, kB_at_q75
//   BM_JpegDecode/colour:<0|1>
//   BM_LabelsPng, BM_DepthPng     the ground-truth images
// Median and p90 over repetitions: --benchmark_repetitions=5 (p90 is a statistic of its own).
//
// Usage: bench_sim_camera [benchmark flags] [--frames N] [--threads T] [--dump DIR]
//   --dump: also writes six views (BGR8) as PNG (image, labels ×80, depth mm) for inspection.
// The encoders run on 30 of the views (rendered once).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "encircle/core/quantile.hpp"
#include "encircle/sim_camera/encoding.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"

namespace {

using namespace encircle;
using namespace encircle::sim_camera;

constexpr double kBudgetS = 0.022;  // 22 ms of one core per frame: 2 cores at 3 x 30 Hz
int g_frames = 300;

const Scene& scene() {
  static const Scene s{SceneOptions{}};
  return s;
}

/// View k of g_frames: the camera pose and the moving things.
Eigen::Isometry3d view(int k, FrameInputs& in) {
  const double radius = 1.92;
  const geometry::CameraMount mount;
  const double phi = -kPi / 2 + 2.0 * kPi * k / g_frames;  // once around the target
  const geometry::Pose2D target{1.5, 0.2 * std::sin(0.05 * k), 0.1 * k};
  const auto robot_at = [&](double a) {
    return geometry::Pose2D{target.x_m + radius * std::cos(a), target.y_m + radius * std::sin(a),
                            a + kPi / 2};
  };
  in.target = target;
  in.other_robots = {robot_at(phi - deg_to_rad(30)), robot_at(phi + deg_to_rad(30))};
  return geometry::camera_pose_in_world(robot_at(phi), mount);
}

RendererOptions renderer_options(const benchmark::State& state) {
  RendererOptions ro;
  ro.colour = state.range(0) == 1;
  return ro;
}

/// The encoders' inputs: kEncodedViews views spread over the orbit, rendered once (the image
/// and the ground-truth buffers only: 300 whole frames would hold about a gigabyte).
constexpr int kEncodedViews = 30;
struct Images {
  cv::Mat image, labels, depth_m;
};
const std::vector<Images>& rendered(bool colour) {
  static std::vector<Images> frames[2];
  auto& f = frames[colour ? 1 : 0];
  if (f.empty()) {
    RendererOptions ro;
    ro.colour = colour;
    Renderer renderer(scene(), ro);
    for (int i = 0; i < kEncodedViews; ++i) {
      const int k = i * g_frames / kEncodedViews;
      FrameInputs in;
      const auto T = view(k, in);
      const RenderedFrame r = renderer.render(T, in, Time::from_seconds(k / 30.0));
      f.push_back({r.image, r.labels, r.depth_m});
    }
  }
  return f;
}

void budget_counter(benchmark::State& state) {
  state.counters["budget_share"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kBudgetS,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_SceneConstruction(benchmark::State& state) {
  std::size_t surfaces = 0;
  for (auto _ : state) {
    const Scene s{SceneOptions{}};
    surfaces = s.static_surfaces().size();
  }
  state.counters["static_surfaces"] = static_cast<double>(surfaces);
}
BENCHMARK(BM_SceneConstruction)->Unit(benchmark::kMillisecond);

void BM_Render(benchmark::State& state) {
  Renderer renderer(scene(), renderer_options(state));
  double raster = 0, geom = 0, shade = 0, warped = 0, corners = 0;
  int n = 0, sampled = 0;
  for (auto _ : state) {
    FrameInputs in;
    const int k = n % g_frames;
    const auto T = view(k, in);
    const RenderedFrame f = renderer.render(T, in, Time::from_seconds(k / 30.0));
    state.PauseTiming();
    raster += f.diagnostics.rasterise_ms;
    geom += f.diagnostics.geometry_ms;
    shade += f.diagnostics.shade_ms;
    warped += static_cast<double>(f.diagnostics.pixels_warped) / (640.0 * 480.0);
    if (n % 10 == 0) {
      const cv::Mat back = decode_image(renderer.encode(f));
      cv::Mat grey;
      if (back.channels() == 3) {
        cv::extractChannel(back, grey, 1);
      } else {
        grey = back;
      }
      std::vector<cv::KeyPoint> kps;
      cv::FAST(grey, kps, 20, true);
      corners += static_cast<double>(kps.size());
      ++sampled;
    }
    ++n;
    state.ResumeTiming();
  }
  state.counters["rasterise_ms"] = raster / n;
  state.counters["geometry_ms"] = geom / n;
  state.counters["shade_ms"] = shade / n;
  state.counters["warped_area"] = warped / n;
  state.counters["fast_corners"] = sampled ? corners / sampled : 0.0;
  budget_counter(state);
  state.SetLabel(state.range(0) ? "BGR8" : "MONO8");
}

void BM_JpegEncode(benchmark::State& state) {
  const RendererOptions ro = renderer_options(state);
  const auto& frames = rendered(ro.colour);
  double bytes = 0, bytes75 = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& f = frames[i++ % frames.size()];
    const auto jpeg = encode_jpeg(f.image, ro.jpeg_quality);  // Renderer::encode
    state.PauseTiming();
    bytes += static_cast<double>(jpeg.size());
    bytes75 += static_cast<double>(encode_jpeg(f.image, 75).size());
    state.ResumeTiming();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["kB_per_frame"] = bytes / n / 1024.0;
  state.counters["kB_at_q75"] = bytes75 / n / 1024.0;
  budget_counter(state);
  state.SetLabel(std::string(ro.colour ? "BGR8" : "MONO8") + ", q" +
                 std::to_string(ro.jpeg_quality));
}

void BM_JpegDecode(benchmark::State& state) {
  const RendererOptions ro = renderer_options(state);
  std::vector<std::vector<std::uint8_t>> jpegs;
  for (const auto& f : rendered(ro.colour)) jpegs.push_back(encode_jpeg(f.image, ro.jpeg_quality));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(decode_image(jpegs[i++ % jpegs.size()]).data);
  budget_counter(state);
  state.SetLabel(std::string(ro.colour ? "BGR8" : "MONO8") + ", q" +
                 std::to_string(ro.jpeg_quality));
}

void BM_LabelsPng(benchmark::State& state) {
  const auto& frames = rendered(false);
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(encode_labels_png(frames[i++ % frames.size()].labels).size());
  budget_counter(state);
}
BENCHMARK(BM_LabelsPng)->Unit(benchmark::kMillisecond);

void BM_DepthPng(benchmark::State& state) {
  const auto& frames = rendered(false);
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(encode_depth_png_mm(frames[i++ % frames.size()].depth_m).size());
  budget_counter(state);
}
BENCHMARK(BM_DepthPng)->Unit(benchmark::kMillisecond);

double p90(const std::vector<double>& v) {
  return encircle::quantile(v, 0.9, encircle::QuantileRule::kSample);
}

void per_colour(benchmark::internal::Benchmark* b) {
  b->ArgName("colour")
      ->Arg(1)
      ->Arg(0)
      ->Unit(benchmark::kMillisecond)
      ->ComputeStatistics("p90", p90);
}
BENCHMARK(BM_Render)->Apply(per_colour);
BENCHMARK(BM_JpegEncode)->Apply(per_colour);
BENCHMARK(BM_JpegDecode)->Apply(per_colour);

/// Six of the encoded views (BGR8) as PNG: image, labels ×80, depth in mm.
void dump(const std::string& dir) {
  for (int i = 0; i < kEncodedViews; i += kEncodedViews / 6) {
    const Images& f = rendered(true)[static_cast<std::size_t>(i)];
    const std::string base = dir + "/view" + std::to_string(i * g_frames / kEncodedViews);
    cv::imwrite(base + "_image.png", f.image);
    cv::Mat lab = f.labels * 80;
    cv::imwrite(base + "_labels.png", lab);
    cv::imwrite(base + "_depth_mm.png", depth_to_mm(f.depth_m));
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  int threads = 1;
  std::string dump_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) {
      g_frames = std::atoi(argv[++i]);
    } else if (a == "--threads" && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (a == "--dump" && i + 1 < argc) {
      dump_dir = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [benchmark flags] [--frames N] [--threads T] [--dump DIR]\n",
                   argv[0]);
      return 2;
    }
  }
  if (g_frames < 1 || threads < 1) {
    std::fprintf(stderr, "bench_sim_camera: --frames and --threads must be >= 1\n");
    return 2;
  }
  cv::setNumThreads(threads);
  std::printf(
      "bench_sim_camera: 640x480, cv threads %d, %d views around the target; budget %.0f "
      "ms of one core per frame\n",
      threads, g_frames, kBudgetS * 1e3);
  if (!dump_dir.empty()) dump(dump_dir);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
