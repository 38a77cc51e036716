// Duplicate map points merged (map.hpp unify_points, Map::merge; the original's checkUnify):
// a hand-made map in which every world point is held twice — an old point that camera 0
// triangulated and lost, a new one camera 1 triangulated later and observes now — is merged into
// the old ids; look-alikes (the same descriptor at another depth on the same ray, another
// descriptor at the same place, two candidates alike, two points one camera sees at once, a
// point not yet static) are not.
#include <gtest/gtest.h>

#include <random>

#include "encircle/core/check.hpp"
#include "encircle/coslam/map.hpp"
#include "test_support.hpp"

namespace encircle::coslam {
namespace {

using testing::kCamera;
using testing::look_at;

PointDescriptor random_descriptor(std::mt19937_64& rng) {
  PointDescriptor d{};
  std::uniform_int_distribution<int> b(0, 255);
  for (auto& x : d) x = static_cast<std::uint8_t>(b(rng));
  return d;
}

PointDescriptor flip_bits(PointDescriptor d, int n, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> bit(0, 255);
  std::vector<bool> done(256, false);
  for (int k = 0; k < n;) {
    const int i = bit(rng);
    if (done[static_cast<std::size_t>(i)]) continue;
    done[static_cast<std::size_t>(i)] = true;
    d[static_cast<std::size_t>(i / 8)] ^= static_cast<std::uint8_t>(1u << (i % 8));
    ++k;
  }
  return d;
}

// Camera 0 saw the points from A (frame 0) and B (frame 30) and lost them; camera 1 saw them
// from C (frame 70) and sees them now from E (frame 100). Pixels with 0.3 px noise (σ = 1).
struct Scene {
  std::mt19937_64 rng{11};
  std::normal_distribution<double> noise{0.0, 0.3};
  const Eigen::Isometry3d A = look_at({-0.6, 0.0, 1.0}, {0.0, 4.0, 1.0});
  const Eigen::Isometry3d B = look_at({-0.3, 0.0, 1.0}, {0.0, 4.0, 1.0});
  const Eigen::Isometry3d C = look_at({0.3, 0.0, 1.0}, {0.0, 4.0, 1.0});
  const Eigen::Isometry3d E = look_at({0.6, 0.0, 1.0}, {0.0, 4.0, 1.0});
  static constexpr std::uint64_t kNow = 100;
  Map map{2};
  std::unordered_map<std::uint64_t, std::vector<CurrentView>> views;
  std::vector<Eigen::Vector3d> truth;

  View view(const Eigen::Isometry3d& T, const Eigen::Vector3d& x) {
    return View{T, &kCamera,
                kCamera.project_ideal(T * x) + Eigen::Vector2d(noise(rng), noise(rng))};
  }

  // A point triangulated from two views of `cam` (samples at f0 and f1, linked to `track` at
  // f1); unlinked again when `lost`.
  std::uint64_t add(int cam, const Eigen::Isometry3d& T0, std::uint64_t f0,
                    const Eigen::Isometry3d& T1, std::uint64_t f1, const Eigen::Vector3d& x,
                    std::uint64_t track, const PointDescriptor& d, bool lost,
                    PointClass cls = PointClass::kStatic) {
    const View v0 = view(T0, x), v1 = view(T1, x);
    const std::vector<View> vs{v0, v1};
    const Triangulation t = triangulate(vs);
    EXPECT_TRUE(t.ok());
    const std::vector<CurrentView> cv{CurrentView{cam, track, v1}};
    const std::uint64_t id = map.add_point(t.p_world, t.covariance_m2, cv, f1, cls);
    MapPoint& p = *map.find(id);
    p.samples.insert(p.samples.begin(), PointSample{cam, f0, v0});
    p.descriptor = d;
    p.has_descriptor = true;
    if (lost) {
      map.on_track_lost(cam, track);
    } else {
      views[id] = cv;
    }
    return id;
  }

