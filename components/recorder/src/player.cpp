#include "encircle/recorder/player.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>

#include "encircle/bag/bag_reader.hpp"
#include "encircle/core/check.hpp"
#include "encircle/dds/error.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/recorder/qos_metadata.hpp"

namespace encircle::recorder {
namespace {

class SteadyPacingClock final : public PacingClock {
 public:
  Time now() override {
    return Time{
        std::chrono::duration_cast<Duration>(std::chrono::steady_clock::now().time_since_epoch())
            .count()};
  }
  bool sleep_until(Time t, std::stop_token stop) override {
    const std::chrono::steady_clock::time_point tp{
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(Duration{t.ns})};
    std::mutex m;
    std::condition_variable_any cv;
    std::unique_lock lock(m);
    cv.wait_until(lock, stop, tp, [] { return false; });
    return !stop.stop_requested();
  }
};

// QoS of a writer for a channel that records none (a bag from another tool): reliable (it
// matches best-effort and reliable readers alike), volatile, a modest history.
dds::QosProfile fallback_qos() {
  dds::QosProfile q;
  q.reliability = dds::Reliability::kReliable;
  q.history = dds::HistoryKind::kKeepLast;
  q.depth = 16;
  return q;
}

std::string seconds_text(Time t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6f s", t.seconds());
  return buf;
}

constexpr std::size_t kMaxErrors = 20;

struct Played {
  std::unique_ptr<dds::SerializedWriter> writer;
  std::size_t index = 0;  // into report.topics
};

}  // namespace

std::shared_ptr<PacingClock> steady_pacing_clock() {
  return std::make_shared<SteadyPacingClock>();
}

void PlayerOptions::validate() const {
  OptionChecker c("player");
  c.require(!input.empty(), "input", "is empty: give the .mcap file to play");
  c.finite("rate", rate);
  c.gt("rate", rate, 0.0);
  c.le("rate", rate, 1000.0);
  c.ge("wait_for_readers", wait_for_readers, 0);
  c.require(wait_for_readers_timeout.count() >= 0, "wait_for_readers_timeout", "must be >= 0");
  c.require(ack_timeout.count() > 0, "ack_timeout", "must be > 0");
  c.require(drain_timeout.count() >= 0, "drain_timeout", "must be >= 0");
  c.throw_if_any();
}

bool PlaybackReport::clean() const {
  if (!damage.empty() || !skipped.empty()) return false;
  for (const auto& t : topics) {
    if (t.invalid || t.failed || !t.acknowledged) return false;
  }
  return true;
}

struct Player::Impl {
  dds::Participant& participant;
  PlayerOptions opt;
  bag::BagReader reader;
  std::shared_ptr<PacingClock> clock;
  std::function<void(const std::string&)> log;
  std::map<bag::ChannelId, std::size_t> by_channel;  // channel -> index in played
  std::vector<Played> played;
  std::set<std::string> topics;      // played topic names (the cursor's filter)
  std::set<bag::ChannelId> unpaced;  // publish pacing: channels stamped on another clock
  PlaybackReport report;
  bool ran = false;

  Impl(dds::Participant& p, PlayerOptions o)
      : participant(p),
        opt((o.validate(), std::move(o))),
        reader(opt.input),
        clock(opt.clock ? opt.clock : steady_pacing_clock()) {
    report.path = opt.input;
    const std::set<std::string> wanted(opt.topics.begin(), opt.topics.end());
    std::set<std::string> in_file;
    std::map<std::string, std::size_t> by_topic;
    for (const auto& ch : reader.channels()) {
      in_file.insert(ch.topic);
      if (!wanted.empty() && !wanted.count(ch.topic)) continue;
      add_channel(ch, by_topic);
    }
    std::vector<std::string> unknown;
    for (const auto& t : wanted) {
      if (!in_file.count(t)) unknown.push_back(t);
    }
    if (!unknown.empty()) {
      std::string msg = opt.input.string() + ": not in the recording:";
      for (const auto& t : unknown) msg += " " + t;
      msg += " (recorded:";
      for (const auto& t : in_file) msg += " " + t;
      throw InvalidArgument(msg + ")");
    }
    if (played.empty()) {
      std::string msg = opt.input.string() + ": nothing to play";
      for (const auto& s : report.skipped) msg += "; " + s;
      throw InvalidArgument(msg);
    }
    if (opt.pacing == PacingTime::kPublishTime && !opt.as_fast_as_possible) find_pacing_clock();
  }

