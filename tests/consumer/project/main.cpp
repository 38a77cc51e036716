// Publishes and receives one encircle::msg::Header in-process with the installed layer and config.
#include <cstdio>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/qos_profiles.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"

int main() {
  using namespace encircle;
  const auto profiles = dds::QosProfileSet::load_file(std::string(QOS_DIR) + "/profiles.yaml");
  dds::Participant p({77, std::string(QOS_DIR) + "/cyclonedds-loopback.xml", ""});
  auto q = profiles.get("latched");
  dds::Writer<msg::Header> w(p, "rt/consumer/test", q);
  dds::Reader<msg::Header> r(p, "rt/consumer/test", q);
  dds::Sample<msg::Header> h;
  dds::fill_header(*h, Time{5}, 42, "world");
  w.write(*h);
  if (!r.wait_for_data(std::chrono::seconds(5))) return 1;
  for (const auto& s : r.take()) {
    std::printf("received seq %u frame %s\n", s.data.seq, s.data.frame_id);
    return s.data.seq == 42 ? 0 : 1;
  }
  return 1;
}
