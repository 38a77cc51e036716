#pragma once
/// @file
/// The pan_servo core (seed 001 §12: the stereo rig's pan gearbox on a Pololu Micro Maestro):
/// angle ↔ pulse calibration, command checks, the Get Position / Get Errors poll, and the state
/// the component publishes. No I/O, no DDS.
#include <cstdint>
#include <optional>
#include <string>

#include "encircle/core/time.hpp"
#include "encircle/pan_servo/maestro.hpp"

namespace encircle::pan_servo {

/// What the Maestro does with the channel on an error (and at start-up), as set in the Maestro
/// Control Center's "On startup or error" column (User's Guide §4.b): the adapter must be told the
/// same, so that PanState says where the servo went.
enum class HomeMode {
  kOff,     ///< pulses stop (the factory default): the servo goes limp where it is
  kIgnore,  ///< the target is left alone: the servo keeps going where it was told
  kGoTo,    ///< the target becomes the home position (home_deg)
};
/// "off" | "ignore" | "goto"; throws InvalidArgument naming the field for anything else.
HomeMode home_mode_from_string(const std::string& s);
std::string to_string(HomeMode m);

/// Angle ↔ pulse of one servo channel. A 360° gearbox servo maps its travel linearly:
/// pulse_us = center_us + us_per_deg · angle_deg (a negative us_per_deg reverses the direction).
struct PanOptions {
  int channel = 0;                   ///< Maestro channel (0-5 on the Micro Maestro)
  double center_us = 1500.0;         ///< µs, pulse at angle 0 (straight ahead)
  double us_per_deg = 2000.0 / 360;  ///< µs per degree (500-2500 µs over 360° for a 360° gearbox)
  double min_angle_deg = -180.0;     ///< deg, commands below are refused
  double max_angle_deg = 180.0;      ///< deg, commands above are refused
  double min_pulse_us = 500.0;       ///< µs, the channel's minimum in the Maestro settings
  double max_pulse_us = 2500.0;      ///< µs, the channel's maximum in the Maestro settings
  double speed_deg_s = 90.0;         ///< deg/s, default speed limit (0: unlimited)
  double acceleration_deg_s2 = 0.0;     ///< deg/s², acceleration limit (0: unlimited)
  HomeMode home_mode = HomeMode::kOff;  ///< the channel's "On startup or error" setting
  double home_deg = 0.0;                ///< deg, the home position (with home_mode kGoTo)
  bool crc = false;                   ///< the Maestro is in CRC mode: append CRC-7 to every command
  double moving_tolerance_deg = 0.5;  ///< deg, |position − target| above this counts as moving
  int silent_polls = 3;  ///< unanswered polls in a row after which the Maestro is "not answering"
  double reply_timeout_s = 0.1;  ///< s, a reply not complete this long after its request is lost

  void validate() const;
  /// Pulse in quarter-µs for an angle (rounded); no limit check.
  int qus_for_deg(double angle_deg) const;
  double deg_for_qus(int qus) const;
  /// Maestro speed units for deg/s (≥ 1 when positive; 0 = unlimited).
  int speed_units(double deg_s) const;
  int accel_units(double deg_s2) const;
};

/// Why a command was refused.
enum class Refusal { kNone, kNonFinite, kBeyondLimits, kNotConnected };

struct PanCounters {
  std::uint64_t commands = 0;
  std::uint64_t commands_nonfinite = 0;
  std::uint64_t commands_beyond_limits = 0;
  std::uint64_t commands_not_connected = 0;  ///< arrived with no device: dropped, never replayed
  std::uint64_t unlimited_first_moves = 0;  ///< executed while the channel was off (see on_command)
  std::uint64_t polls = 0;
  std::uint64_t reply_timeouts = 0;    ///< a reply did not (fully) arrive within reply_timeout_s
  std::uint64_t reply_garbage = 0;     ///< more bytes than asked for, or an impossible value
  std::uint64_t unexpected_bytes = 0;  ///< bytes arriving when no reply was due
  std::uint64_t device_errors = 0;     ///< polls whose Get Errors reply had a bit set
  std::uint64_t homed_by_error = 0;    ///< times the Maestro sent the servo home (or off)
  std::uint64_t errors_before_connect = 0;  ///< error bits found pending at connection
};

/// The pan core: no I/O, no DDS. The component writes what it returns and hands it every byte
/// read, once per poll period, before asking for the next poll:
///   on_connected → [on_reply(bytes read) → poll_request()]* ; commands at any time.
/// Its rules: a command is executed at once or never (refused while disconnected, not replayed
/// after reconnection: nothing moves until a fresh command); beyond-limit or non-finite angles
/// are refused; an error bit in a poll reply means the Maestro sent the servo home (home_mode),
/// reported until the next command.
class PanCore {
 public:
  explicit PanCore(const PanOptions& o);

