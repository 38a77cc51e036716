#pragma once
/// @file
/// Vocabulary of encircle recordings (MCAP files, docs/bag-format.md): schemas, channels,
/// messages, damage reports and the error type. Plain C++, no DDS.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "encircle/core/time.hpp"

namespace encircle::bag {

/// MCAP channel id (one per recorded topic).
using ChannelId = std::uint16_t;

/// A file that cannot be written, opened, or (in strict mode) read. what() names the file and,
/// where it applies, the byte offset and the record.
class BagError : public std::runtime_error {
 public:
  BagError(const std::string& message, std::uint64_t offset = kNoOffset)
      : std::runtime_error(message), offset_(offset) {}
  static constexpr std::uint64_t kNoOffset = ~std::uint64_t{0};
  /// Byte offset in the file the error refers to, or kNoOffset.
  std::uint64_t offset() const { return offset_; }

 private:
  std::uint64_t offset_;
};

/// The QoS a topic was recorded with: the profile name of qos/profiles.yaml and its values.
struct QosDescription {
  std::string profile;                                      ///< "sensor_stream"; may be empty
  std::vector<std::pair<std::string, std::string>> values;  ///< ("reliability", "best_effort"), ...
};

/// An MCAP Schema record: for encircle, name = DDS type name, encoding = "omgidl", data = IDL.
struct SchemaInfo {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::string data;
};

/// An MCAP Channel record: one recorded topic.
struct ChannelInfo {
  ChannelId id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;             ///< DDS topic name ("rt/r1/camera/image/compressed")
  std::string message_encoding;  ///< "cdr"
  std::map<std::string, std::string> metadata;  ///< dds_type_name, qos_profile, qos.<policy>, ...

  /// metadata["dds_type_name"], or "" when absent.
  std::string dds_type_name() const;
  /// metadata["qos_profile"], or "" when absent.
  std::string qos_profile() const;
};

/// One recorded sample: the serialized DDS payload (4-byte encapsulation header + CDR).
struct BagMessage {
  ChannelId channel_id = 0;
  std::uint32_t sequence = 0;  ///< per-channel counter (the writer's, or the sample's own)
  Time log_time;               ///< when the recorder received it
  Time publish_time;           ///< the sample's source timestamp
  std::vector<std::uint8_t> data;
};

/// A problem found in a file: where (byte offset of the damaged record) and what.
struct Damage {
  std::uint64_t offset = 0;
  std::string what;
};

}  // namespace encircle::bag