  // Publish-time pacing needs one clock, but a recording can hold several: in a lockstep run the
  // components stamp samples with simulation time, while the runtime's status and the lockstep
  // protocol's messages carry Cyclone's wall clock. Channels are grouped by (first publish time -
  // first log time), within kSameClock of each other. Log times are the recorder's wall clock, so
  // the group that paces is the one off the log clock (publish pacing is asked for to follow that
  // other clock), then the one with the most topics; the other groups are written in log order
  // without waiting (waiting for a wall-clock stamp on a simulation timeline would take decades).
  void find_pacing_clock() {
    constexpr Duration kSameClock = std::chrono::hours(1);
    struct Skew {
      Duration d;
      bag::ChannelId id;
      std::string topic;
    };
    std::vector<Skew> skews;
    for (const auto& entry : by_channel) {
      const bag::ChannelId id = entry.first;
      const auto* ch = reader.channel(id);
      bag::MessageFilter f;
      f.topics = {ch->topic};
      auto c = reader.messages(f);
      while (auto m = c.next()) {
        if (m->channel_id != id) continue;
        skews.push_back({m->publish_time - m->log_time, id, ch->topic});
        break;
      }
    }
    if (skews.empty()) return;
    std::sort(skews.begin(), skews.end(), [](const Skew& a, const Skew& b) { return a.d < b.d; });
    std::vector<std::vector<const Skew*>> groups;
    for (const auto& k : skews) {
      if (groups.empty() || k.d - groups.back().back()->d > kSameClock) groups.emplace_back();
      groups.back().push_back(&k);
    }
    auto off_log_clock = [&](const std::vector<const Skew*>& g) {
      return std::chrono::abs(g.front()->d) > kSameClock;
    };
    std::size_t best = 0;
    for (std::size_t g = 1; g < groups.size(); ++g) {
      const auto key = [&](std::size_t i) {
        return std::pair{off_log_clock(groups[i]), groups[i].size()};
      };
      if (key(g) > key(best)) best = g;
    }
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if (g == best) continue;
      for (const auto* k : groups[g]) {
        unpaced.insert(k->id);
        report.warnings.push_back(k->topic +
                                  ": source timestamps on another clock than the pacing topics' "
                                  "(e.g. wall vs simulation time): written in log order, unpaced");
      }
    }
  }

  void add_channel(const bag::ChannelInfo& ch, std::map<std::string, std::size_t>& by_topic) {
    std::string type = ch.dds_type_name();
    if (type.empty()) {
      if (const auto* s = reader.schema_of(ch)) type = s->name;
    }
    if (ch.message_encoding != "cdr") {
      report.skipped.push_back(ch.topic + ": message encoding '" + ch.message_encoding +
                               "' is not cdr");
      return;
    }
    if (!dds::descriptor_by_type_name(type)) {
      report.skipped.push_back(ch.topic + ": type '" + type + "' is not an encircle type");
      return;
    }
    if (const auto it = by_topic.find(ch.topic); it != by_topic.end()) {
      const auto& t = report.topics[played[it->second].index];
      if (t.dds_type_name != type) {
        report.skipped.push_back(ch.topic + " (channel " + std::to_string(ch.id) + "): type " +
                                 type + " differs from " + t.dds_type_name +
                                 " of an earlier channel");
        return;
      }
      by_channel[ch.id] = it->second;  // a second channel of one topic: the same writer
      return;
    }
    dds::QosProfile q;
    try {
      q = qos_from_metadata(ch, fallback_qos());
    } catch (const InvalidArgument& e) {
      report.skipped.push_back(e.what());
      return;
    }
    if (!has_recorded_qos(ch)) {
      report.warnings.push_back(
          ch.topic + ": the recording stores no QoS; playing reliable, volatile, keep_last 16");
    }
    // A lifespan counts from the source timestamp: with the recording's timestamps every sample
    // would be expired on arrival. Lifespan is not matched between writer and reader: drop it.
    q.lifespan.reset();
    if (opt.as_fast_as_possible) {
      // Reliable flow control paces the replay: keep_all writers block on unacknowledged data.
      q.reliability = dds::Reliability::kReliable;
      q.history = dds::HistoryKind::kKeepAll;
      q.max_samples.reset();
      q.max_blocking_time = opt.ack_timeout;
    }
    Played p;
    p.writer = std::make_unique<dds::SerializedWriter>(participant, ch.topic, type, q);
    p.index = report.topics.size();
    PlayedTopic t;
    t.topic = ch.topic;
    t.dds_type_name = type;
    t.qos = dds::describe(q);
    report.topics.push_back(t);
    by_topic[ch.topic] = played.size();
    by_channel[ch.id] = played.size();
    topics.insert(ch.topic);
    played.push_back(std::move(p));
  }

  void say(const std::string& line) {
    if (log) log(line);
  }

