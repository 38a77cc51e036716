// encircle fake maestro [--channels N] [--crc] [--home off|ignore|goto] [--link PATH]: a fake
// Pololu Maestro on a pseudo-terminal, printing the device path to give pan_servo's `device`
// (docs/hardware.md "Testing each adapter without the robot"). Every second it prints each
// channel's target and position and the violations counted; the exit status is 1 when any
// protocol violation occurred.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include "cli.hpp"
#include "encircle/pan_servo/fake_maestro.hpp"

namespace encircle::cli {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = fake_command(root)->add_subcommand(
      "maestro", "a fake Pololu Maestro servo controller (compact protocol) on a pseudo-terminal");
  auto o = std::make_shared<pan_servo::FakeMaestroOptions>();
  auto home = std::make_shared<std::string>("off");
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--channels", o->channels, "servo channels (6: Micro Maestro)")
      ->check(CLI::Range(1, 24));
  cmd->add_flag("--crc", o->crc, "CRC mode: every command must carry its CRC-7 byte");
  cmd->add_option("--home", *home, "every channel's 'On startup or error' setting")
      ->check(CLI::IsMember({"off", "ignore", "goto"}));
  cmd->add_option("--home-us", o->home_us, "home pulse with --home goto (µs)");
  cmd->add_option("--min-us", o->min_pulse_us, "every channel's minimum pulse (µs)");
  cmd->add_option("--max-us", o->max_pulse_us, "every channel's maximum pulse (µs)");
  cmd->add_option("--link", o->link_path, "also make this stable path (a symlink to the pty)");
  cmd->add_flag("--quiet", *quiet, "print only the device path");
  cmd->callback([o, home, quiet, &exit_code] {
    o->home_mode = pan_servo::home_mode_from_string(*home);
    pan_servo::FakeMaestro fake(*o);
    std::cout << fake.path() << std::endl;
    if (!*quiet) {
      std::cerr << "fake Maestro (" << o->channels << " channels" << (o->crc ? ", CRC" : "")
                << ", home " << *home << ") on " << fake.path() << " (Ctrl-C to stop)\n";
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    for (int ticks = 1; !g_stop; ++ticks) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (*quiet || ticks % 10 != 0) continue;
      const auto s = fake.snapshot();
      std::string line;
      for (std::size_t i = 0; i < s.channels.size(); ++i) {
        const auto& c = s.channels[i];
        if (c.target_qus == 0 && c.position_qus == 0) continue;
        char buf[96];
        std::snprintf(buf, sizeof buf, "ch%zu %.2f->%.2f us  ", i, c.position_qus / 4.0,
                      c.target_qus / 4.0);
        line += buf;
      }
      std::cerr << (line.empty() ? "all channels off  " : line) << "commands " << s.commands
                << "  queries " << s.queries_answered << "  violations " << s.violations
                << (s.last_violation.empty() ? "" : " (last: " + s.last_violation + ")") << "\n";
    }
    const auto s = fake.snapshot();
    std::cerr << "bytes " << s.bytes_received << ", commands " << s.commands << ", violations "
              << s.violations << "\n";
    exit_code = s.violations == 0 ? 0 : 1;
  });
}

}  // namespace
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace encircle::cli
