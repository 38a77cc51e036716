#include "encircle/recorder/bag_info.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

namespace encircle::recorder {
namespace {

// A time since the epoch of the recording's clock, exact to the nanosecond.
std::string absolute(Time t) {
  const long long sec = t.ns / 1'000'000'000;
  const long long frac = t.ns % 1'000'000'000;
  return fmt::format("{}.{:09d} s", sec, frac < 0 ? -frac : frac);
}

std::string relative(Duration d) {
  return fmt::format("{:+.3f} s", to_seconds(d));
}

}  // namespace

std::string format_bag_info(const bag::BagInfo& info) {
  std::string out;
  auto line = [&](const char* key, const std::string& value) {
    out += fmt::format("{:<10} {}\n", key, value);
  };
  line("path:", info.path.string());
  line("size:", fmt::format("{:.3f} MB ({} bytes)", static_cast<double>(info.file_size) / 1e6,
                            info.file_size));
  line("library:", info.library.empty() ? std::string("(none)") : info.library);
  line("indexed:", info.has_summary ? "yes (summary)"
                                    : "no: read by linear scan (interrupted or damaged recording)");
  line("duration:", fmt::format("{:.3f} s", to_seconds(info.duration)));
  line("start:", absolute(info.start));
  line("end:", absolute(info.end));
  line("messages:", std::to_string(info.message_count));
  line("chunks:", fmt::format("{} ({}), {:.3f} MB of records", info.chunk_count, info.compression,
                              static_cast<double>(info.uncompressed_bytes) / 1e6));
  line("topics:", std::to_string(info.topics.size()));
  if (!info.topics.empty()) {
    // Columns: topic, type, messages, rate, first, last (relative to the bag's start), QoS profile.
    std::vector<std::vector<std::string>> rows;
    rows.push_back({"TOPIC", "TYPE", "MSGS", "RATE", "FIRST", "LAST", "QOS"});
    for (const auto& t : info.topics) {
      const bool any = t.message_count > 0;
      rows.push_back({t.topic, t.dds_type_name.empty() ? "?" : t.dds_type_name,
                      std::to_string(t.message_count), fmt::format("{:.3f} Hz", t.rate_hz),
                      any ? relative(t.first_log_time - info.start) : "-",
                      any ? relative(t.last_log_time - info.start) : "-",
                      t.qos_profile.empty() ? "-" : t.qos_profile});
    }
    std::vector<std::size_t> width(rows.front().size(), 0);
    for (const auto& r : rows) {
      for (std::size_t i = 0; i < r.size(); ++i) width[i] = std::max(width[i], r[i].size());
    }
    for (const auto& r : rows) {
      std::string l;
      for (std::size_t i = 0; i < r.size(); ++i) {
        const bool right = i >= 2 && i <= 5;  // numbers right-aligned
        const std::string pad(width[i] - r[i].size(), ' ');
        l += "  ";
        l += right ? pad + r[i] : (i + 1 == r.size() ? r[i] : r[i] + pad);
      }
      out += l + "\n";
    }
  }
  if (!info.damage.empty()) {
    out += "damage:    " + std::to_string(info.damage.size()) + "\n";
    for (const auto& d : info.damage)
      out += "  at byte " + std::to_string(d.offset) + ": " + d.what + "\n";
  }
  return out;
}

}  // namespace encircle::recorder
