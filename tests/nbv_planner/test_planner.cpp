// The NBV loop's bookkeeping (planner.hpp): which views are taken, what bad input does, when the
// loop ends. Views are exact triangulations with the stereo model's covariance at the true
// position, so every fused estimate is the truth and only the bookkeeping is under test.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "encircle/core/check.hpp"
#include "encircle/nbv/planner.hpp"
#include "encircle/nbv/stereo_rig.hpp"

using namespace encircle;
using namespace encircle::nbv;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Eigen::Vector3d kTarget(3.0, 0.2, 0.6);

PlannerOptions options() {
  PlannerOptions o;
  o.nbv.mobility = Mobility::kHolonomic3D;
  o.max_iterations = 5;
  o.arrive_timeout_s = 2.0;
  return o;
}

StereoRig rig() {
  return StereoRig{};
}

/// The exact view of kTarget from T with the stereo model's covariance in world.
ViewedTarget exact_view(const Eigen::Isometry3d& T, const std::string& id = "ball/red") {
  const Eigen::Vector3d q = T.inverse() * kTarget;
  const StereoRig r = rig();
  const auto c =
      stereo::relative_covariance(q, r.f_px, r.baseline_m, r.covariance, {}, r.pose_covariance());
  EXPECT_TRUE(c.ok());
  return {id, 0, kTarget, T.linear() * c.value.total * T.linear().transpose()};
}

const Eigen::Isometry3d kStart = level_rig_pose({0.0, 0.0, 0.5}, 0.0);

}  // namespace

// The first view is taken at once and plans a move; views on the way are counted, not fused; the
// view at the planned pose is iteration 2.
TEST(Planner, OnlyViewsAtThePlannedPoseAreFused) {
  Planner p(options(), stereo_rig_model(rig()));
  const auto first = p.on_view({exact_view(kStart)}, kStart, Time::from_seconds(1.0));
  ASSERT_TRUE(first);
  EXPECT_EQ(first->number, 1);
  EXPECT_EQ(first->targets.at(0).result, UpdateResult::kInitialised);
  ASSERT_TRUE(first->step && !first->step->converged) << first->detail;
  ASSERT_TRUE(p.planned_view());
  const Eigen::Isometry3d goal = *p.planned_view();
  EXPECT_GT((goal.translation() - kStart.translation()).norm(), 0.1);  // a real move

  Eigen::Isometry3d halfway = goal;
  halfway.translation() = 0.5 * (goal.translation() + kStart.translation());
  EXPECT_FALSE(p.on_view({exact_view(halfway)}, halfway, Time::from_seconds(1.5)));
  EXPECT_EQ(p.views_in_transit(), 1u);
  EXPECT_EQ(p.filters().at("ball/red").updates(), 1u);

  const auto second = p.on_view({exact_view(goal)}, goal, Time::from_seconds(1.8));
  ASSERT_TRUE(second);
  EXPECT_EQ(second->number, 2);
  EXPECT_TRUE(second->arrived);
  EXPECT_EQ(second->targets.at(0).result, UpdateResult::kFused);
  EXPECT_EQ(p.filters().at("ball/red").updates(), 2u);
}

// A rig that never arrives: the view is taken arrive_timeout_s (2 s) after the plan, marked.
TEST(Planner, AViewIsTakenAfterTheArrivalTimeout) {
  Planner p(options(), stereo_rig_model(rig()));
  ASSERT_TRUE(p.on_view({exact_view(kStart)}, kStart, Time::from_seconds(1.0)));
  EXPECT_FALSE(p.on_view({exact_view(kStart)}, kStart, Time::from_seconds(2.9)));
  const auto late = p.on_view({exact_view(kStart)}, kStart, Time::from_seconds(3.0));
  ASSERT_TRUE(late);
  EXPECT_FALSE(late->arrived);
  EXPECT_EQ(late->number, 2);
}