  /// The device was opened: Set Speed and Set Acceleration of the channel, then Get Errors, whose
  /// reply (errors pending from before — a USB re-enumeration sets serial_signal) is read by the
  /// next on_reply and counted apart, not taken as a new error.
  maestro::Bytes on_connected(Time now);
  void on_disconnected(const std::string& why);
  /// A PanCommand: angle (rad, CCW positive) and speed limit (rad/s, 0 = default). Returns the
  /// bytes to send, or empty with `refusal` set.
  maestro::Bytes on_command(double angle_rad, double max_speed_rad_s, Refusal& refusal);
  /// The poll: Get Position of the channel then Get Errors; 4 reply bytes expected. Only when
  /// no reply is due (!awaiting_reply()).
  maestro::Bytes poll_request(Time now);
  static constexpr std::size_t kPollReplyBytes = 4;
  /// Bytes read at `now` (possibly none). They complete the reply due: fewer than due keep it
  /// waiting until reply_timeout_s after its request, then it is a timeout; more is garbage.
  /// With no reply due they are unexpected bytes.
  void on_reply(std::span<const std::uint8_t> bytes, Time now);
  /// A request's reply is still due (the next poll waits for it).
  bool awaiting_reply() const { return pending_ != Pending::kNone; }
  /// Deactivation: `release` false stops the servo where it is and holds it there (Set Target =
  /// the last polled position: the Maestro stops ramping), true stops the pulses (Set Target 0:
  /// the servo goes limp). Empty when disconnected or nothing to stop.
  maestro::Bytes stop_request(bool release);

  bool connected() const { return connected_; }
  /// Connected and the last `silent_polls` polls were not all unanswered.
  bool answering() const { return connected_ && silent_polls_ < o_.silent_polls; }
  bool has_position() const { return position_qus_.has_value(); }
  /// Last polled position; NaN when unknown or the channel is off (0).
  double angle_rad() const;
  /// The target in force; NaN when none or pulses off.
  double target_rad() const;
  bool moving() const;
  std::uint16_t last_errors() const { return last_errors_; }
  /// Every error bit seen since connection, OR-ed ("serial_protocol, ..." via
  /// maestro::error_names).
  std::uint16_t errors_seen() const { return errors_seen_; }
  /// The last poll's problem (empty when the last reply was clean).
  const std::string& error() const { return error_; }
  /// What keeps the pan from doing its job, empty when nothing: not connected (why), not
  /// answering, or sent home by an error and waiting for a fresh command.
  std::string problem() const;
  const PanCounters& counters() const { return counters_; }
  const PanOptions& options() const { return o_; }

 private:
  enum class Pending { kNone, kConnectErrors, kPoll };
  maestro::Bytes frame(maestro::Bytes b) const {
    return o_.crc ? maestro::with_crc(std::move(b)) : b;
  }
  void on_poll_reply(std::span<const std::uint8_t> r);
  PanOptions o_;
  bool connected_ = false;
  Pending pending_ = Pending::kNone;
  maestro::Bytes reply_;  // bytes of the reply due, so far
  Time requested_at_{0};
  std::optional<int> position_qus_;
  std::optional<int> target_qus_;  // 0: pulses off
  int speed_units_in_force_ = -1;
  int silent_polls_ = 0;
  std::uint16_t last_errors_ = 0;
  std::uint16_t errors_seen_ = 0;
  std::string homed_;  // why the servo is home (or off) and not where it was told; empty if not
  std::string error_ = "not connected";
  PanCounters counters_;
};

}  // namespace encircle::pan_servo