  void wait_for_readers(std::stop_token stop) {
    if (opt.wait_for_readers > 0) {
      say("waiting up to " + fmt::format("{:g}", to_seconds(opt.wait_for_readers_timeout)) +
          " s for " + std::to_string(opt.wait_for_readers) + " reader(s) per topic");
      const auto deadline = clock->now() + opt.wait_for_readers_timeout;
      for (const auto& p : played) {
        while (p.writer->core().matched().current_count < opt.wait_for_readers &&
               !stop.stop_requested()) {
          const Time now = clock->now();
          if (now >= deadline) break;
          clock->sleep_until(std::min(deadline, now + std::chrono::milliseconds(10)), stop);
        }
      }
    }
    for (const auto& p : played) {
      auto& t = report.topics[p.index];
      t.readers_at_start = p.writer->core().matched().current_count;
      if (t.readers_at_start < opt.wait_for_readers) {
        report.warnings.push_back(t.topic + ": " + std::to_string(t.readers_at_start) + " of " +
                                  std::to_string(opt.wait_for_readers) + " readers after " +
                                  fmt::format("{:g}", to_seconds(opt.wait_for_readers_timeout)) +
                                  " s; playing anyway");
      }
    }
  }

  void write(Played& p, const bag::BagMessage& m) {
    auto& t = report.topics[p.index];
    try {
      if (opt.keep_source_timestamps)
        p.writer->write(m.data, m.publish_time);
      else
        p.writer->write(m.data);
    } catch (const dds::DdsError& e) {
      ++t.failed;
      if (report.errors.size() < kMaxErrors)
        report.errors.push_back(t.topic + " at " + seconds_text(m.log_time) + ": " + e.what());
      return;
    } catch (const std::invalid_argument& e) {
      ++t.invalid;
      if (report.errors.size() < kMaxErrors)
        report.errors.push_back(t.topic + " at " + seconds_text(m.log_time) + ": " + e.what());
      return;
    }
    ++t.messages;
    ++report.messages;
  }

  // One pass through the recording; returns the number of messages met (played or not).
  std::uint64_t pass(std::stop_token stop, std::optional<Time>& first_write) {
    bag::MessageFilter filter;
    filter.topics = topics;
    auto cursor = reader.messages(filter);
    std::optional<Time> origin_rec;
    Time origin_wall{};
    std::uint64_t met = 0;
    while (auto m = cursor.next()) {
      if (stop.stop_requested()) {
        report.stopped = true;
        break;
      }
      const auto it = by_channel.find(m->channel_id);
      if (it == by_channel.end()) continue;
      ++met;
      if (unpaced.count(m->channel_id)) {  // publish pacing, another clock: no wait
        if (!first_write) first_write = clock->now();
        write(played[it->second], *m);
        continue;
      }
      const Time t_rec = opt.pacing == PacingTime::kLogTime ? m->log_time : m->publish_time;
      if (!origin_rec) {
        origin_rec = t_rec;
        origin_wall = clock->now();
      }
      if (!opt.as_fast_as_possible) {
        const Duration offset = std::max(Duration{0}, t_rec - *origin_rec);
        report.recording_span = std::max(report.recording_span, offset);
        const Time target =
            origin_wall +
            Duration{static_cast<std::int64_t>(static_cast<double>(offset.count()) / opt.rate)};
        if (!clock->sleep_until(target, stop)) {
          report.stopped = true;
          break;
        }
        report.max_lateness = std::max(report.max_lateness, clock->now() - target);
      } else {
        report.recording_span =
            std::max(report.recording_span, std::max(Duration{0}, t_rec - *origin_rec));
      }
      if (!first_write) first_write = clock->now();
      write(played[it->second], *m);
    }
    return met;
  }

  void drain() {
    const Time deadline = clock->now() + opt.drain_timeout;
    for (const auto& p : played) {
      const Duration left = std::max(Duration{0}, deadline - clock->now());
      if (!p.writer->core().wait_for_acks(left)) report.topics[p.index].acknowledged = false;
    }
  }
};

Player::Player(dds::Participant& participant, PlayerOptions options)
    : impl_(std::make_unique<Impl>(participant, std::move(options))) {}

Player::~Player() = default;

void Player::set_log(std::function<void(const std::string&)> log) {
  impl_->log = std::move(log);
}

const PlaybackReport& Player::plan() const {
  return impl_->report;
}

PlaybackReport Player::run(std::stop_token stop) {
  Impl& m = *impl_;
  if (m.ran) throw InvalidArgument("Player::run: called twice (one replay per Player)");
  m.ran = true;
  m.wait_for_readers(stop);
  std::optional<Time> first_write;
  std::size_t damage_reported = 0;
  while (!stop.stop_requested()) {
    const std::uint64_t met = m.pass(stop, first_write);
    const auto& damage = m.reader.damage();
    for (; damage_reported < damage.size(); ++damage_reported) {
      m.say("damage at byte " + std::to_string(damage[damage_reported].offset) + ": " +
            damage[damage_reported].what);
    }
    if (m.report.stopped) break;
    ++m.report.loops;
    if (!m.opt.loop || met == 0) break;
  }
  if (stop.stop_requested()) m.report.stopped = true;
  m.drain();
  m.report.damage = m.reader.damage();
  if (first_write) m.report.wall_time = m.clock->now() - *first_write;
  return m.report;
}

}  // namespace encircle::recorder
