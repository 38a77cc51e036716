#pragma once
/// @file
/// DDS test isolation: every test gets its own domain id (derived from the test's name and the
/// process id, so parallel ctest runs do not meet) and topic names with a unique prefix. All
/// participants use the shipped loopback config.
#include <gtest/gtest.h>
#include <unistd.h>

#include <functional>
#include <string>

#include "encircle/dds/participant.hpp"

namespace encircle::test {

/// A domain id in [20, 220) unique to this test and process (collisions are astronomically rare:
/// two tests would need the same hash and run at the same time).
inline int unique_domain() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string key = std::string(info ? info->test_suite_name() : "") + "." + (info ? info->name() : "") +
                          "#" + std::to_string(::getpid());
  return 20 + static_cast<int>(std::hash<std::string>{}(key) % 200);
}

/// A topic name unique to this test: "rt/test/<suite>/<name>/<pid>/<suffix>".
inline std::string unique_topic(const std::string& suffix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string("rt/test/") + (info ? info->test_suite_name() : "x") + "/" + (info ? info->name() : "x") + "/" +
         std::to_string(::getpid()) + "/" + suffix;
}

inline dds::ParticipantOptions loopback(int domain) {
  dds::ParticipantOptions o;
  o.domain_id = static_cast<dds_domainid_t>(domain);
  o.cyclone_config = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";
  return o;
}

}  // namespace encircle::test
