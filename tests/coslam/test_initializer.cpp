// Multi-camera initialisation with AR-tag scale and world frame (seed 000 §III-A.1) on
// synthetic correspondences: world poses and metric scale recovered, wrong matches rejected,
// tag failures reported; descriptor matching and ArUco detection hand cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/coslam/initializer.hpp"
#include "test_support.hpp"

namespace encircle::coslam {
namespace {

PointDescriptor random_descriptor(std::mt19937_64& rng) {
  PointDescriptor d;
  for (auto& b : d) b = static_cast<std::uint8_t>(rng() & 0xff);
  return d;
}

PointDescriptor flip_bits(PointDescriptor d, int n, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> bit(0, 255);
  for (int i = 0; i < n; ++i) {
    const int k = bit(rng);
    d[static_cast<std::size_t>(k / 8)] ^= static_cast<std::uint8_t>(1u << (k % 8));
  }
  return d;
}

// Markers like the simulation's defaults: 0.2 m squares facing −y (towards the cameras), at
// different heights so they are not coplanar. Corners in cv::aruco order seen from the front
// (−y side): top-left has the smaller x.
std::vector<KnownMarker> test_markers() {
  const double h = 0.1;
  const std::vector<Eigen::Vector3d> centres{
      {0.55, 0.5, 0.3}, {0.95, 0.7, 0.65}, {1.35, 0.5, 0.35}, {0.95, 0.35, 0.14}};
  std::vector<KnownMarker> out;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Eigen::Vector3d c = centres[i];
    KnownMarker m;
    m.id = static_cast<int>(i);
    m.corners_world = {c + Eigen::Vector3d(-h, 0, h), c + Eigen::Vector3d(h, 0, h),
                       c + Eigen::Vector3d(h, 0, -h), c + Eigen::Vector3d(-h, 0, -h)};
    out.push_back(m);
  }
  return out;
}

struct SyntheticInit {
  std::vector<Eigen::Isometry3d> T_true;
  std::vector<Eigen::Vector3d> X_true;  // point i has track id i + 1 in every camera
  std::vector<InitCamera> cameras;
};

// Robots 1 m apart on y = −1.92, cameras 0.45 m high aimed at (0.5, 0.3, 0.45): the seed 000
// start. Scene: 1500 points in the room ahead (floor, walls and clutter), seen with σ = 0.5 px.
SyntheticInit make_scene(int nc, std::mt19937_64& rng, double sigma_px = 0.5,
                         double wrong_match_ratio = 0.0) {
  SyntheticInit s;
  const geometry::CameraModel& K = testing::kCamera;
  std::normal_distribution<double> noise(0.0, sigma_px), corner_noise(0.0, 0.2);
  std::uniform_real_distribution<double> ux(-3.0, 4.0), uy(0.0, 4.5), uz(0.0, 2.5), u01(0.0, 1.0);
  for (int c = 0; c < nc; ++c) {
    const double x = (c - 0.5 * (nc - 1)) * 1.0;
    s.T_true.push_back(
        testing::look_at(Eigen::Vector3d(x, -1.92, 0.45), Eigen::Vector3d(0.5, 0.3, 0.45)));
  }
  std::vector<PointDescriptor> desc;
  for (int i = 0; i < 1500; ++i) {
    Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    if (u01(rng) < 0.4) p.z() = 0.0;  // floor
    s.X_true.push_back(p);
    desc.push_back(random_descriptor(rng));
  }
  s.cameras.resize(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    InitCamera& cam = s.cameras[static_cast<std::size_t>(c)];
    cam.camera = K;
    for (std::size_t i = 0; i < s.X_true.size(); ++i) {
      const Eigen::Vector3d pc = s.T_true[static_cast<std::size_t>(c)] * s.X_true[i];
      if (pc.z() < 0.3) continue;
      const Eigen::Vector2d uv = K.project_ideal(pc);
      if (!K.contains(uv, 5.0)) continue;
      InitFeature f;
      f.track_id = i + 1;
      f.uv_px = uv + Eigen::Vector2d(noise(rng), noise(rng));
      f.descriptor = flip_bits(desc[i], 12, rng);
      cam.features.push_back(f);
    }
    // Clutter: features with descriptors nobody else has.
    for (int k = 0; k < 150; ++k) {
      InitFeature f;
      f.track_id = 100000 + static_cast<std::uint64_t>(k);
      f.uv_px = Eigen::Vector2d(u01(rng) * 639.0, u01(rng) * 479.0);
      f.descriptor = random_descriptor(rng);
      cam.features.push_back(f);
    }
    // Wrong matches: swap descriptors of random feature pairs in cameras ≥ 1.
    if (c >= 1 && wrong_match_ratio > 0.0) {
      const auto n = cam.features.size();
      std::uniform_int_distribution<std::size_t> pick(0, n - 1);
      for (std::size_t k = 0;
           k < static_cast<std::size_t>(wrong_match_ratio * static_cast<double>(n) / 2.0); ++k) {
        std::swap(cam.features[pick(rng)].descriptor, cam.features[pick(rng)].descriptor);
      }
    }
    for (const KnownMarker& km : test_markers()) {
      MarkerObservation mo;
      mo.id = km.id;
      bool inside = true;
      for (std::size_t k = 0; k < 4; ++k) {
        const Eigen::Vector3d pc = s.T_true[static_cast<std::size_t>(c)] * km.corners_world[k];
        mo.corners_px[k] =
            K.project_ideal(pc) + Eigen::Vector2d(corner_noise(rng), corner_noise(rng));
        inside = inside && pc.z() > 0 && K.contains(mo.corners_px[k]);
      }
      if (inside) cam.markers.push_back(mo);
    }
  }
  return s;
}

InitializerOptions options_for_test() {
  InitializerOptions o;
  o.markers = test_markers();
  o.pixel_sigma_px = 0.5;
  return o;
}

void expect_poses_near_truth(const SyntheticInit& s, const InitResult& r, double pos_tol_m,
                             double rot_tol_rad) {
  for (std::size_t c = 0; c < s.T_true.size(); ++c) {
    const Eigen::Isometry3d e = r.T_camera_world[c].inverse(), t = s.T_true[c].inverse();
    EXPECT_LT((e.translation() - t.translation()).norm(), pos_tol_m) << "camera " << c;
    EXPECT_LT(so3_log(e.linear() * t.linear().transpose()).norm(), rot_tol_rad) << "camera " << c;
  }
}

double mean_point_error(const SyntheticInit& s, const InitResult& r) {
  double sum = 0.0;
  int n = 0;
  for (const InitPoint& p : r.points) {
    const std::uint64_t id = p.track_id[0] != 0 ? p.track_id[0] : p.track_id[1];
    if (id == 0 || id > s.X_true.size()) continue;
    sum += (p.p_world - s.X_true[id - 1]).norm();
    ++n;
  }
  return n > 0 ? sum / n : 1e9;
}

TEST(Initializer, TwoCamerasRecoverWorldPosesAndScale) {
  // Error budget: tag corners at ~2.4 m triangulated over a 1 m baseline with 0.2 px corner
  // noise have σ_depth ≈ z²·0.2·√2/(f·b) ≈ 2.5 mm; Umeyama over 16 corners spread ~0.4 m then
  // leaves ~2 mrad of rotation and ~0.2 % of scale, i.e. ≈ 5–8 mm at the cameras (2.4 m from
  // the tags). With only two tags in view the rotation about the line through them is weakly
  // held (measured up to 9 mrad). Over 10 scenes: mean camera error < 1 cm, worst < 2.5 cm;
  // rotation mean < 5 mrad, worst < 12 mrad; the metric baseline (truth 1 m) within 1 %.
  double sum_err = 0.0, max_err = 0.0, rot_sum = 0.0;
  int n = 0;
  for (int trial = 0; trial < 10; ++trial) {
    std::mt19937_64 rng(810 + static_cast<std::uint64_t>(trial));
    const SyntheticInit s = make_scene(2, rng);
    const InitResult r = initialize_map(s.cameras, options_for_test());
    ASSERT_TRUE(r.ok) << "trial " << trial << ": " << r.failure;
    EXPECT_GE(r.marker_ids_used.size(), 2u);
    EXPECT_LT(r.tag_fit.rms, 0.006);
    expect_poses_near_truth(s, r, 0.025, 0.012);
    for (std::size_t c = 0; c < 2; ++c) {
      rot_sum += so3_log(r.T_camera_world[c].linear().transpose() * s.T_true[c].linear()).norm();
      const double e =
          (r.T_camera_world[c].inverse().translation() - s.T_true[c].inverse().translation())
              .norm();
      sum_err += e;
      max_err = std::max(max_err, e);
      ++n;
    }
    const double baseline =
        (r.T_camera_world[0].inverse().translation() - r.T_camera_world[1].inverse().translation())
            .norm();
    EXPECT_NEAR(baseline, 1.0, 0.01) << "trial " << trial;
    EXPECT_GT(r.points.size(), 300u);
    EXPECT_LT(mean_point_error(s, r), 0.04);  // points up to 6.5 m: σ_depth ≈ 4 cm there
    EXPECT_LT(r.ba_final_rms_px, 0.5);        // ≈ σ·√(1/4) = 0.25 px for two-view points
  }
  EXPECT_LT(sum_err / n, 0.01);
  EXPECT_LT(max_err, 0.025);
  EXPECT_LT(rot_sum / n, 0.005);
}

TEST(Initializer, ThreeCamerasRecoverWorldPoses) {
  std::mt19937_64 rng(82);
  const SyntheticInit s = make_scene(3, rng);
  const InitResult r = initialize_map(s.cameras, options_for_test());
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_EQ(r.pairs.size(), 2u);
  EXPECT_GT(r.pairs[1].inliers, 100);  // camera 2 registered by PnP
  expect_poses_near_truth(s, r, 0.01, 0.005);
  // Points seen by all three cameras exist.
  int three = 0;
  for (const InitPoint& p : r.points) three += p.track_id[0] && p.track_id[1] && p.track_id[2];
  EXPECT_GT(three, 100);
}

TEST(Initializer, WrongMatchesAreRejected) {
  // 20 % of camera 1's descriptors swapped between random features: wrong matches are removed
  // by the essential-matrix RANSAC and the χ² gates; the points left are right.
  std::mt19937_64 rng(83);
  const SyntheticInit s = make_scene(2, rng, 0.5, 0.2);
  const InitResult r = initialize_map(s.cameras, options_for_test());
  ASSERT_TRUE(r.ok) << r.failure;
  expect_poses_near_truth(s, r, 0.015, 0.005);
  int wrong = 0;
  for (const InitPoint& p : r.points) wrong += p.track_id[0] != p.track_id[1];
  EXPECT_LT(wrong, 3) << "of " << r.points.size();
}

TEST(Initializer, TooFewTagsFails) {
  std::mt19937_64 rng(84);
  SyntheticInit s = make_scene(2, rng);
  InitializerOptions o = options_for_test();
  o.min_markers = 5;  // only 4 exist
  const InitResult r = initialize_map(s.cameras, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("too few tags"), std::string::npos) << r.failure;
}

TEST(Initializer, MisplacedTagIsCaughtByTheResidualGate) {
  // Tag 1's world coordinates are 0.2 m off: the similarity cannot fit all corners, the RMS
  // residual (≈ 0.2·√(4/16)·… ≥ 5 cm) exceeds the 2 cm gate.
  std::mt19937_64 rng(85);
  const SyntheticInit s = make_scene(2, rng);
  InitializerOptions o = options_for_test();
  for (auto& c : o.markers[1].corners_world) c.x() += 0.2;
  const InitResult r = initialize_map(s.cameras, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("residual RMS"), std::string::npos) << r.failure;
}

TEST(Initializer, NoMatchesFailsWithReason) {
  std::mt19937_64 rng(86);
  SyntheticInit s = make_scene(2, rng);
  for (InitFeature& f : s.cameras[1].features) f.descriptor = random_descriptor(rng);
  const InitResult r = initialize_map(s.cameras, options_for_test());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("too few matches"), std::string::npos) << r.failure;
}

