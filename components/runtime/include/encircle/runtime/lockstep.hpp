#pragma once
/// @file
/// The deterministic lockstep protocol (docs/architecture.md, "Time"): its topics and QoS, the
/// tick and ack vocabulary shared by the clock master (clock_master.hpp) and every container's
/// lockstep client (lockstep_client.hpp), the stop request they share with the container, and the
/// visibility rule that holds samples back until their simulation time has passed.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/dds/owned_sample.hpp"
#include "encircle/dds/qos.hpp"

namespace encircle::runtime::lockstep {

inline constexpr const char* kTickTopic = "rt/encircle/lockstep";  ///< the master's ticks
inline constexpr const char* kAckTopic = "rt/encircle/clock_ack";  ///< the clients' answers
inline constexpr const char* kClockTopic = "rt/clock";  ///< ROS 2 tools' view of sim time

/// Every tick and every ack must arrive: reliable, keep-all, and a writer may block up to
/// kProtocolMaxBlocking for a slow reader before the write fails.
inline constexpr Duration kProtocolMaxBlocking = std::chrono::seconds(10);
dds::QosProfile protocol_qos();

/// How often the join loops say whom they are still waiting for.
inline constexpr Duration kProgressReportPeriod = std::chrono::seconds(5);

/// Samples written, per topic (cumulative since the start of the run).
using TopicCounts = std::map<std::string, std::uint64_t>;

/// One tick of the master: its number, its simulation time, and what every host had written by
/// the end of the previous tick (from their acks).
struct Tick {
  std::uint64_t k = 0;
  Time time{0};
  TopicCounts written;
};

/// A client's answer (msg::ClockAck without the DDS types).
struct Ack {
  enum class State { kJoining, kReady, kTickDone, kLeaving };
  std::string client;
  State state = State::kJoining;
  std::uint64_t tick = 0;  ///< ticks finished
  Time time{0};            ///< simulation time of the last finished tick
  std::string detail;      ///< why it leaves
  TopicCounts written;     ///< cumulative written counts of that host
  /// READY: the host is in peer mode (it reads every host's acks and starts each tick from them;
  /// docs/architecture.md, "Time"). On the wire: READY with detail kPeerModeDetail.
  bool peer = false;
  /// READY in peer mode: the host runs lookahead when every host does (ClockSpec::lookahead),
  /// with what it declared: the topics it reads, those with a callback that may write
  /// (Delivery::kMayWrite), and those with such a callback of a component that may end the run.
  bool lookahead = false;
  std::set<std::string> reads{}, writing_inputs{}, stopping_inputs{};
  /// TICK_DONE in lookahead mode: the first tick after `tick` at which this host may write a
  /// sample / end the run by itself (its timers, duration, leave_at), not counting samples it has
  /// not delivered yet; kNever when it cannot. -1: not given (no lookahead).
  std::int64_t next_write = -1;
  std::int64_t next_stop = -1;
};
inline constexpr const char* kPeerModeDetail = "peer acks";
/// Lookahead: a tick that never comes.
inline constexpr std::int64_t kNever = INT64_MAX / 4;

/// What a host may do before the others hear from it again (lookahead): the first tick at which
/// it may write, and at which it may end the run, by itself (LockstepHost::horizon).
struct Horizon {
  std::int64_t write = kNever;
  std::int64_t stop = kNever;
};
/// The first tick (of `step`) whose time is at or after `due` (Time{INT64_MAX}: kNever).
std::int64_t tick_at_or_after(Time due, Duration step);

/// Why a run ends, shared by the container, its lockstep client and the clock master; the first
/// reason given wins. Thread-safe.
class StopRequest {
 public:
  /// Called (once per request) after a request, e.g. to wake an executor blocked on a waitset.
  void on_request(std::function<void()> wake) { wake_ = std::move(wake); }
  void request(const std::string& reason);
  bool requested() const { return flag_.load(); }
  std::string reason() const;

 private:
  std::atomic<bool> flag_{false};
  mutable std::mutex mu_;
  std::string reason_;
  std::function<void()> wake_;
};

/// Samples taken from one reader and held until they become visible: a sample is delivered at the
/// first tick whose time is after its source timestamp (so a sample written during tick k is seen
/// at tick k+1 whatever the process layout), in source-timestamp order, and with a keep_last
/// depth only the newest `depth` of those visible at once are delivered.
///
/// The queue is bounded (kMaxHeldSamples per port): a sample is held only until the clock passes
/// its source timestamp, so thousands held at once mean a writer whose stamps run ahead of the
/// clock (a wrong clock source, a foreign participant) and whose samples would never be delivered
/// while memory grows. push() then throws HeldSamplesFull, which fails the receiving component
/// with the port's numbers instead of holding more.
class HeldSamples {
 public:
  static constexpr std::size_t kMaxHeldSamples = 10000;  // 5.5 min of a 30 Hz stream
  struct Held {
    dds::OwnedSample sample;
    Time source_timestamp{0};
  };
  class HeldSamplesFull : public std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  /// Holds a sample; throws HeldSamplesFull (held count, the newest and oldest stamps) at the
  /// bound.
  void push(dds::OwnedSample sample, Time source_timestamp);
  /// Removes every sample written before `now` and returns those to deliver, oldest first.
  std::vector<Held> release(Time now, std::optional<std::size_t> keep_last);
  std::size_t size() const { return held_.size(); }
  bool empty() const { return held_.empty(); }
  /// Samples superseded before delivery (keep_last depth).
  std::uint64_t superseded() const { return superseded_; }

 private:
  std::deque<Held> held_;
  std::uint64_t superseded_ = 0;
};

}  // namespace encircle::runtime::lockstep
