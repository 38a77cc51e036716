#include "encircle/serial/fake_device.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <thread>
#include <vector>

#include "encircle/serial/pty.hpp"

namespace encircle::serial {

using namespace std::chrono_literals;

namespace {
/// Longest wait in one read, so that requests from other threads wait at most this long.
constexpr auto kSlice = 5ms;
/// How long unplug()/replug() wait for the loop; a loop that does not answer in this time is
/// stuck, and the caller's own checks then fail on the state they find.
constexpr auto kRequestWait = 2s;
/// A loop late by more than this many ticks (a loaded machine) restarts its time base instead of
/// catching up in a burst of ticks, which a real device never produces.
constexpr int kMaxLateTicks = 10;
}  // namespace

struct FakeDeviceLoop::Thread {
  std::atomic<bool> stop{false};
  std::thread thread;
};

FakeDeviceLoop::FakeDeviceLoop(std::string link_path, Duration tick, std::mutex& mu)
    : mu_(mu), tick_(tick), pty_(std::make_unique<PseudoTerminal>(std::move(link_path))) {}

FakeDeviceLoop::~FakeDeviceLoop() {
  stop();
}

void FakeDeviceLoop::start(Hooks hooks) {
  hooks_ = std::move(hooks);
  thread_ = std::make_unique<Thread>();
  thread_->thread = std::thread([this] { run(); });
}

void FakeDeviceLoop::stop() {
  if (!thread_) return;
  thread_->stop = true;
  if (thread_->thread.joinable()) thread_->thread.join();
  thread_.reset();
}

std::string FakeDeviceLoop::path() const {
  return pty_->path();
}

bool FakeDeviceLoop::plugged() const {
  return pty_->is_open();
}

void FakeDeviceLoop::unplug() {
  plug(-1);
}

void FakeDeviceLoop::replug() {
  plug(+1);
}

void FakeDeviceLoop::plug(int request) {
  std::unique_lock lk(mu_);
  plug_request_ = request;
  const auto want = ++plug_asked_;
  plug_cv_.wait_for(lk, kRequestWait, [&] { return plug_done_ >= want; });
}

void FakeDeviceLoop::inject(std::span<const std::uint8_t> bytes) {
  std::lock_guard lk(mu_);
  to_inject_.insert(to_inject_.end(), bytes.begin(), bytes.end());
}

IoResult FakeDeviceLoop::write(std::span<const std::uint8_t> bytes, Duration timeout) {
  return pty_->write_all(bytes, timeout);
}

void FakeDeviceLoop::serve_requests() {
  if (plug_request_ != 0) {
    if (plug_request_ < 0) {
      pty_->unplug();
    } else {
      pty_->replug();
      if (hooks_.replugged) hooks_.replugged();
    }
    plug_request_ = 0;
    ++plug_done_;
    plug_cv_.notify_all();
  }
  if (!to_inject_.empty() && pty_->is_open()) pty_->write_all(to_inject_, 50ms);
  to_inject_.clear();
}

void FakeDeviceLoop::run() {
  auto next = Clock::now();
  std::array<std::uint8_t, 512> buf{};
  while (!thread_->stop) {
    next += tick_;
    // Read what the adapter writes until the next tick, in slices, serving requests between.
    for (;;) {
      {
        std::lock_guard lk(mu_);
        serve_requests();
      }
      const auto left = next - Clock::now();
      if (left <= Clock::duration::zero()) break;
      const auto slice = std::min<Clock::duration>(left, kSlice);
      if (!pty_->is_open()) {
        std::this_thread::sleep_for(slice);
        continue;
      }
      const IoResult r = pty_->read_some(buf, std::chrono::duration_cast<Duration>(slice));
      if (r.ok() && r.bytes > 0) {
        const auto arrival = Clock::now();
        std::lock_guard lk(mu_);
        if (hooks_.received) hooks_.received(std::span(buf.data(), r.bytes), arrival);
      }
    }
    std::lock_guard lk(mu_);
    if (pty_->is_open() && hooks_.tick) hooks_.tick();
    if (Clock::now() - next > kMaxLateTicks * tick_) next = Clock::now();
  }
}

}  // namespace encircle::serial