TEST(Initializer, RejectsBadInput) {
  std::mt19937_64 rng(87);
  const SyntheticInit s = make_scene(2, rng);
  InitializerOptions o = options_for_test();
  o.markers.clear();
  EXPECT_THROW(initialize_map(s.cameras, o), InvalidArgument);
  EXPECT_THROW(initialize_map(std::span<const InitCamera>(s.cameras.data(), 1), options_for_test()),
               InvalidArgument);
}

TEST(Descriptors, HammingDistanceHandValues) {
  PointDescriptor a{}, b{};
  EXPECT_EQ(hamming_distance(a, b), 0);
  b[0] = 0xff;   // 8 bits
  b[31] = 0x01;  // 1 bit
  EXPECT_EQ(hamming_distance(a, b), 9);
  b.fill(0xff);
  EXPECT_EQ(hamming_distance(a, b), 256);
}

TEST(Descriptors, MutualBestMatchesWithRatioTest) {
  // a0 ≈ b1 (2 bits), a1 ≈ b0 (3 bits); a2 is equally close to b2 and b3 (ratio test drops it).
  std::mt19937_64 rng(88);
  const PointDescriptor d0 = random_descriptor(rng), d1 = random_descriptor(rng),
                        d2 = random_descriptor(rng);
  std::vector<PointDescriptor> a{d0, d1, d2};
  PointDescriptor d2a = d2, d2b = d2;
  d2a[0] ^= 0x03;
  d2b[1] ^= 0x03;
  std::vector<PointDescriptor> b{flip_bits(d1, 3, rng), flip_bits(d0, 2, rng), d2a, d2b};
  const auto m = match_descriptors(a, b, 60, 0.8);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0], std::make_pair(0, 1));
  EXPECT_EQ(m[1], std::make_pair(1, 0));
}

TEST(Markers, DetectsADrawnMarkerAtItsCorners) {
  // Marker id 7 of DICT_4X4_50 drawn 120 px wide (6 cells of 20 px incl. the black border) at
  // (200, 150) on white: corners at the black square's outer corners, (199.5, 149.5) … in the
  // OpenCV pixel-centre convention (the square covers pixels 200..319).
  cv::Mat img(480, 640, CV_8UC1, cv::Scalar(255));
  cv::Mat marker;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), 7, 120, marker,
                        1);
  marker.copyTo(img(cv::Rect(200, 150, 120, 120)));
  const auto found = detect_markers(img);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].id, 7);
  constexpr double kTol = 1.0;  // px
  EXPECT_NEAR(found[0].corners_px[0].x(), 199.5, kTol);
  EXPECT_NEAR(found[0].corners_px[0].y(), 149.5, kTol);
  EXPECT_NEAR(found[0].corners_px[2].x(), 319.5, kTol);
  EXPECT_NEAR(found[0].corners_px[2].y(), 269.5, kTol);
  EXPECT_THROW(detect_markers(cv::Mat()), InvalidArgument);
}

}  // namespace
}  // namespace encircle::coslam
