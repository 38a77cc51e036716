#pragma once
/// @file
/// Player: replays a bag onto DDS (`encircle play`). One SerializedWriter per recorded topic,
/// with the QoS the topic was recorded with (its writers' QoS from the channel metadata); every
/// sample is written as recorded (the bytes, and optionally its original source timestamp) in
/// log-time order, paced by the recording's time scaled by a rate, or as fast as reliable flow
/// control lets the writers go. A damaged bag plays everything that is recoverable and reports the
/// damage.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "encircle/bag/types.hpp"
#include "encircle/core/time.hpp"
#include "encircle/dds/participant.hpp"

namespace encircle::recorder {

/// The time source that paces replay. The default is std::chrono::steady_clock; tests inject a
/// fake to check the schedule exactly.
class PacingClock {
 public:
  virtual ~PacingClock() = default;
  /// Monotonic time.
  virtual Time now() = 0;
  /// Returns at `t` (at once if t is past), or early with false when `stop` is requested.
  virtual bool sleep_until(Time t, std::stop_token stop) = 0;
};

/// std::chrono::steady_clock, sleeping on a condition variable woken by the stop token.
std::shared_ptr<PacingClock> steady_pacing_clock();

/// Which recorded time paces the replay.
enum class PacingTime {
  kLogTime,      ///< when the recorder received each sample (the timing on the bus)
  kPublishTime,  ///< the samples' source timestamps (simulation time of a lockstep run)
};

/// Options of Player.
struct PlayerOptions {
  std::filesystem::path input;  ///< the .mcap file
  double rate = 1.0;            ///< time scale: 2 plays twice as fast; in (0, 1000]
  /// Ignore timing: every writer reliable keep_all, so a write blocks while reliable readers have
  /// not acknowledged enough of what was sent (Cyclone's writer-history watermarks). Waiting for
  /// acknowledgements after each sample is not used: across processes Cyclone answers it at its
  /// heartbeat pace (measured 1 to 100 ms a sample on loopback), not at the readers' pace.
  bool as_fast_as_possible = false;
  PacingTime pacing = PacingTime::kLogTime;
  std::vector<std::string> topics;     ///< topics to play; empty = all. Unknown names are an error.
  bool loop = false;                   ///< start over at the end until stopped
  bool keep_source_timestamps = true;  ///< write with the recorded publish_time (else: now)
  int wait_for_readers = 0;  ///< before starting, wait until every topic has this many readers
  Duration wait_for_readers_timeout = std::chrono::seconds(10);  ///< ... but no longer than this
  Duration ack_timeout = std::chrono::seconds(10);  ///< as_fast_as_possible: longest blocking write
  Duration drain_timeout = std::chrono::seconds(5);  ///< at the end: reliable readers catch up
  std::shared_ptr<PacingClock> clock;                ///< nullptr: steady_pacing_clock()
  /// Throws encircle::InvalidArgument naming every broken field.
  void validate() const;
};

/// One replayed topic.
struct PlayedTopic {
  std::string topic;
  std::string dds_type_name;
  std::string qos;             ///< dds::describe() of the writer QoS used
  std::uint64_t messages = 0;  ///< written
  std::uint64_t invalid = 0;   ///< samples that did not decode as the type: skipped
  std::uint64_t failed = 0;    ///< writes DDS refused (a reliable writer blocked too long)
  bool acknowledged = true;    ///< every reliable reader acknowledged everything by the end (drain)
  int readers_at_start = 0;    ///< readers matched when playback started
};

/// What a replay did.
struct PlaybackReport {
  std::filesystem::path path;
  std::vector<PlayedTopic> topics;
  std::vector<std::string> skipped;   ///< recorded topics not played, with the reason
  std::vector<std::string> warnings;  ///< readers not found in time, schema problems, ...
  std::vector<std::string> errors;    ///< the first invalid samples (topic, time, reason)
  std::vector<bag::Damage> damage;    ///< damage of the file: what could not be played
  std::uint64_t messages = 0;         ///< written, all topics and loops
  std::uint64_t loops = 0;            ///< complete passes through the recording
  Duration recording_span{0};         ///< first to last pacing time of one pass
  Duration wall_time{0};              ///< from the first write to the end
  Duration max_lateness{0};           ///< worst (actual - scheduled) write time; 0 when unpaced
  bool stopped = false;               ///< the stop token ended the replay early
  /// True when nothing was damaged, skipped or invalid.
  bool clean() const;
};

/// Replays one bag. Construct (opens the file, creates the writers), then run() once.
class Player {
 public:
  /// Validates the options, opens the bag and creates a writer per selected topic. Throws
  /// bag::BagError (not an MCAP file, unreadable), encircle::InvalidArgument (options, a topic
  /// not in the recording, nothing playable).
  Player(dds::Participant& participant, PlayerOptions options);
  ~Player();
  Player(const Player&) = delete;
  Player& operator=(const Player&) = delete;

  /// Called on run()'s thread for notable events (waiting for readers, damage found).
  void set_log(std::function<void(const std::string&)> log);

  /// The topics that will be played and those skipped, before run().
  const PlaybackReport& plan() const;

  /// Waits for readers (options.wait_for_readers), plays the recording (again and again with
  /// loop) until its end or `stop`, waits up to drain_timeout for reliable readers, and reports.
  PlaybackReport run(std::stop_token stop = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace encircle::recorder
