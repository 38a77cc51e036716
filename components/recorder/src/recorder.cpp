#include "encircle/recorder/recorder.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <set>

#include "encircle/core/check.hpp"
#include "encircle/dds/discovery.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/dds/waitset.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "encircle/recorder/qos_metadata.hpp"

namespace encircle::recorder {

void RecorderOptions::validate() const {
  OptionChecker c("recorder");
  c.require(!output.empty(), "output", "is empty: give the .mcap file to write");
  c.require(all_topics || !topics.empty(), "topics",
            "is empty and all_topics is false: nothing to record");
  std::set<std::string> seen;
  std::string repeated;
  bool empty_topic = false;
  for (const auto& t : topics) {
    empty_topic = empty_topic || t.empty();
    if (!seen.insert(t).second) repeated += (repeated.empty() ? "'" : ", '") + t + "'";
  }
  c.require(!empty_topic, "topics", "must not contain an empty topic name");
  c.require(repeated.empty(), "topics", "must not list a topic twice", "repeated: " + repeated);
  c.ge("duration_s", to_seconds(duration), 0.0);
  c.gt("discovery_period_s", to_seconds(discovery_period), 0.0);
  c.gt("flush_period_s", to_seconds(flush_period), 0.0);
  c.ge("min_reader_depth", min_reader_depth, 1);
  c.throw_if_any();
  bag.validate();
}

const RecordedTopic* RecordingSummary::topic(const std::string& name) const {
  for (const auto& t : topics) {
    if (t.topic == name) return &t;
  }
  return nullptr;
}

namespace {

using Clock = std::chrono::steady_clock;

struct Subscription {
  bag::ChannelId channel = 0;
  std::unique_ptr<dds::SerializedReader> reader;
  std::size_t index = 0;  // into summary.topics
  std::int32_t incompatible_reported = 0;
};

}  // namespace

struct Recorder::Impl {
  dds::Participant& participant;
  RecorderOptions opt;
  introspection::TypeRegistry types;
  bag::BagWriter writer;
  std::function<void(const std::string&)> log;
  std::set<std::string> requested;
  std::set<std::string> ignored;  // topics looked at and refused (reported once)
  std::vector<Subscription> subs;
  bool ran = false;

  mutable std::mutex mu;  // guards summary
  RecordingSummary summary;

  Impl(dds::Participant& p, RecorderOptions o)
      : participant(p),
        opt((o.validate(), std::move(o))),
        types(introspection::TypeRegistry::from_paths(
            opt.idl_paths.empty() ? introspection::TypeRegistry::default_paths() : opt.idl_paths)),
        writer(opt.output, opt.bag),
        requested(opt.topics.begin(), opt.topics.end()) {
    summary.path = opt.output;
  }

  void say(const std::string& line) {
    if (log) log(line);
  }
  void warn(const std::string& line) {
    {
      std::lock_guard lock(mu);
      summary.warnings.push_back(line);
    }
    say("warning: " + line);
  }

  // One discovery snapshot: subscribes to every wanted topic that has writers and no reader yet.
  void discover(dds::WaitSet& ws) {
    const auto found = dds::discover(participant, true, "", Duration{0});
    std::map<std::string, std::vector<const dds::DiscoveredEndpoint*>> by_topic;
    for (const auto& e : found) by_topic[e.topic].push_back(&e);
    for (const auto& [topic, writers] : by_topic) {
      if (ignored.count(topic)) continue;
      if (!requested.count(topic) && !opt.all_topics) continue;
      bool subscribed = false;
      {
        std::lock_guard lock(mu);
        subscribed = summary.topic(topic) != nullptr;
      }
      if (subscribed) continue;
      subscribe(ws, topic, writers);
    }
  }

