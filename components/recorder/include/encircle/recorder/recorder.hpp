#pragma once
/// @file
/// Recorder: writes DDS topics of any project type into one MCAP bag (`encircle record`). Each
/// topic's type and writer QoS are discovered on the bus; its reader requests what every writer
/// offers (reader_qos_for) so latched samples arrive too; every sample is stored exactly as
/// received (serialized bytes, log_time = reception time, publish_time = source timestamp) under
/// a channel that carries the DDS type name, the writers' QoS and the type's self-contained IDL.
/// Topics that appear later are picked up by periodic re-discovery.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "encircle/bag/bag_writer.hpp"
#include "encircle/core/time.hpp"
#include "encircle/dds/participant.hpp"
#include "encircle/dds/qos.hpp"

namespace encircle::recorder {

/// Options of Recorder.
struct RecorderOptions {
  std::filesystem::path output;     ///< the .mcap file to create (truncated if it exists)
  std::vector<std::string> topics;  ///< DDS topic names to record ("rt/r1/camera/image/compressed")
  bool all_topics = false;          ///< also record every other topic of a project type found
  Duration duration{0};             ///< stop after this long; 0 = until the stop token fires
  Duration discovery_period = std::chrono::milliseconds(500);  ///< how often to look for new topics
  Duration flush_period = std::chrono::seconds(1);  ///< bag flush: a crash loses at most this much
  std::int32_t min_reader_depth = 256;  ///< keep_last depth of the readers (samples between takes)
  std::vector<dds::QosProfile> known_profiles;  ///< to name the QoS in the channel metadata
  std::vector<std::filesystem::path>
      idl_paths;              ///< IDL for schemas; empty: TypeRegistry::default_paths()
  bag::BagWriterOptions bag;  ///< chunking, compression
  /// Throws encircle::InvalidArgument naming every broken field.
  void validate() const;
};

/// One recorded topic.
struct RecordedTopic {
  std::string topic;
  std::string dds_type_name;
  std::string qos_profile;  ///< the profile the writers' QoS matches, or ""
  std::string writer_qos;   ///< dds::describe() of the (first) writer's QoS, as stored
  std::string reader_qos;   ///< dds::describe() of the QoS the recorder subscribed with
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;  ///< serialized payload bytes
  Time first_log_time;
  Time last_log_time;
};

/// What a recording holds, so far or at the end.
struct RecordingSummary {
  std::filesystem::path path;
  std::vector<RecordedTopic> topics;  ///< in the order they were subscribed
  std::vector<std::string> missing;   ///< requested topics that never had a writer
  std::vector<std::string> warnings;  ///< topics skipped (not a project type, ...), QoS conflicts
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;
  Duration elapsed{0};    ///< steady time from run() to the end
  bool finished = false;  ///< run() returned and the file was closed (summary written)
  /// The topic by name, or nullptr.
  const RecordedTopic* topic(const std::string& name) const;
};

/// Records topics into one bag. Construct, then call run() once (typically on its own thread);
/// progress() may be called from any thread meanwhile.
class Recorder {
 public:
  /// Validates the options, loads the IDL and creates the bag file. Throws
  /// encircle::InvalidArgument (options, IDL) or bag::BagError (file).
  Recorder(dds::Participant& participant, RecorderOptions options);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Called on run()'s thread for each notable event ("recording rt/x [type] (qos)", a warning).
  void set_log(std::function<void(const std::string&)> log);

  /// Records until `stop` is requested or options.duration has passed, then takes what is left,
  /// closes the bag (writing its summary) and returns the summary. Throws bag::BagError on I/O
  /// errors (the file then holds every chunk flushed before).
  RecordingSummary run(std::stop_token stop = {});

  /// A snapshot of what has been recorded so far (thread-safe).
  RecordingSummary progress() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace encircle::recorder