// NaN and singular observations are refused by name, change nothing, and the loop still plans;
// a target whose only observation was refused has no estimate; a non-finite pose skips the view.
TEST(Planner, BadInputIsCountedAndNeverPlannedWith) {
  Planner p(options(), stereo_rig_model(rig()));
  ViewedTarget nan_view = exact_view(kStart, "ball/blue");
  nan_view.p_world_m.x() = kNaN;
  ViewedTarget singular = exact_view(kStart, "ball/green");
  singular.covariance_world_m2 = Eigen::Matrix3d::Zero();
  const auto it =
      p.on_view({exact_view(kStart), nan_view, singular}, kStart, Time::from_seconds(1));
  ASSERT_TRUE(it);
  EXPECT_EQ(it->targets.at(1).result, UpdateResult::kNotFinite);
  EXPECT_EQ(it->targets.at(2).result, UpdateResult::kSingularCovariance);
  EXPECT_EQ(p.refused().at("not_finite"), 1u);
  EXPECT_EQ(p.refused().at("singular_covariance"), 1u);
  EXPECT_EQ(p.filters().size(), 1u);
  ASSERT_EQ(p.planned_targets().size(), 1u);
  ASSERT_TRUE(it->step);
  EXPECT_TRUE(it->step->next_view.matrix().allFinite());

  Eigen::Isometry3d bad = kStart;
  bad.translation().y() = kNaN;
  EXPECT_FALSE(p.on_view({exact_view(kStart)}, bad, Time::from_seconds(1.5)));
  EXPECT_EQ(p.views_skipped(), 1u);
  EXPECT_EQ(p.iterations(), 1);
}

// An estimate behind the rig cannot be planned from: no next view, said why.
TEST(Planner, ATargetBehindTheRigGivesNoPlan) {
  Planner p(options(), stereo_rig_model(rig()));
  ViewedTarget behind = exact_view(kStart);
  behind.p_world_m = Eigen::Vector3d(-2.0, 0.0, 0.5);
  const auto it = p.on_view({behind}, kStart, Time::from_seconds(1));
  ASSERT_TRUE(it);
  EXPECT_FALSE(it->step);
  EXPECT_FALSE(p.planned_view());
  EXPECT_NE(it->detail.find("cannot be triangulated"), std::string::npos) << it->detail;
}

// max_iterations (5) views, then finished: nothing more is taken or planned.
TEST(Planner, FinishesAfterMaxIterations) {
  Planner p(options(), stereo_rig_model(rig()));
  Eigen::Isometry3d T = kStart;
  for (int i = 1; i <= 5; ++i) {
    const auto it = p.on_view({exact_view(T)}, T, Time::from_seconds(i));
    ASSERT_TRUE(it) << i;
    EXPECT_EQ(it->finished, i == 5) << i;
    if (p.planned_view()) T = *p.planned_view();
  }
  EXPECT_TRUE(p.finished());
  EXPECT_FALSE(p.planned_view());
  EXPECT_FALSE(p.on_view({exact_view(T)}, T, Time::from_seconds(9)));
}

// A stream of fresh ids (a faulty or hostile detector) cannot grow the planner: beyond
// max_targets a new id is refused by name and has no outcome; the kept targets are still fused.
TEST(Planner, FreshIdsBeyondMaxTargetsAreRefusedNotKept) {
  PlannerOptions o = options();
  o.max_targets = 3;
  o.arrive_timeout_s = 0.5;
  o.max_iterations = 10;
  o.finish_after_converged = 10;
  Planner p(o, stereo_rig_model(rig()));
  for (int view = 0; view < 4; ++view) {
    std::vector<ViewedTarget> seen;
    for (int k = 0; k < 3; ++k) seen.push_back(exact_view(kStart, "kept/" + std::to_string(k)));
    for (int k = 0; k < 50; ++k)
      seen.push_back(exact_view(kStart, "fresh/" + std::to_string(view) + "/" + std::to_string(k)));
    const auto it = p.on_view(seen, kStart, Time::from_seconds(1.0 + view));
    ASSERT_TRUE(it) << "view " << view;
    ASSERT_EQ(it->targets.size(), 3u) << "view " << view;
    for (const auto& t : it->targets) EXPECT_EQ(t.id.rfind("kept/", 0), 0u) << t.id;
  }
  EXPECT_EQ(p.filters().size(), 3u);
  EXPECT_EQ(p.filters().at("kept/0").updates(), 4u);
  EXPECT_EQ(p.refused().at("too_many_targets"), 200u);
  o.max_targets = 0;
  EXPECT_THROW(Planner(o, stereo_rig_model(rig())), InvalidArgument);
}

TEST(Planner, OptionsValidateNamesTheField) {
  PlannerOptions o = options();
  o.max_iterations = 0;
  try {
    Planner p(o, stereo_rig_model(rig()));
    FAIL() << "accepted max_iterations = 0";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("nbv_planner.max_iterations"), std::string::npos)
        << e.what();
  }
}