  std::vector<UnifyCamera> cameras() const {
    return {UnifyCamera{true, B, &kCamera}, UnifyCamera{true, E, &kCamera}};
  }
  UnifyStats unify(bool refit = false) {
    return unify_points(map, cameras(), views, kNow, UnifyOptions{.enabled = true, .refit = refit},
                        12);
  }
};

std::vector<Eigen::Vector3d> wall_points(int n) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) out.emplace_back(u(rng), 4.0 + 0.4 * u(rng), 1.0 + 0.5 * u(rng));
  return out;
}

class UnifyDuplicates : public ::testing::TestWithParam<bool> {};

TEST_P(UnifyDuplicates, AreMergedIntoTheOlderPoint) {
  const bool refit = GetParam();
  Scene s;
  const auto xs = wall_points(25);
  std::vector<std::uint64_t> old_ids, new_ids;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const PointDescriptor d = random_descriptor(s.rng);
    old_ids.push_back(s.add(0, s.A, 0, s.B, 30, xs[i], 100 + i, d, /*lost=*/true));
  }
  for (std::size_t i = 0; i < xs.size(); ++i) {
    // The same feature re-detected: its descriptor differs by a few bits.
    const PointDescriptor d = flip_bits(s.map.find(old_ids[i])->descriptor, 12, s.rng);
    new_ids.push_back(s.add(1, s.C, 70, s.E, Scene::kNow, xs[i], 200 + i, d, false));
  }
  ASSERT_EQ(s.map.size(), 50u);
  std::vector<Eigen::Vector3d> old_p;
  std::vector<Eigen::Matrix3d> old_cov;
  for (const std::uint64_t id : old_ids) {
    old_p.push_back(s.map.find(id)->p_world);
    old_cov.push_back(s.map.find(id)->covariance_m2);
  }
  const UnifyStats st = s.unify(refit);
  EXPECT_EQ(st.candidates, 25);
  EXPECT_EQ(st.rejected_fit, 0);
  EXPECT_EQ(st.merged, 25);
  ASSERT_EQ(st.merges.size(), 25u);
  ASSERT_EQ(st.unseen_frames.size(), 25u);
  for (const std::uint64_t u : st.unseen_frames) EXPECT_EQ(u, 70u);  // last seen at frame 30
  EXPECT_EQ(s.map.size(), 25u);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const MapPoint* kept = s.map.find(old_ids[i]);
    ASSERT_NE(kept, nullptr) << i;
    EXPECT_EQ(s.map.find(new_ids[i]), nullptr) << i;
    // Camera 1's track now belongs to the old point, with its view this frame.
    EXPECT_EQ(kept->track_id[1], 200 + i);
    EXPECT_EQ(kept->track_id[0], 0u);
    EXPECT_EQ(s.map.point_of_track(1, 200 + i), kept);
    ASSERT_EQ(s.views.count(old_ids[i]), 1u);
    EXPECT_EQ(s.views.count(new_ids[i]), 0u);
    EXPECT_EQ(s.views[old_ids[i]].size(), 1u);
    // Both histories, in frame order; the older position kept, or (refit) the joint one, more
    // certain than either alone.
    ASSERT_EQ(kept->samples.size(), 4u);
    if (refit) {
      EXPECT_LT((kept->p_world - xs[i]).norm(), 0.03) << i;
      EXPECT_NE(kept->p_world, old_p[i]) << i;
      EXPECT_LT(kept->covariance_m2.trace(), old_cov[i].trace()) << i;
    } else {
      EXPECT_EQ(kept->p_world, old_p[i]) << i;
      EXPECT_EQ(kept->covariance_m2, old_cov[i]) << i;
    }
    EXPECT_EQ(kept->samples.front().frame, 0u);
    EXPECT_EQ(kept->samples.back().frame, Scene::kNow);
    EXPECT_EQ(kept->last_seen_frame, Scene::kNow);
    EXPECT_STREQ(kept->last_decision, "merged");
    EXPECT_EQ(kept->point_class, PointClass::kStatic);
  }
  // A second pass finds nothing left to merge.
  const UnifyStats again = s.unify(refit);
  EXPECT_EQ(again.candidates, 0);
  EXPECT_EQ(again.merged, 0);
}

