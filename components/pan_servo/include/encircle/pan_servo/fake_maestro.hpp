#pragma once
/// @file
/// A fake Pololu Maestro on a pseudo-terminal, for tests and `encircle fake maestro`. It checks
/// every byte it receives against the compact protocol (User's Guide §5.c, §5.e; CRC-7 of §5.d
/// when in CRC mode) the way the device does: a data byte without a command, a command cut short
/// by another command byte, an unknown command byte or a channel the device lacks set the
/// serial_protocol error bit; a wrong CRC sets serial_crc and the command is ignored. Each is
/// also a counted, named protocol violation, and so is a target outside the channel's range
/// (the device clamps it silently; the adapter should never send one) and the Pololu protocol
/// (0xAA: the adapter speaks the compact one). Any error sends the servos home (the configured
/// home mode), as the device does. Positions move toward their targets every 10 ms at the
/// channel's speed and acceleration in Maestro units; a channel that was off jumps to its first
/// target (no position to ramp from). Get Position, Get Moving State and Get Errors are answered
/// (Get Errors clears the register). Error bits and garbage can be injected, the replies muted
/// (a device that does not answer), and unplug()/replug() close the pty and recreate it at the
/// same link path — replug is a power cycle (channels back to their start-up state, no limits).
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "encircle/pan_servo/maestro.hpp"
#include "encircle/pan_servo/pan_core.hpp"

namespace encircle::pan_servo {

struct FakeMaestroOptions {
  int channels = 6;                     ///< 6: the Micro Maestro (seed 001 §12)
  std::string link_path;                ///< stable path (symlink to the pty); empty: the pty itself
  bool crc = false;                     ///< CRC mode: every command must end with its CRC-7 byte
  double min_pulse_us = 500.0;          ///< every channel's minimum (targets below are clamped)
  double max_pulse_us = 2500.0;         ///< every channel's maximum
  HomeMode home_mode = HomeMode::kOff;  ///< "On startup or error" of every channel
  double home_us = 1500.0;              ///< the home pulse with kGoTo

  /// Names the field and the rule.
  void validate() const;
};

/// One channel as the fake sees it. Quarter-µs; 0 = no pulses.
struct FakeServoChannel {
  int target_qus = 0;
  int position_qus = 0;
  int speed = 0;         ///< Maestro units (0.25 µs)/(10 ms), 0 = unlimited
  int acceleration = 0;  ///< Maestro units (0.25 µs)/(10 ms)/(80 ms), 0 = unlimited
};

/// What the fake saw and did (a snapshot).
struct FakeMaestroSnapshot {
  std::vector<FakeServoChannel> channels;
  std::uint16_t errors = 0;  ///< the error register (not read yet)
  std::uint64_t bytes_received = 0;
  std::uint64_t commands = 0;  ///< complete, valid commands executed
  std::uint64_t set_targets = 0;
  std::uint64_t queries_answered = 0;  ///< Get Position / Moving State / Errors replied to
  std::uint64_t violations = 0;
  std::string last_violation;
  std::uint64_t homings = 0;  ///< errors (or Go Home) that sent the servos home
  bool plugged = true;
};

class FakeMaestro {
 public:
  using Clock = std::chrono::steady_clock;
  /// Called on the fake's thread for every Set Target executed (channel, target qus as received,
  /// arrival time of its last byte).
  using TargetListener = std::function<void(int, int, Clock::time_point)>;

  /// Opens the pty and starts the device's thread. Throws serial::SerialError, InvalidArgument.
  explicit FakeMaestro(const FakeMaestroOptions& o);
  ~FakeMaestro();
  FakeMaestro(const FakeMaestro&) = delete;
  FakeMaestro& operator=(const FakeMaestro&) = delete;

  /// The device path to give the adapter.
  std::string path() const;
  FakeMaestroSnapshot snapshot() const;
  /// Every byte received since the last call (for byte-exact tests; the newest 1 MiB at most).
  maestro::Bytes take_received();
  /// Raises error bits as the device would (sets the register, sends the servos home).
  void raise_errors(std::uint16_t bits);
  /// Sends raw bytes to the adapter (garbage injection).
  void inject(const maestro::Bytes& bytes);
  /// While muted the fake parses and executes everything but answers no query.
  void set_muted(bool muted);
  void unplug();
  void replug();
  void set_target_listener(TargetListener l);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace encircle::pan_servo
