#include "encircle/dds/discovery.hpp"

#include <array>
#include <thread>

#include "encircle/dds/entity.hpp"
#include "encircle/dds/error.hpp"

namespace encircle::dds {

std::vector<DiscoveredEndpoint> discover(Participant& p, bool writers, const std::string& topic, Duration wait) {
  const dds_entity_t rd = dds_create_reader(
      p.handle(), writers ? DDS_BUILTIN_TOPIC_DCPSPUBLICATION : DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
  check(rd, "dds_create_reader", writers ? "DCPSPublication" : "DCPSSubscription");
  Entity owner(rd);
  std::vector<DiscoveredEndpoint> out;
  const auto deadline = std::chrono::steady_clock::now() + wait;
  for (;;) {
    std::array<void*, 512> buf{};
    std::array<dds_sample_info_t, 512> info{};
    const dds_return_t n = dds_read(rd, buf.data(), info.data(), buf.size(), buf.size());
    check(n, "dds_read", "built-in discovery topic");
    out.clear();
    for (dds_return_t i = 0; i < n; ++i) {
      if (!info[i].valid_data || info[i].instance_state != DDS_IST_ALIVE) continue;
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(buf[i]);
      if (!e->topic_name || !e->type_name) continue;
      if (!topic.empty() && topic != e->topic_name) continue;
      out.push_back({e->topic_name, e->type_name, e->qos ? profile_from_qos(e->qos) : QosProfile{}, writers});
    }
    if (n > 0) dds_return_loan(rd, buf.data(), n);
    if ((!topic.empty() && !out.empty()) || std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return out;
}

}  // namespace encircle::dds