INSTANTIATE_TEST_SUITE_P(KeepOlderOrRefit, UnifyDuplicates, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return i.param ? "Refit" : "KeepOlder";
                         });

TEST(UnifyPoints, TheSameDescriptorAtAnotherDepthOnTheSameRayIsNotMerged) {
  Scene s;
  const auto xs = wall_points(10);
  const Eigen::Vector3d centre_E = s.E.inverse().translation();
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const PointDescriptor d = random_descriptor(s.rng);
    s.add(0, s.A, 0, s.B, 30, xs[i], 100 + i, d, true);
    // Repetitive texture: the same appearance 0.8 m further along camera 1's current ray, so it
    // projects where the old point does — but camera 1's earlier view and camera 0's disagree.
    const Eigen::Vector3d far = xs[i] + 0.8 * (xs[i] - centre_E).normalized();
    s.add(1, s.C, 70, s.E, Scene::kNow, far, 200 + i, d, false);
  }
  const UnifyStats st = s.unify();
  EXPECT_EQ(st.merged, 0);
  EXPECT_EQ(st.rejected_fit, st.candidates);
  EXPECT_GT(st.candidates, 0);  // the projection and descriptor tests alone would merge them
  EXPECT_EQ(s.map.size(), 20u);
}

TEST(UnifyPoints, LookAlikesThatAreNotOnePointStaySeparate) {
  const auto xs = wall_points(10);
  {  // Another descriptor at the same place: a different feature.
    Scene s;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      s.add(0, s.A, 0, s.B, 30, xs[i], 100 + i, random_descriptor(s.rng), true);
      s.add(1, s.C, 70, s.E, Scene::kNow, xs[i], 200 + i, random_descriptor(s.rng), false);
    }
    const UnifyStats st = s.unify();
    EXPECT_EQ(st.candidates, 0);
    EXPECT_EQ(s.map.size(), 20u);
  }
  {  // Two new points alike, 2 mm apart, both where the old one projects: ambiguous.
    Scene s;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const PointDescriptor d = random_descriptor(s.rng);
      s.add(0, s.A, 0, s.B, 30, xs[i], 100 + i, d, true);
      s.add(1, s.C, 70, s.E, Scene::kNow, xs[i], 200 + i, flip_bits(d, 10, s.rng), false);
      s.add(1, s.C, 70, s.E, Scene::kNow, xs[i] + Eigen::Vector3d(0.002, 0.0, 0.0), 300 + i,
            flip_bits(d, 10, s.rng), false);
    }
    const UnifyStats st = s.unify();
    EXPECT_EQ(st.merged, 0);
    EXPECT_EQ(s.map.size(), 30u);
  }
  {  // Camera 0 sees both points at once, through two tracks: they are two points.
    Scene s;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const PointDescriptor d = random_descriptor(s.rng);
      s.add(0, s.A, 0, s.B, Scene::kNow, xs[i], 100 + i, d, /*lost=*/false);
      const std::uint64_t q = s.add(1, s.C, 70, s.E, Scene::kNow, xs[i], 200 + i, d, false);
      s.map.link(q, 0, 400 + i);
    }
    const UnifyStats st = s.unify();
    EXPECT_EQ(st.candidates, 0);
    EXPECT_EQ(s.map.size(), 20u);
  }
  {  // A new point not yet confirmed static (or dynamic) is left to the classifier.
    Scene s;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const PointDescriptor d = random_descriptor(s.rng);
      s.add(0, s.A, 0, s.B, 30, xs[i], 100 + i, d, true);
      s.add(1, s.C, 70, s.E, Scene::kNow, xs[i], 200 + i, d, false,
            i % 2 == 0 ? PointClass::kUncertain : PointClass::kDynamic);
    }
    const UnifyStats st = s.unify();
    EXPECT_EQ(st.candidates, 0);
    EXPECT_EQ(s.map.size(), 20u);
  }
}

