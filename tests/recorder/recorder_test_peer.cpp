// The other process of the cross-process recorder tests.
//   recorder_test_peer play DOMAIN CONFIG FILE
//     replays FILE as fast as possible once every topic has a reader; exit 0 when the replay
//     was clean (nothing damaged, skipped, invalid or unacknowledged), 1 otherwise.
#include <chrono>
#include <cstdio>
#include <string>

#include "encircle/recorder/player.hpp"

using namespace encircle;

int main(int argc, char** argv) {
  if (argc != 5 || std::string(argv[1]) != "play") return 2;
  try {
    dds::Participant p({static_cast<dds_domainid_t>(std::stoi(argv[2])), argv[3], ""});
    recorder::PlayerOptions o;
    o.input = argv[4];
    o.as_fast_as_possible = true;
    o.wait_for_readers = 1;
    o.wait_for_readers_timeout = std::chrono::seconds(20);
    o.drain_timeout = std::chrono::seconds(20);
    recorder::Player player(p, o);
    const auto r = player.run();
    std::printf("recorder_test_peer: played %llu messages in %.3f s\n",
                static_cast<unsigned long long>(r.messages), to_seconds(r.wall_time));
    for (const auto& w : r.warnings) std::printf("recorder_test_peer: %s\n", w.c_str());
    return r.clean() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "recorder_test_peer: %s\n", e.what());
    return 2;
  }
}
