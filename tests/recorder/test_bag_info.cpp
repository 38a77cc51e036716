// `encircle bag info` text for files whose contents are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "encircle/recorder/bag_info.hpp"
#include "recorder_test_util.hpp"

using namespace encircle;
using namespace encircle::test;

namespace {

// rt/a: 5 TargetEstimates at 10.0, 10.1, ..., 10.4 s; rt/b: 3 small images at 10.05, 10.25,
// 10.45 s. One chunk (0.45 s of log time, a few KB).
std::filesystem::path known_bag() {
  const auto path = temp_bag("known");
  std::vector<BagMessageSpec> msgs;
  for (std::uint32_t i = 0; i < 5; ++i) {
    msgs.push_back({0, Time{10'000'000'000LL + 100'000'000LL * i}, Time{i}, estimate_bytes(i)});
  }
  for (std::uint32_t i = 0; i < 3; ++i) {
    msgs.push_back(
        {1, Time{10'050'000'000LL + 200'000'000LL * i}, Time{100 + i}, image_bytes(i, 1000)});
  }
  std::sort(msgs.begin(), msgs.end(),
            [](const auto& x, const auto& y) { return x.log_time < y.log_time; });
  write_bag(path, {{"rt/a", kEstimateType, "state"}, {"rt/b", kImageType, "sensor_stream"}}, msgs);
  return path;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    const auto end = text.find('\n', start);
    out.push_back(text.substr(start, end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

}  // namespace

// Worked out by hand: duration 10.45 - 10.0 = 0.450 s; rt/a rate (5 - 1) / 0.4 s = 10 Hz, first
// +0.000 s, last +0.400 s; rt/b rate (3 - 1) / (10.45 - 10.05) s = 5 Hz, first +0.050 s, last
// +0.450 s. Column widths: TOPIC 5, TYPE 40 (the CompressedImage name), MSGS 4, RATE 9
// ("10.000 Hz"), FIRST and LAST 8 ("+0.450 s"); two spaces before every column.
TEST(BagInfo, KnownFileShowsPerTopicCountsRatesAndTimes) {
  const auto path = known_bag();
  bag::BagReader reader(path);
  const auto info = reader.info();
  const auto lines = lines_of(recorder::format_bag_info(info));
  const std::vector<std::string> expected = {
      "path:      " + path.string(),
      "",  // size: checked below against the file
      "library:   encircle bag",
      "indexed:   yes (summary)",
      "duration:  0.450 s",
      "start:     10.000000000 s",
      "end:       10.450000000 s",
      "messages:  8",
      "",  // chunks: checked below
      "topics:    2",
      "  TOPIC  TYPE                                      MSGS       RATE     FIRST      LAST  QOS",
      "  rt/a   encircle::msg::TargetEstimate                5  10.000 Hz  +0.000 s  +0.400 s  "
      "state",
      "  rt/b   sensor_msgs::msg::dds_::CompressedImage_     3   5.000 Hz  +0.050 s  +0.450 s  "
      "sensor_stream",
  };
  ASSERT_EQ(lines.size(), expected.size()) << recorder::format_bag_info(info);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (expected[i].empty()) continue;
    EXPECT_EQ(lines[i], expected[i]) << "line " << i;
  }
  const auto size = std::filesystem::file_size(path);
  char size_text[64];
  std::snprintf(size_text, sizeof size_text, "%.3f MB (%llu bytes)",
                static_cast<double>(size) / 1e6, static_cast<unsigned long long>(size));
  EXPECT_EQ(lines[1], std::string("size:      ") + size_text);
  EXPECT_EQ(lines[8].rfind("chunks:    1 (none), ", 0), 0u) << lines[8];
  std::filesystem::remove(path);
}

// A recording cut in the middle says so: not indexed, and the damage with its byte offset.
TEST(BagInfo, CutFileListsTheDamageWithItsOffset) {
  const auto path = known_bag();
  const auto full = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, full - 40);  // inside the summary / footer
  bag::BagReader reader(path);
  const auto text = recorder::format_bag_info(reader.info());
  EXPECT_NE(text.find("indexed:   no: read by linear scan"), std::string::npos) << text;
  EXPECT_NE(text.find("damage:    "), std::string::npos) << text;
  EXPECT_NE(text.find("  at byte "), std::string::npos) << text;
  // Every message was in the one closed chunk before the cut: all 8 are still counted.
  EXPECT_NE(text.find("messages:  8"), std::string::npos) << text;
  std::filesystem::remove(path);
}
