// Hand-worked ApproximateTime scenarios (message_filters semantics; research/slam_anchors.md §4).
// Notation in the comments: heads = front of every queue; start/end = earliest/latest head;
// cs/ce = candidate start/end; pt = pivot time; "better" = (end-ce)(1+p) < (start-cs);
// "proved" = (end-ce)(1+p) >= (pt-cs). Times in ms.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "encircle/sync/approximate_time_sync.hpp"
#include "sync_test_util.hpp"

namespace encircle::sync::test {
namespace {

using Sync = ApproximateTimeSync<std::string>;

TEST(ApproximateTimeScenario, TwoStreamsAt30And20HzPairAndDropEveryThirdFrame) {
  // A at 30 Hz: 0 33 67 100 133 167 200; B at 20 Hz: 0 50 100 150 200. p = 0.1.
  //  heads a0 b0: candidate, pivot B (last of the equal latest), a0 to past; proved 0 >= 0.
  //  heads a33 b50: candidate cs 33 ce 50, pivot B pt 50. heads a67 b50: better? 17*1.1=18.7
  //    < 50-33=17 no; b50 to past; start is the pivot -> publish {a33,b50}.
  //  heads a67 b100: candidate, pivot B. heads a100 b100: better? 0 < 100-67 yes: a67 dropped;
  //    proved 0 >= 0 -> {a100,b100}. Then the pattern repeats 100 ms later.
  Sync sync(SyncOptions{}, {"a", "b"});
  const auto sets =
      feed(sync, in_stamp_order({{0, 33, 67, 100, 133, 167, 200}, {0, 50, 100, 150, 200}}));
  const std::vector<LabelSet> expected = {
      {"a0", "b0"}, {"a33", "b50"}, {"a100", "b100"}, {"a133", "b150"}, {"a200", "b200"}};
  EXPECT_EQ(sets, expected);
  const SyncStats st = sync.stats();
  EXPECT_EQ(st.streams[0].emitted, 5u);
  EXPECT_EQ(st.streams[0].dropped_unmatched, 2u);  // a67, a167
  EXPECT_EQ(st.streams[1].emitted, 5u);
  EXPECT_EQ(st.streams[1].dropped_unmatched, 0u);
}

TEST(ApproximateTimeScenario, JitteredStreamIsMatchedToTheNearestFrame) {
  // A at 10 Hz: 0 100 200 300; B jittered: 10 95 215 290. No lower bounds.
  //  {a0,b10}: heads a100 b10 -> not better (90*1.1 >= 10), b10 (the pivot) to past -> publish.
  //  heads a100 b95: candidate cs 95 ce 100 pivot A; heads a100 b215: not better, a100 (pivot)
  //    to past -> {a100,b95}. Likewise {a200,b215}.
  //  heads a300 b290: candidate pivot A; b290 to past, B empty. Virtual: B may still come at
  //    max(290 + 0, 300) = 300, which could be better, so the set waits for B's next frame.
  Sync sync(SyncOptions{}, {"a", "b"});
  const auto sets = feed(sync, in_stamp_order({{0, 100, 200, 300}, {10, 95, 215, 290}}));
  const std::vector<LabelSet> expected = {{"a0", "b10"}, {"a100", "b95"}, {"a200", "b215"}};
  EXPECT_EQ(sets, expected);
  EXPECT_EQ(sync.stats().streams[0].pending, 1u);  // a300, the candidate's member
  EXPECT_EQ(sync.stats().streams[1].pending, 1u);  // b290
}

TEST(ApproximateTimeScenario, InterMessageLowerBoundPublishesWithoutWaiting) {
  // Same stamps, both lower bounds 50 ms (true: gaps >= 75). At the end B's next frame is at
  // least max(290 + 50, 300) = 340: virtual heads a300 b340, proved (340-300)*1.1 = 44 >= 10,
  // so {a300,b290} is published at once. Earlier sets are proved the same way, none changes.
  SyncOptions o;
  o.inter_message_lower_bounds = {dur_ms(50), dur_ms(50)};
  Sync sync(o, {"a", "b"});
  const auto sets = feed(sync, in_stamp_order({{0, 100, 200, 300}, {10, 95, 215, 290}}));
  const std::vector<LabelSet> expected = {
      {"a0", "b10"}, {"a100", "b95"}, {"a200", "b215"}, {"a300", "b290"}};
  EXPECT_EQ(sets, expected);
  EXPECT_EQ(sync.stats().streams[1].lower_bound_violations, 0u);
}

TEST(ApproximateTimeScenario, PivotMessageIsKeptWhileTheOthersAdvance) {
  // A: 0 10 20; B: 5 15; C: 12. p = 0.1.
  //  heads a0 b5 c12: candidate cs 0 ce 12, pivot C pt 12; a0 to past.
  //  heads a10 b5 c12: better? 0 < 5-0 yes -> {a10,b5,c12} cs 5 (a0 dropped); b5 to past.
  //  heads a10 b15 c12: better? 3*1.1=3.3 < 10-5=5 yes -> {a10,b15,c12} cs 10 ce 15 (b5 dropped).
  //  heads a20 b15 c12: better? 5*1.1=5.5 < 12-10=2 no; c12 is the pivot -> publish.
  // Sizes with c12: {a10,b15,c12} 5 < {a10,b5,c12} 7 < {a20,b15,c12} 8.
  Sync sync(SyncOptions{}, {"a", "b", "c"});
  const auto sets = feed(sync, in_stamp_order({{0, 10, 20}, {5, 15}, {12}}));
  const std::vector<LabelSet> expected = {{"a10", "b15", "c12"}};
  EXPECT_EQ(sets, expected);
  EXPECT_EQ(sync.stats().streams[0].dropped_unmatched, 1u);  // a0
  EXPECT_EQ(sync.stats().streams[1].dropped_unmatched, 1u);  // b5
  EXPECT_EQ(sync.stats().streams[0].pending, 1u);            // a20
}

TEST(ApproximateTimeScenario, ProvablyOptimalCandidateIsPublishedBeforeThePivotIsReached) {
  // A: 0 100; B: 2; C: 1. heads a0 b2 c1: candidate cs 0 ce 2, pivot B pt 2; a0 to past.
  // heads a100 b2 c1: start C (not the pivot), but proved (100-2)*1.1 >= 2-0: publish.
  Sync sync(SyncOptions{}, {"a", "b", "c"});
  const auto sets = feed(sync, in_stamp_order({{0, 100}, {2}, {1}}));
  const std::vector<LabelSet> expected = {{"a0", "b2", "c1"}};
  EXPECT_EQ(sets, expected);
}

TEST(ApproximateTimeScenario, DefaultAgePenaltyKeepsTheEarlierSet) {
  // A: 0 41; B: 21. Candidate {a0,b21} cs 0 ce 21, pivot B. heads a41 b21: new size 20 < 21,
  // but with p = 0.1: 20*1.1 = 22 >= 21 -> not better; b21 is the pivot -> publish {a0,b21}.
  Sync sync(SyncOptions{}, {"a", "b"});
  const auto sets = feed(sync, in_stamp_order({{0, 41}, {21}}));
  const std::vector<LabelSet> expected = {{"a0", "b21"}};
  EXPECT_EQ(sets, expected);
}

TEST(ApproximateTimeScenario, ZeroAgePenaltyPicksTheSmallerLaterSet) {
  // Same stamps, p = 0: 20 < 21 -> better; a0 dropped; publish {a41,b21}.
  SyncOptions o;
  o.age_penalty = 0.0;
  Sync sync(o, {"a", "b"});
  const auto sets = feed(sync, in_stamp_order({{0, 41}, {21}}));
  const std::vector<LabelSet> expected = {{"a41", "b21"}};
  EXPECT_EQ(sets, expected);
  EXPECT_EQ(sync.stats().streams[0].dropped_unmatched, 1u);
}

TEST(ApproximateTimeScenario, UnboundedIntervalPairsDistantFrames) {
  // A: 0 200; B: 100. Candidate {a0,b100} pivot B; heads a200 b100: not better
  // (100*1.1 >= 100); b100 is the pivot -> publish {a0,b100}, size 100 ms.
  Sync sync(SyncOptions{}, {"a", "b"});
  const auto sets = feed(sync, in_stamp_order({{0, 200}, {100}}));
  const std::vector<LabelSet> expected = {{"a0", "b100"}};
  EXPECT_EQ(sets, expected);
}

TEST(ApproximateTimeScenario, MaxIntervalDropsTheStartMessage) {
  // Same stamps, max interval 50 ms: heads a0 b100 span 100 > 50 -> a0 dropped; heads
  // a200 b100 span 100 > 50 -> b100 dropped. No set; a200 waits.
  SyncOptions o;
  o.max_interval_duration = std::chrono::milliseconds(50);
  Sync sync(o, {"a", "b"});
  const auto sets = feed(sync, in_stamp_order({{0, 200}, {100}}));
  EXPECT_TRUE(sets.empty());
  const SyncStats st = sync.stats();
  EXPECT_EQ(st.streams[0].dropped_unmatched, 1u);
  EXPECT_EQ(st.streams[1].dropped_unmatched, 1u);
  EXPECT_EQ(st.streams[0].pending, 1u);
}

TEST(ApproximateTimeScenario, SetCarriesStampsAndSpread) {
  // {a33,b50}: min 33, max 50, spread 17 ms.
  Sync sync(SyncOptions{}, {"a", "b"});
  sync.add(0, ms(33), "a33", ms(33));
  sync.add(1, ms(50), "b50", ms(50));
  sync.add(0, ms(67), "a67", ms(67));
  const auto sets = sync.poll();
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(sets[0].min_stamp, ms(33));
  EXPECT_EQ(sets[0].max_stamp, ms(50));
  EXPECT_EQ(sets[0].spread(), dur_ms(17));
  EXPECT_TRUE(sets[0].complete());
  EXPECT_EQ(sets[0].index, 0u);
  ASSERT_TRUE(sets[0].messages[1].has_value());
  EXPECT_EQ(sets[0].messages[1]->stamp, ms(50));
}

TEST(ApproximateTimeScenario, MoveOnlyPayloadIsRoutedToItsSet) {
  // Payloads are moved, never copied: a std::unique_ptr compiles and arrives intact.
  ApproximateTimeSync<std::unique_ptr<int>> sync(SyncOptions{}, {"a", "b"});
  sync.add(0, ms(0), std::make_unique<int>(10), ms(0));
  sync.add(1, ms(1), std::make_unique<int>(20), ms(1));
  sync.add(0, ms(100), std::make_unique<int>(11), ms(100));
  const auto sets = sync.poll();
  ASSERT_EQ(sets.size(), 1u);
  ASSERT_TRUE(sets[0].messages[0] && sets[0].messages[1]);
  EXPECT_EQ(*sets[0].messages[0]->payload, 10);
  EXPECT_EQ(*sets[0].messages[1]->payload, 20);
}

}  // namespace
}  // namespace encircle::sync::test
