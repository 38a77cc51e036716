// Parameters: one declaration parses, validates and documents.
#include <gtest/gtest.h>

#include "encircle/runtime/manifest.hpp"
#include "test_components.hpp"

using namespace encircle;
using namespace encircle::runtime;
using encircle::test::TickerOptions;

namespace {
std::vector<Diagnostic> parse_ticker(const std::string& params_yaml, TickerOptions* out = nullptr) {
  const auto reg = test::test_registry();
  const std::string text = "system: t\ndomain: 1\nhosts:\n  h:\n    components:\n      - type: ticker\n        params: " +
                           params_yaml + "\n";
  try {
    auto d = validate(load_manifest_string(text, "inline.yaml"), reg);
    if (out) *out = std::any_cast<TickerOptions>(d.components.at("h").at(0).options);
    return {};
  } catch (const ConfigurationError& e) {
    return e.diagnostics();
  }
}
}  // namespace

TEST(Params, DefaultsAndGivenValues) {
  TickerOptions o;
  ASSERT_TRUE(parse_ticker("{period_s: 0.5, count: 4, label: hello}", &o).empty());
  EXPECT_DOUBLE_EQ(o.period_s, 0.5);
  EXPECT_EQ(o.count, 4);
  EXPECT_EQ(o.label, "hello");
  EXPECT_EQ(o.topic, "rt/test/ticks");  // default kept
}

TEST(Params, UnknownKeyNamesTheKnownOnesWithLine) {
  const auto d = parse_ticker("{perid_s: 0.5}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].line, 7);
  EXPECT_NE(d[0].message.find("unknown parameter 'perid_s'"), std::string::npos) << d[0].message;
  EXPECT_NE(d[0].message.find("period_s"), std::string::npos);
}

TEST(Params, WrongTypeAndRangeAreReported) {
  auto d = parse_ticker("{period_s: fast}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].message.find("expected a number"), std::string::npos);
  d = parse_ticker("{period_s: 0}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].message.find("must be > 0"), std::string::npos) << d[0].message;
  d = parse_ticker("{count: 11}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].message.find("must be in [0, 10]"), std::string::npos) << d[0].message;
  d = parse_ticker("{count: 2.5}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].message.find("expected an integer"), std::string::npos);
  d = parse_ticker("{period_s: .nan}");
  ASSERT_EQ(d.size(), 1u);
}

TEST(Params, SeveralProblemsAreAllReported) {
  const auto d = parse_ticker("{period_s: -1, count: 99, colour: red}");
  EXPECT_EQ(d.size(), 3u);
}

TEST(Params, ValidateRunsAfterParsing) {
  const auto d = parse_ticker("{label: invalid}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].message.find("ticker.label: must not be 'invalid'"), std::string::npos) << d[0].message;
}

TEST(Params, DescribeListsDefaultsUnitsAndRules) {
  const auto reg = test::test_registry();
  const auto specs = reg.find("ticker")->describe();
  ASSERT_EQ(specs.size(), 7u);  // period_s, topic, count, label, stop_after, degraded_from, degraded_until
  EXPECT_EQ(specs[0].name, "period_s");
  EXPECT_EQ(specs[0].unit, "s");
  EXPECT_EQ(specs[0].default_text, "0.01");
  EXPECT_EQ(specs[0].rule, "> 0");
  EXPECT_EQ(specs[2].rule, "in [0, 10]");
  EXPECT_EQ(reg.find("faulty")->describe()[0].rule, "one of none, construct, configure, activate, timer");
}
