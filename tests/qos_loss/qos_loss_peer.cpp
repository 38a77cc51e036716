// The lossy writer of test_qos_loss: a separate process (loss emulation acts on the datagrams a
// domain instance sends, and a reader in the same instance would be served locally).
//   qos_loss_peer DOMAIN CONFIG LOSS_PERMILLE BEST_EFFORT_TOPIC RELIABLE_TOPIC COUNT
// Waits until both writers are matched, then for the line "go" on stdin, then writes headers with
// seq 0..COUNT-1 on both topics (1 ms apart), waits for the reliable reader's acks and exits 0.
// Exit codes: 2 bad arguments, 3 no reader matched, 4 no "go", 5 acks missing, 6 DDS error.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/writer.hpp"

using namespace encircle;
using namespace std::chrono_literals;

int main(int argc, char** argv) {
  if (argc != 7) return 2;
  try {
    dds::ParticipantOptions o;
    o.domain_id = static_cast<dds_domainid_t>(std::stoi(argv[1]));
    o.cyclone_config = argv[2];
    o.extra_config = "<Internal><Test><XmitLossiness>" + std::string(argv[3]) +
                     "</XmitLossiness></Test></Internal>";
    dds::Participant p(o);
    dds::QosProfile best_effort;  // best effort, keep_last 1: nothing is kept for a retransmit
    dds::QosProfile reliable;
    reliable.reliability = dds::Reliability::kReliable;
    reliable.history = dds::HistoryKind::kKeepAll;
    reliable.max_blocking_time = 10s;
    dds::Writer<msg::Header> be(p, argv[4], best_effort);
    dds::Writer<msg::Header> rel(p, argv[5], reliable);
    const int count = std::stoi(argv[6]);
    if (!be.wait_for_readers(1, 20s) || !rel.wait_for_readers(1, 20s)) return 3;
    std::string line;
    if (!std::getline(std::cin, line) || line != "go") return 4;
    dds::Sample<msg::Header> h;
    for (int i = 0; i < count; ++i) {
      dds::fill_header(*h, Time{1'000'000LL * i}, static_cast<std::uint32_t>(i), "world");
      be.write(*h);
      rel.write(*h);
      std::this_thread::sleep_for(1ms);
    }
    return rel.wait_for_acks(30s) ? 0 : 5;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qos_loss_peer: %s\n", e.what());
    return 6;
  }
}
