// Cost of the simulated camera per 640×480 frame: render (warps + z-buffer, ground truth,
// shading), JPEG encode/decode at the default quality, label/depth PNG encoding.
// Budget it is compared against: 3 cameras × 30 Hz on 2 cores = 22 ms of one core per frame for
// everything (and CoSLAM wants those cores too), so the render should stay at a few ms.
//
// Usage: bench_sim_camera [--frames N] [--threads T] [--dump DIR]
//   --threads: cv::setNumThreads (default 1: one camera per core is how the simulation runs)
//   --dump: also writes the first views as PNG (image, labels ×80, depth mm) for inspection.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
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

// CPU time of this thread: the machine is shared, so wall time would measure the neighbours.
// With --threads 1 OpenCV runs every call in this thread.
struct Clock {
  using time_point = double;
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  }
};
double ms_since(double t0) {
  return Clock::now() - t0;
}

struct Stats {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double median() const { return v.empty() ? 0.0 : encircle::median(v, kRule); }
  double p90() const { return v.empty() ? 0.0 : encircle::quantile(v, 0.9, kRule); }
  static constexpr auto kRule = encircle::QuantileRule::kSample;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace encircle;
  using namespace encircle::sim_camera;
  int frames = 300;
  int threads = 1;
  std::string dump;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (a == "--dump" && i + 1 < argc)
      dump = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--frames N] [--threads T] [--dump DIR]\n", argv[0]);
      return 2;
    }
  }
  cv::setNumThreads(threads);

  auto t0 = Clock::now();
  const Scene scene{SceneOptions{}};
  const double scene_ms = ms_since(t0);
  std::printf(
      "sim_camera benchmark: 640x480, cv threads %d, %d frames per configuration; thread CPU "
      "time\n",
      threads, frames);
  std::printf("scene construction (all textures): %.0f ms, %zu static surfaces\n", scene_ms,
              scene.static_surfaces().size());

  // Typical views: a robot on the 1.92 m orbit (seed 000 §IV-B) looking at the target, which
  // stands on the rectangle; two neighbours 30° away on the same circle.
  const double radius = 1.92;
  const geometry::CameraMount mount;
  const auto view = [&](int k, FrameInputs& in) {
    const double phi = -kPi / 2 + 2.0 * kPi * k / frames;  // once around the target
    const geometry::Pose2D target{1.5, 0.2 * std::sin(0.05 * k), 0.1 * k};
    const auto robot_at = [&](double a) {
      return geometry::Pose2D{target.x_m + radius * std::cos(a), target.y_m + radius * std::sin(a),
                              a + kPi / 2};
    };
    in.target = target;
    in.other_robots = {robot_at(phi - deg_to_rad(30)), robot_at(phi + deg_to_rad(30))};
    return geometry::camera_pose_in_world(robot_at(phi), mount);
  };

  for (int colour = 1; colour >= 0; --colour) {
    RendererOptions ro;
    ro.colour = colour == 1;
    Renderer renderer(scene, ro);
    Stats bytes75, warped, total, raster, geom, shade, jpeg_enc, jpeg_dec, labels_png, depth_png,
        bytes, fast;
    for (int k = 0; k < frames; ++k) {
      FrameInputs in;
      const auto T = view(k, in);
      const Time t = Time::from_seconds(k / 30.0);
      t0 = Clock::now();
      const RenderedFrame f = renderer.render(T, in, t);
      total.add(ms_since(t0));
      raster.add(f.diagnostics.rasterise_ms);
      geom.add(f.diagnostics.geometry_ms);
      shade.add(f.diagnostics.shade_ms);
      warped.add(static_cast<double>(f.diagnostics.pixels_warped));
      t0 = Clock::now();
      const auto jpeg = renderer.encode(f);
      jpeg_enc.add(ms_since(t0));
      bytes.add(static_cast<double>(jpeg.size()));
      bytes75.add(static_cast<double>(encode_jpeg(f.image, 75).size()));
      t0 = Clock::now();
      const cv::Mat back = decode_image(jpeg);
      jpeg_dec.add(ms_since(t0));
      t0 = Clock::now();
      const auto lp = encode_labels_png(f.labels);
      labels_png.add(ms_since(t0));
      t0 = Clock::now();
      const auto dp = encode_depth_png_mm(f.depth_m);
      depth_png.add(ms_since(t0));
      if (k % 10 == 0) {
        cv::Mat grey;
        if (back.channels() == 3) {
          cv::Mat tmp;
          cv::extractChannel(back, tmp, 1);
          grey = tmp;
        } else {
          grey = back;
        }
        std::vector<cv::KeyPoint> kps;
        cv::FAST(grey, kps, 20, true);
        fast.add(static_cast<double>(kps.size()));
      }
      if (!dump.empty() && colour == 1 && k % (frames / 6) == 0) {
        const std::string base = dump + "/view" + std::to_string(k);
        cv::imwrite(base + "_image.png", f.image);
        cv::Mat lab = f.labels * 80;
        cv::imwrite(base + "_labels.png", lab);
        cv::imwrite(base + "_depth_mm.png", depth_to_mm(f.depth_m));
      }
    }
    std::printf("\n[%s]\n", colour ? "BGR8" : "MONO8");
    std::printf(
        "  render total        median %6.2f ms  p90 %6.2f ms   (budget: a few ms; 22 ms/frame = "
        "all of 2 cores at 3x30 Hz)\n",
        total.median(), total.p90());
    std::printf("    warps + z-buffer  median %6.2f ms  warped %.2f x image area\n",
                raster.median(), warped.median() / (640.0 * 480.0));
    std::printf("    labels + depth    median %6.2f ms\n", geom.median());
    std::printf("    colour+noise      median %6.2f ms\n", shade.median());
    std::printf("  JPEG encode q%d     median %6.2f ms  (%.0f kB median)\n", ro.jpeg_quality,
                jpeg_enc.median(), bytes.median() / 1024.0);
    std::printf("  JPEG decode         median %6.2f ms  (at q75: %.0f kB)\n", jpeg_dec.median(),
                bytes75.median() / 1024.0);
    std::printf("  labels PNG encode   median %6.2f ms\n", labels_png.median());
    std::printf("  depth PNG encode    median %6.2f ms\n", depth_png.median());
    std::printf("  FAST(20) corners    median %6.0f per decoded frame (green channel / grey)\n",
                fast.median());
  }
  return 0;
}
