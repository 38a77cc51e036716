// encircle status: a live table of component statuses (rt/encircle/status).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <thread>

#include "cli.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/runtime/clock.hpp"

namespace {

struct Row {
  std::string host, component, type, last_error, counters;
  int state = 0;
  encircle::Time seen;
};

const char* state_text(int s) {
  switch (s) {
    case encircle_msg_STATE_UNCONFIGURED: return "unconfigured";
    case encircle_msg_STATE_INACTIVE: return "inactive";
    case encircle_msg_STATE_ACTIVE: return "active";
    case encircle_msg_STATE_FINALIZED: return "finalized";
    case encircle_msg_STATE_ERROR: return "ERROR";
    case encircle_msg_STATE_DEGRADED: return "DEGRADED";  // active, recovering by itself
  }
  return "?";
}

void print(const std::map<std::string, Row>& rows) {
  const auto now = encircle::runtime::steady_now();
  std::printf("%-10s %-22s %-18s %-12s %6s  %s\n", "HOST", "COMPONENT", "TYPE", "STATE", "AGE s", "COUNTERS / LAST ERROR");
  for (const auto& [k, r] : rows) {
    std::printf("%-10s %-22s %-18s %-12s %6.1f  %s%s%s\n", r.host.c_str(), r.component.c_str(), r.type.c_str(),
                state_text(r.state), encircle::to_seconds(now - r.seen), r.counters.c_str(),
                r.last_error.empty() ? "" : "  error: ", r.last_error.c_str());
  }
  if (rows.empty()) std::printf("(no component status received yet)\n");
  std::fflush(stdout);
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand("status", "live table of component statuses");
  auto dom = std::make_shared<encircle::cli::DomainArgs>();
  dom->add(cmd);
  auto once = std::make_shared<double>(-1);
  cmd->add_option("--once", *once, "collect for this many seconds, print one table and exit");
  cmd->callback([dom, once, &exit_code] {
    encircle::dds::Participant p(encircle::cli::tool_participant(*dom));
    encircle::dds::QosProfile q;
    q.reliability = encircle::dds::Reliability::kReliable;
    q.history = encircle::dds::HistoryKind::kKeepLast;
    q.depth = 1000;
    encircle::dds::Reader<encircle::msg::ComponentStatus> rd(p, "rt/encircle/status", q);
    std::map<std::string, Row> rows;
    const bool tty = isatty(STDOUT_FILENO) && *once < 0;
    const auto start = std::chrono::steady_clock::now();
    auto next_print = start;
    for (;;) {
      rd.wait_for_data(std::chrono::milliseconds(100));
      for (const auto& s : rd.take()) {
        Row r;
        r.host = std::string(encircle::dds::view(s.data.host));
        r.component = std::string(encircle::dds::view(s.data.component));
        r.type = std::string(encircle::dds::view(s.data.type));
        r.state = s.data.state;
        r.last_error = std::string(encircle::dds::view(s.data.last_error));
        r.seen = encircle::runtime::steady_now();
        for (const auto& c : encircle::dds::as_span(s.data.counters)) {
          char buf[96];
          std::snprintf(buf, sizeof buf, "%s=%g ", c.name, c.value);
          r.counters += buf;
        }
        rows[r.host + "/" + r.component] = r;
      }
      const auto now = std::chrono::steady_clock::now();
      if (*once >= 0) {
        if (now - start >= std::chrono::duration<double>(*once)) {
          print(rows);
          bool err = false;
          for (const auto& [k, r] : rows) err = err || r.state == encircle_msg_STATE_ERROR;
          exit_code = err ? 1 : 0;
          return;
        }
      } else if (now >= next_print) {
        if (tty) std::printf("\033[H\033[2J");
        print(rows);
        next_print = now + std::chrono::seconds(1);
      }
    }
  });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