TEST(UnifyPoints, BadInputIsRefusedByName) {
  Scene s;
  const std::vector<UnifyCamera> one{UnifyCamera{true, s.E, &kCamera}};
  try {
    unify_points(s.map, one, s.views, 0, UnifyOptions{}, 12);
    FAIL() << "one camera for a map of two accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("1 cameras for a map of 2"), std::string::npos)
        << e.what();
  }
  const std::vector<UnifyCamera> no_model{UnifyCamera{true, s.B, &kCamera},
                                          UnifyCamera{true, s.E, nullptr}};
  try {
    unify_points(s.map, no_model, s.views, 0, UnifyOptions{}, 12);
    FAIL() << "a usable camera without a model accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("camera 1 is usable but has no model"), std::string::npos)
        << e.what();
  }
  for (const UnifyOptions& bad : {UnifyOptions{.interval_frames = 0},
                                  UnifyOptions{.max_hamming = 257}, UnifyOptions{.ratio = 0.0}}) {
    EXPECT_THROW(bad.validate(), InvalidArgument);
  }
  try {
    UnifyOptions{.ratio = 1.5}.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("coslam.unify"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ratio"), std::string::npos) << e.what();
  }
}

TEST(MapMerge, LinksSamplesAndPositionMoveToTheKeptPoint) {
  Map map(3);
  const View v{Eigen::Isometry3d::Identity(), &kCamera, {320.0, 240.0}};
  const std::vector<CurrentView> a{CurrentView{0, 11, v}, CurrentView{1, 12, v}};
  const std::vector<CurrentView> b{CurrentView{1, 21, v}, CurrentView{2, 22, v}};
  const std::uint64_t keep =
      map.add_point({0, 0, 3}, Eigen::Matrix3d::Identity() * 1e-4, a, 5, PointClass::kStatic);
  const std::uint64_t drop =
      map.add_point({0, 0, 3.1}, Eigen::Matrix3d::Identity() * 1e-4, b, 40, PointClass::kStatic);
  for (std::uint64_t f = 50; f < 70; f += 5)
    map.find(drop)->samples.push_back(PointSample{2, f, v});  // 2 + 4 = 6 samples
  map.merge(keep, drop, {0, 0, 3.05}, Eigen::Matrix3d::Identity() * 5e-5, 5);
  EXPECT_EQ(map.size(), 1u);
  EXPECT_EQ(map.find(drop), nullptr);
  const MapPoint& k = *map.find(keep);
  // Camera 1 held both: the kept point's own link stays; camera 2's moves.
  EXPECT_EQ(k.track_id[0], 11u);
  EXPECT_EQ(k.track_id[1], 12u);
  EXPECT_EQ(k.track_id[2], 22u);
  EXPECT_EQ(map.point_of_track(2, 22), &k);
  EXPECT_EQ(map.point_of_track(1, 21), nullptr);
  // 2 + 6 samples bounded to 5: the first, then the newest four.
  ASSERT_EQ(k.samples.size(), 5u);
  EXPECT_EQ(k.samples[0].frame, 5u);
  EXPECT_EQ(k.samples[1].frame, 50u);
  EXPECT_EQ(k.samples[4].frame, 65u);
  EXPECT_DOUBLE_EQ(k.p_world.z(), 3.05);
  EXPECT_EQ(k.last_seen_frame, 40u);
  EXPECT_THROW(map.merge(keep, keep, {0, 0, 3}, Eigen::Matrix3d::Identity(), 5), InvalidArgument);
  EXPECT_THROW(map.merge(keep, 999, {0, 0, 3}, Eigen::Matrix3d::Identity(), 5), InvalidArgument);
  EXPECT_THROW(map.merge(keep, drop, {0, 0, 3}, Eigen::Matrix3d::Identity(), 5), InvalidArgument);
}

}  // namespace
}  // namespace encircle::coslam
