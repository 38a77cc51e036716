#pragma once
/// @file
/// The thread, pseudo-terminal and cross-thread requests every serial device fake shares
/// (create_base's FakeCreate, pan_servo's FakeMaestro). The device logic stays in the fake; this
/// is only the plumbing: one thread that, each `tick`, reads what the adapter wrote (in slices of
/// at most 5 ms, so that requests from other threads are served promptly), hands the bytes to the
/// fake, then calls the fake's tick; and the unplug / replug / inject requests, which other
/// threads queue and the loop carries out, because only the loop's thread touches the pty.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/serial/serial_port.hpp"

namespace encircle::serial {

class PseudoTerminal;

class FakeDeviceLoop {
 public:
  using Clock = std::chrono::steady_clock;
  /// The fake's side. Every hook runs on the loop's thread with the fake's mutex held.
  struct Hooks {
    /// Bytes the adapter wrote, with the time they were read.
    std::function<void(std::span<const std::uint8_t>, Clock::time_point)> received;
    /// Once per tick while plugged (the device's own time base: stream frames, servo ramps).
    std::function<void()> tick;
    /// After a replug, before any byte of the new pair is read (a power cycle for the device).
    std::function<void()> replugged;
  };

  /// Opens the pair (and the stable link when `link_path` is not empty). `mu` is the fake's
  /// mutex: it guards the fake's state and the pty's open/closed state. Throws SerialError.
  FakeDeviceLoop(std::string link_path, Duration tick, std::mutex& mu);
  /// Stops and joins the thread.
  ~FakeDeviceLoop();
  FakeDeviceLoop(const FakeDeviceLoop&) = delete;
  FakeDeviceLoop& operator=(const FakeDeviceLoop&) = delete;

  /// Starts the thread. Call once, when the fake's state the hooks use is complete.
  void start(Hooks hooks);
  /// Stops and joins the thread (idempotent). A fake calls it before its state goes away.
  void stop();

  /// The path to give the adapter (the link when one was asked for).
  std::string path() const;
  /// Whether the pair is open ("plugged"). The caller holds the fake's mutex.
  bool plugged() const;
  /// Closes the pair (the adapter sees a hang-up) / opens a new one at the same link path; both
  /// return once the loop has done it (at most 2 s).
  void unplug();
  void replug();
  /// Bytes the device sends unasked (garbage, a stray reply), written by the loop at its next
  /// slice if plugged. Locks the fake's mutex.
  void inject(std::span<const std::uint8_t> bytes);
  /// Writes to the adapter; for the hooks only (the loop's thread).
  IoResult write(std::span<const std::uint8_t> bytes, Duration timeout);

 private:
  void run();
  void serve_requests();  // with mu_ held
  void plug(int request);

  std::mutex& mu_;
  Duration tick_;
  std::unique_ptr<PseudoTerminal> pty_;
  Hooks hooks_;
  // Requests from other threads, under mu_.
  std::vector<std::uint8_t> to_inject_;
  int plug_request_ = 0;  // +1 replug, -1 unplug, 0 none
  std::uint64_t plug_done_ = 0, plug_asked_ = 0;
  std::condition_variable plug_cv_;
  struct Thread;
  std::unique_ptr<Thread> thread_;
};

}  // namespace encircle::serial
