// encircle/core/check.hpp: OptionError names every broken option, nested() gathers the rules of
// an inner options struct, RuleRecording lists the rules without judging the values, and a rule
// against another option (a named bound) or with a detail reads the same whatever the values.
#include "encircle/core/check.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace encircle {
namespace {

struct Inner {
  double gain = 1.0;
  std::vector<double> weights{0.5, 0.5};
  void validate() const {
    OptionChecker c("outer.inner");
    c.gt("gain", gain, 0.0).each_in("weights", weights, 0.0, 1.0);
    c.throw_if_any();
  }
};

struct Outer {
  int count = 3;
  double lo = 0.0, hi = 1.0;
  Inner inner;
  void validate() const {
    OptionChecker c("outer");
    c.in("count", count, 1, 10);
    c.require(hi > lo, "hi", "must be > lo");
    c.nested([&] { inner.validate(); });
    c.throw_if_any();
  }
};

std::vector<OptionIssue> issues_of(const Outer& o) {
  try {
    o.validate();
  } catch (const OptionError& e) {
    return e.issues();
  }
  return {};
}

TEST(OptionChecker, ErrorNamesEveryBrokenOptionWithItsMessage) {
  Outer o;
  o.count = 0;
  o.hi = -1.0;
  o.inner.gain = 0.0;
  o.inner.weights = {0.5, 1.5};
  const auto issues = issues_of(o);
  ASSERT_EQ(issues.size(), 4u);
  EXPECT_EQ(issues[0].option(), "outer.count");
  EXPECT_EQ(issues[0].message, "outer.count = 0: must be in [1, 10]");
  EXPECT_EQ(issues[1].option(), "outer.hi");
  EXPECT_EQ(issues[1].message, "outer.hi: must be > lo");
  EXPECT_EQ(issues[2].option(), "outer.inner.gain");
  EXPECT_EQ(issues[2].message, "outer.inner.gain = 0: must be > 0");
  EXPECT_EQ(issues[3].field, "weights[1]");
  EXPECT_EQ(issues[3].option(), "outer.inner.weights");  // the element index is not the option's
  EXPECT_EQ(issues[3].message, "outer.inner.weights[1] = 1.5: must be in [0, 1]");
  // what() is the one-per-line text InvalidArgument always carried
  try {
    o.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()),
              "outer.count = 0: must be in [1, 10]\nouter.hi: must be > lo\nouter.inner.gain = 0: "
              "must be > "
              "0\nouter.inner.weights[1] = 1.5: must be in [0, 1]");
  }
  EXPECT_TRUE(issues_of(Outer{}).empty());
}

TEST(OptionChecker, HalfOpenRangesSayWhichEndIsOpen) {
  OptionChecker c("s");
  c.in_open_closed("a", 0.0, 0.0, 1.0)
      .in_closed_open("b", 1.0, 0.0, 1.0)
      .in_open("c", 1.0, 0.0, 1.0);
  c.in_open_closed("ok", 1.0, 0.0, 1.0)
      .in_closed_open("ok", 0.0, 0.0, 1.0)
      .in_open("ok", 0.5, 0.0, 1.0);
  ASSERT_EQ(c.errors().size(), 3u);
  EXPECT_EQ(c.errors()[0], "s.a = 0: must be in (0, 1]");
  EXPECT_EQ(c.errors()[1], "s.b = 1: must be in [0, 1)");
  EXPECT_EQ(c.errors()[2], "s.c = 1: must be in (0, 1)");
}

TEST(OptionChecker, OptionNamesDropEveryIndex) {
  EXPECT_EQ((OptionIssue{"stereo_target", "balls[2].hsv", ""}.option()), "stereo_target.balls.hsv");
  EXPECT_EQ((OptionIssue{"", "k[0]", ""}.option()), "k");
}

TEST(RuleRecording, ListsTheRulesAndDoesNotThrow) {
  Outer broken;
  broken.count = 99;  // recorded, not judged
  std::vector<OptionRule> rules;
  {
    RuleRecording r;
    broken.validate();
    rules = r.rules();
  }
  ASSERT_EQ(rules.size(), 4u);
  EXPECT_EQ(rules[0].option(), "outer.count");
  EXPECT_EQ(rules[0].rule, "in [1, 10]");
  EXPECT_EQ(rules[1].option(), "outer.hi");
  EXPECT_EQ(rules[1].rule, "must be > lo");
  EXPECT_EQ(rules[2].option(), "outer.inner.gain");
  EXPECT_EQ(rules[2].rule, "> 0");
  EXPECT_EQ(rules[3].option(), "outer.inner.weights");
  EXPECT_EQ(rules[3].rule, "each in [0, 1]");
  // after the recording, the checker judges again
  EXPECT_THROW(broken.validate(), OptionError);
}

