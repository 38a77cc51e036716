#include "recorder_test_util.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include "encircle/dds/convert.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "encircle/recorder/qos_metadata.hpp"

namespace encircle::test {

std::vector<std::uint8_t> image_bytes(std::uint32_t n, std::size_t data_bytes) {
  dds::Sample<ros_msg::CompressedImage> s;
  dds::fill_header(s->header, Time{1'000'000'000LL * n + 5}, "r1/camera");
  dds::set_string(s->format, "jpeg");
  std::vector<std::uint8_t> data(data_bytes);
  for (std::size_t i = 0; i < data_bytes; ++i)
    data[i] = static_cast<std::uint8_t>((i * 31 + n * 7) & 0xff);
  dds::assign_sequence(s->data, std::span<const std::uint8_t>(data));
  return dds::serialize(dds::TypeSupport<ros_msg::CompressedImage>::descriptor(), &*s);
}

std::vector<std::uint8_t> estimate_bytes(std::uint32_t n) {
  dds::Sample<msg::TargetEstimate> s;
  dds::fill_header(s->header, Time{33'000'000LL * n}, n, "world");
  s->position = {1.0 + n, -2.0, 0.43};
  s->velocity = {0.06, 0.0, 0.0};
  for (int i = 0; i < 9; ++i) s->position_covariance[i] = i % 4 == 0 ? 0.01 * (n + 1) : 0.0;
  s->height_m = 0.86;
  s->num_points_used = 10 + n;
  s->num_points_received = 20 + n;
  s->state = 1;
  return dds::serialize(dds::TypeSupport<msg::TargetEstimate>::descriptor(), &*s);
}

std::vector<std::uint8_t> truth_bytes(std::uint32_t n) {
  dds::Sample<msg::GroundTruth> s;
  dds::fill_header(s->header, Time{10'000'000LL * n}, n, "world");
  auto* robots = dds::resize_sequence(s->robots, 2);
  for (std::uint32_t i = 0; i < 2; ++i) {
    dds::set_string(robots[i].name, i == 0 ? "r1" : "r2");
    robots[i].pose.position = {0.1 * n, 1.0 * i, 0.0};
    robots[i].pose.orientation = {0.0, 0.0, 0.0, 1.0};
    robots[i].camera_pose.orientation = {0.5, -0.5, 0.5, -0.5};
    robots[i].velocity.linear = {0.2, 0.0, 0.0};
  }
  s->target_pose.position = {2.0, 1.0 + 0.01 * n, 0.0};
  s->target_pose.orientation = {0.0, 0.0, 0.0, 1.0};
  s->target_height_m = 0.86;
  s->target_radius_m = 0.2;
  s->target_path_progress = 0.001 * n;
  s->target_path_completed = false;
  return dds::serialize(dds::TypeSupport<msg::GroundTruth>::descriptor(), &*s);
}

std::filesystem::path temp_bag(const std::string& suffix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string name =
      std::string("encircle_recorder_") + (info ? info->test_suite_name() : "x") + "_" +
      (info ? info->name() : "x") + "_" + std::to_string(::getpid()) + "_" + suffix + ".mcap";
  auto p = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove(p);
  return p;
}

std::vector<std::uint64_t> write_bag(const std::filesystem::path& path,
                                     const std::vector<BagChannel>& channels,
                                     const std::vector<BagMessageSpec>& messages,
                                     std::size_t flush_every) {
  static const auto types =
      introspection::TypeRegistry::from_paths(introspection::TypeRegistry::default_paths());
  bag::BagWriter w(path);
  std::vector<bag::ChannelId> ids;
  for (const auto& c : channels) {
    dds::QosProfile q = reliable_keep_all();
    ids.push_back(w.add_channel(c.topic, c.type, types.schema_idl(c.type),
                                recorder::describe_qos(q, c.profile)));
  }
  std::vector<std::uint64_t> chunk_ends;
  for (std::size_t i = 0; i < messages.size(); ++i) {
    const auto& m = messages[i];
    w.write(ids.at(m.channel), m.log_time, m.publish_time, m.bytes);
    if (flush_every > 0 && (i + 1) % flush_every == 0) {
      w.flush();
      chunk_ends.push_back(w.stats().bytes_written);
    }
  }
  w.close();
  return chunk_ends;
}

std::vector<dds::SerializedSample> take_n(dds::SerializedReader& r, std::size_t n,
                                          Duration timeout) {
  std::vector<dds::SerializedSample> out;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
    r.core().wait_for_data(std::chrono::milliseconds(50));
    for (auto& s : r.take()) out.push_back(std::move(s));
  }
  return out;
}

}  // namespace encircle::test
