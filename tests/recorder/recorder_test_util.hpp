#pragma once
// Shared by the recorder tests: samples of three types (a 40 KB CompressedImage, the project's
// TargetEstimate and GroundTruth), bags written directly with BagWriter, a bounded collector.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "encircle/bag/bag_writer.hpp"
#include "encircle/core/time.hpp"
#include "encircle/dds/qos.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/test/dds_test.hpp"  // reliable_keep_all

namespace encircle::test {

inline const std::string kImageType = "sensor_msgs::msg::dds_::CompressedImage_";
inline const std::string kEstimateType = "encircle::msg::TargetEstimate";
inline const std::string kTruthType = "encircle::msg::GroundTruth";

/// Serialized samples, different for every n.
std::vector<std::uint8_t> image_bytes(std::uint32_t n, std::size_t data_bytes = 40'000);
std::vector<std::uint8_t> estimate_bytes(std::uint32_t n);
std::vector<std::uint8_t> truth_bytes(std::uint32_t n);

/// A file path unique to the running test, in the system temp dir (removed first if present).
std::filesystem::path temp_bag(const std::string& suffix);

struct BagChannel {
  std::string topic;
  std::string type;
  std::string profile;  // qos_profile metadata, may be empty
};
struct BagMessageSpec {
  std::size_t channel = 0;  // index into the channels
  Time log_time;
  Time publish_time;
  std::vector<std::uint8_t> bytes;
};
/// Writes a bag with BagWriter (schemas from the source tree's IDL). flush_every > 0 closes a
/// chunk after that many messages; the end offset of each closed chunk is returned.
std::vector<std::uint64_t> write_bag(const std::filesystem::path& path,
                                     const std::vector<BagChannel>& channels,
                                     const std::vector<BagMessageSpec>& messages,
                                     std::size_t flush_every = 0);

/// Takes samples until `n` arrived or `timeout` passed, and returns them: callers compare the
/// count (`take_n(r, 1, 200ms)` asserting that nothing more comes is a wait that must time out).
std::vector<dds::SerializedSample> take_n(dds::SerializedReader& r, std::size_t n,
                                          Duration timeout);

}  // namespace encircle::test
