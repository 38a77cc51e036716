// Cost of seed 001 §8–9 per stereo pair at 640×480 on one core: detection (3 balls by HSV + Hough,
// ArUco markers, same-row matching) and the triangulation with the full covariance of every
// target, on a rendered pair (tests/support rendered_pair.hpp) with 3 balls and 2 markers between
// 1.5 and 3 m; and the same with the JPEG decoding of both images the component does first.
// The same in the realistic run's scene (deployment/sim-stereo-nbv-create.yaml): sim_camera's
// textured room with the balls and markers on posts, from 2.2 m in front of the group (the
// Create's first view), where the texture's contours and stray JPEG pixels of the balls' colours
// cost more than on the plain background.
// Goal (issue 11): detection + triangulation ≤ 5 ms per pair. Baseline printed alongside: one
// cv::cvtColor(BGR2HSV) of the full left image, the least any HSV detector does per pair.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>

#include "encircle/camera/jpeg.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"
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

// The realistic run's room, balls and markers (sim-stereo-nbv-create.yaml), the rig 0.45 m up at
// (0.8, 0) looking along +x, rendered and JPEG round-tripped as sim_stereo_camera does.
const t::RenderedPair& room_scene() {
  namespace sc = encircle::sim_camera;
  static const t::RenderedPair p = [] {
    sc::SceneOptions s;
    s.markers.clear();
    const double markers[2][5] = {{0, 3.2, 0.65, 0.45, 0.10}, {1, 3.1, -0.65, 0.35, 0.10}};
    for (const auto& m : markers) {
      sc::ArucoMarker a;
      a.id = static_cast<int>(m[0]);
      a.x_m = m[1];
      a.y_m = m[2];
      a.centre_height_m = m[3];
      a.yaw_rad = CV_PI;  // facing -x, towards the rig
      a.side_m = m[4];
      s.markers.push_back(a);
      s.boxes.push_back({a.x_m, a.y_m, a.yaw_rad, 0.03, a.centre_height_m - a.side_m * 4.0 / 6.0});
    }
    const double balls[3][3] = {{3.0, 0.3, 0.5}, {3.3, -0.3, 0.7}, {2.8, 0.0, 0.3}};
    const std::array<std::uint8_t, 3> bgr[3] = {{40, 40, 210}, {50, 190, 40}, {200, 80, 30}};
    for (int i = 0; i < 3; ++i) {
      sc::Ball b;
      b.centre_world = {balls[i][0], balls[i][1], balls[i][2]};
      b.radius_m = 0.02;
      b.bgr = bgr[i];
      s.balls.push_back(b);
      s.boxes.push_back(
          {b.centre_world.x(), b.centre_world.y(), 0.0, 0.02, b.centre_world.z() - b.radius_m});
    }
    const sc::Scene scene(s);
    sc::RendererOptions ro;
    ro.camera = encircle::geometry::CameraModel::pinhole(kRig.width, kRig.height, kRig.f_px,
                                                         kRig.f_px, kRig.cx_px, kRig.cy_px);
    t::RenderedPair out;
    for (const int side : {0, 1}) {
      ro.seed = static_cast<std::uint64_t>(2 + side);
      sc::Renderer r(scene, ro);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // camera x right = -y, y down = -z, z = +x
      T.translation() = Eigen::Vector3d(0.8, 0.0, 0.45) +
                        T.linear() * Eigen::Vector3d((side - 0.5) * kRig.baseline_m, 0, 0);
      const auto frame = r.render(T, {}, encircle::Time{});
      (side == 0 ? out.left : out.right) = encircle::camera::decode_image(r.encode(frame));
    }
    return out;
  }();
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

void BM_DetectAndTriangulateRoom(benchmark::State& state) {
  st::StereoDetector det(options());
  const auto& p = room_scene();
  for (auto _ : state) detect_and_triangulate(p.left, p.right, det, state);
}
BENCHMARK(BM_DetectAndTriangulateRoom)->Unit(benchmark::kMillisecond);
// Every pair searched whole for markers (marker_search_margin_px 0: what a pair costs when the
// markers moved away from the previous pair's, or at the first pair).
void BM_DetectAndTriangulateRoomWholeImage(benchmark::State& state) {
  auto o = options();
  o.marker_search_margin_px = 0.0;
  st::StereoDetector det(o);
  const auto& p = room_scene();
  for (auto _ : state) detect_and_triangulate(p.left, p.right, det, state);
}
BENCHMARK(BM_DetectAndTriangulateRoomWholeImage)->Unit(benchmark::kMillisecond);

// The split: balls only (HSV + Hough, both images) and markers only (ArUco, both images), with
// the default threshold window and with OpenCV's default windows 3, 13, 23 (before issue 11's
// speed-up).
void detect_only(benchmark::State& state, st::DetectorOptions o, std::size_t expect,
                 const t::RenderedPair& p) {
  st::StereoDetector det(std::move(o));
  for (auto _ : state) {
    const auto res = det.detect(p.left, p.right, {kRig.f_px, kRig.cx_px, kRig.cy_px});
    if (res.matched.size() != expect) state.SkipWithError("unexpected number of matches");
    benchmark::DoNotOptimize(res);
  }
}
void BM_BallsOnly(benchmark::State& state) {
  auto o = options();
  o.markers = false;
  detect_only(state, o, 3, scene());
}
BENCHMARK(BM_BallsOnly)->Unit(benchmark::kMillisecond);
void BM_MarkersOnly(benchmark::State& state) {
  auto o = options();
  o.balls.clear();
  detect_only(state, o, 2, scene());
}
BENCHMARK(BM_MarkersOnly)->Unit(benchmark::kMillisecond);
// Markers only with OpenCV's default threshold windows (3, 13, 23), minimum side and a whole-image
// search: the detector as it was before issue 11's speed-up.
st::DetectorOptions markers_only_opencv_defaults() {
  auto o = options();
  o.balls.clear();
  o.marker_threshold_window_min_px = 3;
  o.marker_threshold_window_max_px = 23;
  o.marker_threshold_window_step_px = 10;
  o.marker_min_side_px = 4.8;
  o.marker_search_margin_px = 0.0;
  return o;
}
void BM_MarkersOnlyOpenCvDefaultWindows(benchmark::State& state) {
  detect_only(state, markers_only_opencv_defaults(), 2, scene());
}
BENCHMARK(BM_MarkersOnlyOpenCvDefaultWindows)->Unit(benchmark::kMillisecond);

void BM_RoomBallsOnly(benchmark::State& state) {
  auto o = options();
  o.markers = false;
  detect_only(state, o, 3, room_scene());
}
BENCHMARK(BM_RoomBallsOnly)->Unit(benchmark::kMillisecond);
void BM_RoomMarkersOnly(benchmark::State& state) {
  auto o = options();
  o.balls.clear();
  detect_only(state, o, 2, room_scene());
}
BENCHMARK(BM_RoomMarkersOnly)->Unit(benchmark::kMillisecond);
void BM_RoomMarkersOnlyOpenCvDefaults(benchmark::State& state) {
  detect_only(state, markers_only_opencv_defaults(), 2, room_scene());
}
BENCHMARK(BM_RoomMarkersOnlyOpenCvDefaults)->Unit(benchmark::kMillisecond);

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
