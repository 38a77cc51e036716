// Dropout in the metrics (issue 13): a robot whose orbit controller went silent is marked in
// summary.json ("dropouts") and the criteria judge the team that remained ("team"), with a
// dropped robot still counted in the closest approaches. Synthetic three-robot orbit
// (synthetic_run.hpp) at 0.5 s per sample, 150 s.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/metrics/criteria.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/recorder.hpp"
#include "encircle/orbit_controller/orbit_controller.hpp"
#include "synthetic_run.hpp"

namespace encircle::metrics {
namespace {

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(DropoutInstant, ARobotOutOfTheTeamIsNoCameraAndNoNeighbourButStillAnObstacle) {
  const MetricsOptions o;
  const auto run = testing::synthetic_run({}, o);
  const Snapshot& s = run[120];  // 60 s: settled, all three orbiting
  const InstantMetrics all = compute_instant(s, o);
  ASSERT_TRUE(all.robots[2].sees_whole_target);
  Snapshot cut = s;
  cut.robots[2].in_team = false;
  const InstantMetrics team = compute_instant(cut, o);
  EXPECT_EQ(team.cameras_seeing_target, all.cameras_seeing_target - 1);
  EXPECT_TRUE(team.robots[2].neighbour.empty());
  EXPECT_TRUE(std::isnan(team.robots[2].ratio_error));
  EXPECT_TRUE(std::isnan(team.robots[2].yaw_error_rad));
  EXPECT_TRUE(std::isnan(team.robots[2].neighbour_error_rad));
  for (int k : {0, 1}) EXPECT_NE(team.robots[k].neighbour, "r3") << k;
  EXPECT_EQ(team.min_robot_robot_distance_m, all.min_robot_robot_distance_m);  // it is still there
  EXPECT_EQ(team.robots[0].ratio_error, all.robots[0].ratio_error);

  // An a priori neighbour that dropped out: the closest of the team instead.
  MetricsOptions apriori = o;
  apriori.neighbour_of = {{"r2", "r3"}};
  EXPECT_EQ(compute_instant(s, apriori).robots[1].neighbour, "r3");
  EXPECT_EQ(compute_instant(cut, apriori).robots[1].neighbour, "r1");
}

/// Records the synthetic run; robot r<k>'s controller says its state every sample while
/// `heard(k, t)`.
template <class Heard>
MetricsRecorder record(Heard heard, int samples = 300) {
  const MetricsOptions o;
  MetricsRecorder rec(o);
  testing::SyntheticRunOptions so;
  so.num_samples = samples;
  for (const auto& s : testing::synthetic_run(so, o)) {
    const double t = s.stamp.seconds();
    for (int k = 1; k <= 3; ++k) {
      if (heard(k, t))
        rec.add_orbit_state("r" + std::to_string(k), "host" + std::to_string(k), s.stamp);
    }
    rec.add(s);
  }
  return rec;
}

TEST(DropoutRecorder, ASilentRobotIsMarkedAndTheRemainingTeamIsJudged) {
  // r3's controller is heard until 40 s; the others to the end.
  const auto rec = record([](int k, double t) { return k != 3 || t <= 40.0; });
  const Summary s = rec.summary(1.0);
  ASSERT_EQ(s.dropouts.size(), 1u);
  EXPECT_EQ(s.dropouts[0].robot, "r3");
  EXPECT_EQ(s.dropouts[0].host, "host3");
  EXPECT_EQ(s.dropouts[0].time_s, 40.0);
  EXPECT_EQ(s.dropouts[0].detected_s, 41.0);  // first sample more than 0.8 s after its last state
  EXPECT_EQ(s.dropout_timeout_s, 0.8);
  EXPECT_TRUE(std::isnan(s.dropouts[0].rejoined_s));
  ASSERT_TRUE(s.team);
  // The whole-team figures are those of a run without orbit states at all.
  const Summary plain = record([](int, double) { return false; }).summary(1.0);
  EXPECT_TRUE(plain.dropouts.empty());
  EXPECT_TRUE(std::isnan(plain.dropout_timeout_s));
  EXPECT_FALSE(plain.team);
  Summary whole = s;
  whole.dropouts.clear();
  whole.dropout_timeout_s = std::nan("");
  whole.team.reset();
  EXPECT_EQ(summary_to_json(whole), summary_to_json(plain));
  // The team: the closest approaches still include r3.
  // (The camera count without r3 is DropoutInstant's; here r1 and r2 still see the target.)
  EXPECT_EQ(s.team->frac_time_target_seen_by_2plus, 1.0);
  EXPECT_EQ(s.team->min_robot_robot_distance_m, plain.min_robot_robot_distance_m);
  EXPECT_EQ(s.team->per_robot.size(), 3u);
  // r3's own errors are judged up to 40 s only; r1's (never r3's neighbour) are unchanged.
  EXPECT_NE(s.team->per_robot[2].errors.ratio.mean, plain.per_robot[2].errors.ratio.mean);
  EXPECT_EQ(s.team->per_robot[0].errors.ratio.mean, plain.per_robot[0].errors.ratio.mean);
}

TEST(DropoutRecorder, ARobotHeardAgainRejoinsTheTeam) {
  const auto rec = record([](int k, double t) { return k != 3 || t <= 40.0 || t >= 80.0; });
  const Summary s = rec.summary(1.0);
  ASSERT_EQ(s.dropouts.size(), 1u);
  EXPECT_EQ(s.dropouts[0].rejoined_s, 80.0);
  ASSERT_TRUE(s.team);
  const Summary gone = record([](int k, double t) { return k != 3 || t <= 40.0; }).summary(1.0);
  // Back in the team for the last 70 s: its camera counts again, its errors are judged again.
  EXPECT_NE(s.team->per_robot[2].errors.ratio.mean, gone.team->per_robot[2].errors.ratio.mean);
}

TEST(DropoutRecorder, SilenceAtTheEndIsTheShutdownAndNeverHeardIsNeverDropped) {
  // Every controller stops 1.5 s before the last sample (149.5 s): within 2 × 0.8 s of the end.
  const Summary end = record([](int, double t) { return t <= 148.0; }).summary(1.0);
  EXPECT_TRUE(end.dropouts.empty());
  EXPECT_FALSE(end.team);
  EXPECT_FALSE(has(summary_to_json(end), "\"dropouts\""));
  // 3 s before the end: a dropout.
  EXPECT_EQ(
      record([](int k, double t) { return k != 2 || t <= 146.0; }).summary(1.0).dropouts.size(),
      1u);
  // r1 never heard: never dropped.
  EXPECT_TRUE(record([](int k, double) { return k != 1; }).summary(1.0).dropouts.empty());
}

TEST(DropoutSummaryJson, RoundTripsAndTheCriteriaJudgeTheTeam) {
  const Summary s = record([](int k, double t) { return k != 3 || t <= 40.0; }).summary(1.0);
  const std::string j = summary_to_json(s);
  for (const char* key : {"\"dropouts\": [", "\"robot\": \"r3\"", "\"host\": \"host3\"",
                          "\"time_s\": 40,", "\"detected_s\": 41,", "\"rejoined_s\": null",
                          "\"dropout_rule\":", "\"dropout_timeout_s\": 0.8", "\"team\": {"}) {
    EXPECT_TRUE(has(j, key)) << key;
  }
  const Summary back = parse_summary_json(j, "summary.json");
  EXPECT_EQ(summary_to_json(back), j);
  EXPECT_EQ(back.dropout_timeout_s, 0.8);
  ASSERT_TRUE(back.team);
  EXPECT_EQ(back.team->min_cameras_seeing_target_after_surround,
            s.team->min_cameras_seeing_target_after_surround);
  // The criteria read the team's figures: a team that collided fails even if the whole-team
  // figure (here made up) says otherwise, and the reverse.
  Summary judged = back;
  auto team = std::make_shared<Summary>(*back.team);
  team->min_robot_robot_distance_m = 0.1;
  judged.team = team;
  judged.min_robot_robot_distance_m = 2.0;
  const auto results = evaluate_success(judged);
  ASSERT_GE(results.size(), 2u);
  EXPECT_EQ(results[1].measured, 0.1);
  EXPECT_FALSE(results[1].pass);
  EXPECT_EQ(results[0].measured, team->frac_time_target_seen_by_2plus);
}

TEST(DropoutSummaryJson, MalformedDropoutsAreNamed) {
  const Summary s = record([](int k, double t) { return k != 3 || t <= 40.0; }).summary(1.0);
  std::string j = summary_to_json(s);
  const auto k = j.find("\"robot\": \"r3\"");
  ASSERT_NE(k, std::string::npos);
  j.replace(k, 13, "\"robot\": 3");
  try {
    parse_summary_json(j, "s.json");
    FAIL() << "no throw";
  } catch (const FormatError& e) {
    EXPECT_TRUE(has(e.what(), "s.json: 'dropouts[].robot' must be a string")) << e.what();
  }
}

// The metrics judge a robot dropped when its own team does: the same timeout as the orbit
// controllers' neighbour_timeout_s (issue 13; with 1 s, summary.json said detected 41.05 s while
// the controllers had dropped r3 at 40.85 s). A timeout given to the recorder is the one used.
TEST(DropoutOptions, TheDefaultTimeoutIsTheControllersNeighbourTimeout) {
  EXPECT_EQ(SummaryOptions{}.dropout_timeout_s,
            orbit_controller::OrbitOptions{}.neighbour_timeout_s);
  SummaryOptions slow;
  slow.dropout_timeout_s = 2.0;
  const MetricsOptions o;
  MetricsRecorder rec(o, slow);
  testing::SyntheticRunOptions so;
  so.num_samples = 300;
  for (const auto& snap : testing::synthetic_run(so, o)) {
    if (snap.stamp.seconds() <= 40.0) rec.add_orbit_state("r3", "host3", snap.stamp);
    rec.add(snap);
  }
  const Summary s = rec.summary(1.0);
  ASSERT_EQ(s.dropouts.size(), 1u);
  EXPECT_EQ(s.dropouts[0].detected_s, 42.5);  // first sample more than 2 s after 40 s
  EXPECT_EQ(s.dropout_timeout_s, 2.0);
}

TEST(DropoutOptions, TheTimeoutIsChecked) {
  SummaryOptions o;
  o.dropout_timeout_s = 0.0;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(has(e.what(), "metrics.summary.dropout_timeout_s = 0: must be > 0")) << e.what();
  }
}

}  // namespace
}  // namespace encircle::metrics
