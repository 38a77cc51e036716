#include "encircle/recorder/qos_metadata.hpp"

#include <algorithm>
#include <stdexcept>

#include "encircle/core/check.hpp"
#include "encircle/dds/qos_profiles.hpp"

namespace encircle::recorder {
namespace {

const char* reliability_text(dds::Reliability r) {
  return r == dds::Reliability::kReliable ? "reliable" : "best_effort";
}
const char* durability_text(dds::Durability d) {
  return d == dds::Durability::kTransientLocal ? "transient_local" : "volatile";
}
const char* liveliness_text(dds::LivelinessKind k) {
  switch (k) {
    case dds::LivelinessKind::kAutomatic:
      return "automatic";
    case dds::LivelinessKind::kManualByParticipant:
      return "manual_by_participant";
    case dds::LivelinessKind::kManualByTopic:
      return "manual_by_topic";
  }
  return "automatic";
}
const char* ownership_text(dds::OwnershipKind k) {
  return k == dds::OwnershipKind::kExclusive ? "exclusive" : "shared";
}

// Reads one "qos.<key>" value; errors name the topic, the key and the value.
class MetadataReader {
 public:
  explicit MetadataReader(const bag::ChannelInfo& c) : c_(c) {}

  const std::string* get(const std::string& key) const {
    const auto it = c_.metadata.find("qos." + key);
    return it == c_.metadata.end() ? nullptr : &it->second;
  }
  [[noreturn]] void fail(const std::string& key, const std::string& value,
                         const std::string& rule) const {
    throw InvalidArgument("recording channel '" + c_.topic + "': metadata qos." + key + " = '" +
                          value + "': " + rule);
  }
  std::optional<Duration> duration(const std::string& key, const std::string& value) const {
    try {
      return dds::parse_duration(value);
    } catch (const std::invalid_argument& e) {
      fail(key, value, e.what());
    }
  }
  std::int32_t integer(const std::string& key, const std::string& value, std::int32_t lo) const {
    std::size_t pos = 0;
    long v = 0;
    try {
      v = std::stol(value, &pos);
    } catch (const std::exception&) {
      fail(key, value, "expected an integer");
    }
    if (pos != value.size()) fail(key, value, "expected an integer");
    if (v < lo || v > 0x7fffffffL)
      fail(key, value, "must be in [" + std::to_string(lo) + ", 2147483647]");
    return static_cast<std::int32_t>(v);
  }