  void subscribe(dds::WaitSet& ws, const std::string& topic,
                 const std::vector<const dds::DiscoveredEndpoint*>& writers) {
    const std::string& type = writers.front()->type_name;
    const bool explicitly = requested.count(topic) != 0;
    if (!dds::descriptor_by_type_name(type)) {
      ignored.insert(topic);
      // With --all, foreign topics (other applications on the domain) are expected: say so only
      // for topics that were asked for by name.
      if (explicitly)
        warn("'" + topic + "' has type " + type + ", which is not an encircle type: not recorded");
      return;
    }
    std::vector<dds::QosProfile> offered;
    for (const auto* w : writers) {
      if (w->type_name != type) {
        warn("'" + topic + "' has writers of two types (" + type + ", " + w->type_name +
             "): recording " + type);
        continue;
      }
      offered.push_back(w->qos);
    }
    std::string idl;
    try {
      idl = types.schema_idl(type);
    } catch (const std::exception& e) {
      ignored.insert(topic);
      warn("'" + topic + "': no IDL for " + type + " (" + e.what() + "): not recorded");
      return;
    }
    const dds::QosProfile reader_qos = reader_qos_for(offered, opt.min_reader_depth);
    for (const auto& w : offered) {
      for (const auto& x : dds::check_compatibility(w, reader_qos)) {
        warn("'" + topic + "': a writer cannot be matched (" + x.policy + ": " + x.detail + ")");
      }
    }
    const dds::QosProfile& stored = offered.front();
    const std::string profile = match_profile(stored, opt.known_profiles);
    Subscription s;
    s.channel = writer.add_channel(topic, type, idl, describe_qos(stored, profile));
    s.reader = std::make_unique<dds::SerializedReader>(participant, topic, type, reader_qos);
    RecordedTopic t;
    t.topic = topic;
    t.dds_type_name = type;
    t.qos_profile = profile;
    t.writer_qos = dds::describe(stored);
    t.reader_qos = dds::describe(reader_qos);
    {
      std::lock_guard lock(mu);
      s.index = summary.topics.size();
      summary.topics.push_back(t);
    }
    ws.attach(s.reader->core().read_condition(), static_cast<dds_attach_t>(subs.size()));
    subs.push_back(std::move(s));
    say("recording " + topic + " [" + type + "] " +
        (profile.empty() ? "" : "profile " + profile + ", ") + "writer " + t.writer_qos +
        "; reader " + t.reader_qos);
  }

  // Takes every available sample of every topic into the bag.
  void drain() {
    for (auto& s : subs) {
      for (;;) {
        auto batch = s.reader->take(64);
        if (batch.empty()) break;
        std::uint64_t bytes = 0;
        Time first{-1};
        Time last{0};
        for (const auto& x : batch) {
          const Time log_time = x.reception_time;
          // DDS_TIME_INVALID (-1) or a clock before the epoch: MCAP times are unsigned.
          const Time publish_time = x.source_timestamp.ns >= 0 ? x.source_timestamp : log_time;
          writer.write(s.channel, log_time, publish_time, x.bytes);
          bytes += x.bytes.size();
          if (first.ns < 0) first = log_time;
          last = log_time;
        }
        {
          std::lock_guard lock(mu);
          auto& t = summary.topics[s.index];
          if (t.messages == 0) t.first_log_time = first;
          t.last_log_time = last;
          t.messages += batch.size();
          t.bytes += bytes;
          summary.messages += batch.size();
          summary.bytes += bytes;
        }
        if (batch.size() < 64) break;
      }
      const auto inc = s.reader->core().incompatible_qos();
      if (inc.total_count > s.incompatible_reported) {
        s.incompatible_reported = inc.total_count;
        warn("'" + summary_topic(s) + "': a writer offers an incompatible QoS (" + inc.last_policy +
             "); its samples are not recorded");
      }
    }
  }

  std::string summary_topic(const Subscription& s) {
    std::lock_guard lock(mu);
    return summary.topics[s.index].topic;
  }
};

Recorder::Recorder(dds::Participant& participant, RecorderOptions options)
    : impl_(std::make_unique<Impl>(participant, std::move(options))) {}

Recorder::~Recorder() = default;

void Recorder::set_log(std::function<void(const std::string&)> log) {
  impl_->log = std::move(log);
}

RecordingSummary Recorder::run(std::stop_token stop) {
  Impl& m = *impl_;
  if (m.ran) throw InvalidArgument("Recorder::run: called twice (one recording per Recorder)");
  m.ran = true;
  const auto start = Clock::now();
  const auto end = m.opt.duration.count() > 0 ? start + m.opt.duration : Clock::time_point::max();
  dds::WaitSet ws(m.participant);
  std::stop_callback wake(stop, [&ws] { ws.wake(); });
  auto next_discovery = start;
  auto next_flush = start + m.opt.flush_period;
  for (;;) {
    auto now = Clock::now();
    if (stop.stop_requested() || now >= end) break;
    if (now >= next_discovery) {
      m.discover(ws);
      next_discovery = now + m.opt.discovery_period;
    }
    const auto until = std::min({next_discovery, next_flush, end});
    now = Clock::now();
    if (until > now) ws.wait(until - now);
    m.drain();
    if (Clock::now() >= next_flush) {
      m.writer.flush();
      next_flush = Clock::now() + m.opt.flush_period;
    }
  }
  m.drain();
  m.writer.close();
  std::lock_guard lock(m.mu);
  for (const auto& t : m.opt.topics) {
    if (!m.summary.topic(t) && !m.ignored.count(t)) m.summary.missing.push_back(t);
  }
  m.summary.elapsed = Clock::now() - start;
  m.summary.finished = true;
  return m.summary;
}

RecordingSummary Recorder::progress() const {
  std::lock_guard lock(impl_->mu);
  RecordingSummary s = impl_->summary;
  s.elapsed = Duration{0};
  return s;
}

}  // namespace encircle::recorder
