// encircle fake create [--model create1|create2] [--link PATH]: a fake robot on a pseudo-terminal,
// printing the device path to give the adapter (docs/hardware.md "Testing each adapter without the
// robot"). The `fake` parent command is shared with other device fakes (each cmd file adds its
// own).
#include <atomic>
#include <csignal>
#include <iostream>
#include <thread>

#include "cli.hpp"
#include "encircle/create_base/fake_create.hpp"

namespace encircle::cli {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

void wait_for_signal(const std::function<void()>& every_second) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  int ticks = 0;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (++ticks % 10 == 0) every_second();
  }
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = fake_command(root)->add_subcommand(
      "create", "a fake iRobot Create (Open Interface) on a pseudo-terminal");
  auto model = std::make_shared<std::string>("create1");
  auto link = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--model", *model, "create1 or create2")
      ->check(CLI::IsMember({"create1", "create2"}));
  cmd->add_option("--link", *link, "also make this stable path (a symlink to the pty)");
  cmd->add_flag("--quiet", *quiet, "print only the device path");
  cmd->callback([model, link, quiet, &exit_code] {
    create_base::FakeCreateOptions o;
    o.model = create_base::oi::model_from_string(*model);
    o.link_path = *link;
    create_base::FakeCreate fake(o);
    std::cout << fake.path() << std::endl;
    if (!*quiet) std::cerr << "fake " << *model << " on " << fake.path() << " (Ctrl-C to stop)\n";
    wait_for_signal([&] {
      if (*quiet) return;
      const auto s = fake.snapshot();
      std::cerr << "mode " << create_base::oi::to_string(s.mode) << "  wheels ("
                << s.wheels.right_mm_s << ", " << s.wheels.left_mm_s << ") mm/s  pose (" << s.x_m
                << ", " << s.y_m << ", " << s.yaw_rad << ")  commands " << s.commands << "  frames "
                << s.frames_sent << "  violations " << s.violations
                << (s.last_violation.empty() ? "" : " (last: " + s.last_violation + ")") << "\n";
    });
    exit_code = fake.snapshot().violations == 0 ? 0 : 1;
  });
}

}  // namespace
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace encircle::cli