 private:
  const bag::ChannelInfo& c_;
};

// Policies compared by match_profile: everything but the name and the one-line doc.
bool same_policies(dds::QosProfile a, dds::QosProfile b) {
  a.name.clear();
  a.doc.clear();
  b.name.clear();
  b.doc.clear();
  if (a.history == dds::HistoryKind::kKeepAll) a.depth = b.depth;  // depth means nothing then
  return a == b;
}

}  // namespace

std::string format_duration(const std::optional<Duration>& d) {
  if (!d) return "infinite";
  const auto ns = d->count();
  if (ns != 0 && ns % 1'000'000'000 == 0) return std::to_string(ns / 1'000'000'000) + "s";
  if (ns != 0 && ns % 1'000'000 == 0) return std::to_string(ns / 1'000'000) + "ms";
  if (ns != 0 && ns % 1'000 == 0) return std::to_string(ns / 1'000) + "us";
  return std::to_string(ns) + "ns";
}

bag::QosDescription describe_qos(const dds::QosProfile& q, const std::string& profile) {
  bag::QosDescription d;
  d.profile = profile;
  auto add = [&](const char* k, std::string v) { d.values.emplace_back(k, std::move(v)); };
  add("reliability", reliability_text(q.reliability));
  add("max_blocking_time", format_duration(q.max_blocking_time));
  add("durability", durability_text(q.durability));
  add("history", q.history == dds::HistoryKind::kKeepAll ? std::string("keep_all")
                                                         : "keep_last " + std::to_string(q.depth));
  add("max_samples", q.max_samples ? std::to_string(*q.max_samples) : std::string("unlimited"));
  add("deadline", format_duration(q.deadline));
  add("lifespan", format_duration(q.lifespan));
  add("latency_budget", format_duration(q.latency_budget.value_or(Duration{0})));
  add("liveliness", liveliness_text(q.liveliness));
  add("liveliness_lease", format_duration(q.liveliness_lease));
  add("ownership", ownership_text(q.ownership));
  add("ownership_strength", std::to_string(q.ownership_strength));
  return d;
}

bool has_recorded_qos(const bag::ChannelInfo& channel) {
  return channel.metadata.count("qos.reliability") != 0;
}

dds::QosProfile qos_from_metadata(const bag::ChannelInfo& channel,
                                  const dds::QosProfile& defaults) {
  const MetadataReader m(channel);
  dds::QosProfile q = defaults;
  q.name = channel.qos_profile();
  if (const auto* v = m.get("reliability")) {
    if (*v == "reliable")
      q.reliability = dds::Reliability::kReliable;
    else if (*v == "best_effort")
      q.reliability = dds::Reliability::kBestEffort;
    else
      m.fail("reliability", *v, "expected reliable or best_effort");
  }
  if (const auto* v = m.get("max_blocking_time")) {
    const auto d = m.duration("max_blocking_time", *v);
    if (!d) m.fail("max_blocking_time", *v, "must be finite");
    q.max_blocking_time = *d;
  }
  if (const auto* v = m.get("durability")) {
    if (*v == "volatile")
      q.durability = dds::Durability::kVolatile;
    else if (*v == "transient_local")
      q.durability = dds::Durability::kTransientLocal;
    else
      m.fail("durability", *v, "expected volatile or transient_local");
  }
  if (const auto* v = m.get("history")) {
    const std::string prefix = "keep_last ";
    if (*v == "keep_all") {
      q.history = dds::HistoryKind::kKeepAll;
    } else if (v->rfind(prefix, 0) == 0) {
      q.history = dds::HistoryKind::kKeepLast;
      q.depth = m.integer("history", v->substr(prefix.size()), 1);
    } else {
      m.fail("history", *v, "expected 'keep_last N' or keep_all");
    }
  }
  if (const auto* v = m.get("max_samples")) {
    if (*v == "unlimited")
      q.max_samples.reset();
    else
      q.max_samples = m.integer("max_samples", *v, 1);
  }
  if (const auto* v = m.get("deadline")) q.deadline = m.duration("deadline", *v);
  if (const auto* v = m.get("lifespan")) q.lifespan = m.duration("lifespan", *v);
  if (const auto* v = m.get("latency_budget")) {
    q.latency_budget = m.duration("latency_budget", *v);
    if (q.latency_budget && q.latency_budget->count() == 0) q.latency_budget.reset();
  }
  if (const auto* v = m.get("liveliness")) {
    if (*v == "automatic")
      q.liveliness = dds::LivelinessKind::kAutomatic;
    else if (*v == "manual_by_participant")
      q.liveliness = dds::LivelinessKind::kManualByParticipant;
    else if (*v == "manual_by_topic")
      q.liveliness = dds::LivelinessKind::kManualByTopic;
    else
      m.fail("liveliness", *v, "expected automatic, manual_by_participant or manual_by_topic");
  }
  if (const auto* v = m.get("liveliness_lease"))
    q.liveliness_lease = m.duration("liveliness_lease", *v);
  if (const auto* v = m.get("ownership")) {
    if (*v == "shared")
      q.ownership = dds::OwnershipKind::kShared;
    else if (*v == "exclusive")
      q.ownership = dds::OwnershipKind::kExclusive;
    else
      m.fail("ownership", *v, "expected shared or exclusive");
  }
  if (const auto* v = m.get("ownership_strength"))
    q.ownership_strength = m.integer("ownership_strength", *v, 0);
  return q;
}

dds::QosProfile reader_qos_for(const std::vector<dds::QosProfile>& writers,
                               std::int32_t min_depth) {
  if (writers.empty()) throw InvalidArgument("reader_qos_for: no writers to match");
  if (min_depth < 1)
    throw InvalidArgument("reader_qos_for: min_depth = " + std::to_string(min_depth) +
                          ": must be >= 1");
  dds::QosProfile r;
  r.reliability = dds::Reliability::kReliable;
  r.durability = dds::Durability::kTransientLocal;
  r.history = dds::HistoryKind::kKeepLast;
  r.depth = min_depth;
  r.ownership = writers.front().ownership;
  Duration budget{0};
  for (const auto& w : writers) {
    if (w.reliability != dds::Reliability::kReliable) r.reliability = dds::Reliability::kBestEffort;
    if (w.durability != dds::Durability::kTransientLocal) r.durability = dds::Durability::kVolatile;
    if (w.history == dds::HistoryKind::kKeepLast) r.depth = std::max(r.depth, w.depth);
    if (w.latency_budget) budget = std::max(budget, *w.latency_budget);
  }
  if (budget.count() > 0) r.latency_budget = budget;
  // Deadline, liveliness lease: nullopt (infinite) requests nothing a writer could fail to offer.
  return r;
}

std::string match_profile(const dds::QosProfile& q, const std::vector<dds::QosProfile>& known) {
  for (const auto& k : known) {
    if (same_policies(q, k)) return k.name;
  }
  return "";
}

}  // namespace encircle::recorder
