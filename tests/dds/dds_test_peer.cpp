// The other process of the cross-process DDS tests.
//   dds_test_peer echo DOMAIN CONFIG TYPE IN_TOPIC OUT_TOPIC COUNT
//     echoes COUNT serialized samples of TYPE from IN_TOPIC to OUT_TOPIC (reliable), then exits.
//   dds_test_peer echo-all DOMAIN CONFIG PREFIX
//     for every project type i (all_type_names() order) echoes one sample from PREFIX/i/in to
//     PREFIX/i/out, then exits.
//   dds_test_peer offer DOMAIN CONFIG TYPE TOPIC PROFILE SECONDS
//     offers a writer with PROFILE ("best_effort" or "reliable") for SECONDS.
//   dds_test_peer images DOMAIN CONFIG TOPIC BYTES...
//     once a reader matches, writes one CompressedImage per BYTES (its data that long, reliable),
//     then waits for acks (at most 5 s) and exits.
#include <chrono>
#include <memory>
#include <vector>
#include <cstdio>
#include <string>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/dds/writer.hpp"

using namespace encircle;

static dds::QosProfile reliable() {
  dds::QosProfile q;
  q.reliability = dds::Reliability::kReliable;
  q.max_blocking_time = std::chrono::seconds(5);
  q.history = dds::HistoryKind::kKeepAll;
  return q;
}

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  const std::string mode = argv[1];
  try {
    if (mode == "echo" && argc == 8) {
      dds::Participant p({static_cast<dds_domainid_t>(std::stoi(argv[2])), argv[3], ""});
      dds::SerializedReader in(p, argv[5], argv[4], reliable());
      dds::SerializedWriter out(p, argv[6], argv[4], reliable());
      const int count = std::stoi(argv[7]);
      int n = 0;
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (n < count && std::chrono::steady_clock::now() < deadline) {
        in.core().wait_for_data(std::chrono::milliseconds(100));
        for (const auto& s : in.take()) {
          out.write(s.bytes, s.source_timestamp);
          ++n;
        }
      }
      out.core().wait_for_acks(std::chrono::seconds(5));
      return n == count ? 0 : 1;
    }
    if (mode == "echo-all" && argc == 5) {
      dds::Participant p({static_cast<dds_domainid_t>(std::stoi(argv[2])), argv[3], ""});
      const auto types = dds::all_type_names();
      std::vector<std::unique_ptr<dds::SerializedReader>> in;
      std::vector<std::unique_ptr<dds::SerializedWriter>> out;
      for (std::size_t i = 0; i < types.size(); ++i) {
        const std::string base = std::string(argv[4]) + "/" + std::to_string(i);
        in.push_back(std::make_unique<dds::SerializedReader>(p, base + "/in", types[i], reliable()));
        out.push_back(std::make_unique<dds::SerializedWriter>(p, base + "/out", types[i], reliable()));
      }
      std::vector<bool> done(types.size(), false);
      std::size_t n = 0;
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
      while (n < types.size() && std::chrono::steady_clock::now() < deadline) {
        for (std::size_t i = 0; i < types.size(); ++i) {
          if (done[i]) continue;
          for (const auto& s : in[i]->take()) {
            out[i]->write(s.bytes, s.source_timestamp);
            done[i] = true;
            ++n;
          }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      for (auto& w : out) w->core().wait_for_acks(std::chrono::seconds(5));
      return n == types.size() ? 0 : 1;
    }
    if (mode == "images" && argc >= 6) {
      dds::Participant p({static_cast<dds_domainid_t>(std::stoi(argv[2])), argv[3], ""});
      dds::Writer<ros_msg::CompressedImage> w(p, argv[4], reliable());
      if (!w.wait_for_readers(1, std::chrono::seconds(10))) return 1;
      for (int i = 5; i < argc; ++i) {
        dds::Sample<ros_msg::CompressedImage> s;
        dds::set_string(s->format, "jpeg");
        const std::vector<std::uint8_t> data(std::stoul(argv[i]), 0x5a);
        dds::assign_sequence(s->data, std::span<const std::uint8_t>(data));
        w.write(*s);
      }
      w.wait_for_acks(std::chrono::seconds(5));
      return 0;
    }
    if (mode == "offer" && argc == 8) {
      dds::Participant p({static_cast<dds_domainid_t>(std::stoi(argv[2])), argv[3], ""});
      dds::QosProfile q;
      q.reliability = std::string(argv[6]) == "reliable" ? dds::Reliability::kReliable : dds::Reliability::kBestEffort;
      dds::WriterCore w(p, dds::descriptor_by_type_name(argv[4]), argv[5], q);
      std::this_thread::sleep_for(std::chrono::duration<double>(std::stod(argv[7])));
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_test_peer: %s\n", e.what());
    return 3;
  }
  return 2;
}