// A rule whose bound is another option, or whose breach needs the values to be understood: the
// recorded rule (what `encircle components` prints) is the same for every value; the values are
// in the message of a broken rule only.
struct Speeds {
  double min_speed = 0.1, max_speed = 1.0, half_fov = 0.4, margin = 0.1;
  std::string neighbour = "r2";
  std::vector<std::string> neighbours{"r2"};
  void validate() const {
    OptionChecker c("speeds");
    c.ge("max_speed", max_speed, bound(min_speed, "min_speed"));
    c.gt("max_speed", max_speed, bound(min_speed, "min_speed"));
    c.le("min_speed", min_speed, bound(max_speed, "max_speed"));
    c.lt("margin", margin, bound(half_fov, "half the field of view"));
    bool listed = false;
    for (const auto& n : neighbours) listed = listed || n == neighbour;
    c.require(listed, "neighbour", "must be one of neighbours", "'" + neighbour + "' is not");
    c.throw_if_any();
  }
};

std::vector<OptionRule> rules_of(const Speeds& s) {
  RuleRecording r;
  s.validate();
  return r.rules();
}

TEST(OptionChecker, ANamedBoundOrADetailKeepsTheRuleIndependentOfTheValues) {
  Speeds other;
  other.min_speed = 0.3;
  other.max_speed = 2.5;
  other.half_fov = 0.7;
  other.neighbour = "r7";
  other.neighbours = {"r3", "r7"};
  const auto rules = rules_of(Speeds{});
  ASSERT_EQ(rules.size(), 5u);
  EXPECT_EQ(rules[0].rule, ">= min_speed");
  EXPECT_EQ(rules[1].rule, "> min_speed");
  EXPECT_EQ(rules[2].rule, "<= max_speed");
  EXPECT_EQ(rules[3].rule, "< half the field of view");
  EXPECT_EQ(rules[4].rule, "must be one of neighbours");
  const auto others = rules_of(other);
  ASSERT_EQ(others.size(), rules.size());
  for (std::size_t i = 0; i < rules.size(); ++i) EXPECT_EQ(others[i].rule, rules[i].rule) << i;

  Speeds broken;
  broken.min_speed = 1.5;  // above max_speed: three rules break
  broken.margin = 0.5;
  broken.neighbour = "r3";
  try {
    broken.validate();
    FAIL() << "no OptionError";
  } catch (const OptionError& e) {
    ASSERT_EQ(e.issues().size(), 5u) << e.what();
    EXPECT_EQ(e.issues()[0].message, "speeds.max_speed = 1: must be >= min_speed (1.5)");
    EXPECT_EQ(e.issues()[1].message, "speeds.max_speed = 1: must be > min_speed (1.5)");
    EXPECT_EQ(e.issues()[2].message, "speeds.min_speed = 1.5: must be <= max_speed (1)");
    EXPECT_EQ(e.issues()[3].message, "speeds.margin = 0.5: must be < half the field of view (0.4)");
    EXPECT_EQ(e.issues()[4].message, "speeds.neighbour: must be one of neighbours ('r3' is not)");
    EXPECT_EQ(e.issues()[4].option(), "speeds.neighbour");
  }
  // equal to the bound: >= and <= hold, > does not
  Speeds equal;
  equal.min_speed = equal.max_speed = 0.5;
  OptionChecker c("s");
  c.ge("a", equal.max_speed, bound(equal.min_speed, "min"))
      .le("b", equal.min_speed, bound(equal.max_speed, "max"))
      .gt("c", equal.max_speed, bound(equal.min_speed, "min"))
      .lt("d", equal.min_speed, bound(equal.max_speed, "max"));
  ASSERT_EQ(c.errors().size(), 2u);
  EXPECT_EQ(c.errors()[0], "s.c = 0.5: must be > min (0.5)");
  EXPECT_EQ(c.errors()[1], "s.d = 0.5: must be < max (0.5)");
}

}  // namespace
}  // namespace encircle
