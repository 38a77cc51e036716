#pragma once
/// @file
/// A serial port as the robot adapters use it: raw 8N1, no flow control (hardware or software),
/// a fixed baud, poll-based reads and writes with timeouts. Opening throws SerialError naming the
/// device and the cause; the periodic read/write path returns an IoResult instead (a device that
/// disappears mid-run is a status, not an exception: the adapter reports it and reopens).
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include "encircle/core/time.hpp"

namespace encircle::serial {

/// A serial device could not be opened or configured; what() names the device and the cause.
class SerialError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Outcome of one read or write on an open port.
enum class IoStatus {
  kOk,            ///< bytes moved (possibly fewer than asked for a read)
  kTimeout,       ///< nothing moved within the timeout
  kDisconnected,  ///< the device went away (hang-up, EIO, ENXIO, EOF): close and reopen
  kError,         ///< another error (message in IoResult::error)
};

struct IoResult {
  IoStatus status = IoStatus::kOk;
  std::size_t bytes = 0;
  std::string error;  ///< "<device>: <cause>" when status is not kOk / kTimeout
  bool ok() const { return status == IoStatus::kOk; }
};

/// The termios speed constant for a baud rate; throws SerialError for a rate termios lacks.
unsigned baud_constant(int baud);
/// True for the rates baud_constant() knows; kSupportedBauds lists them for messages.
bool is_supported_baud(int baud);
inline constexpr const char* kSupportedBauds =
    "one of 1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400";

/// Owns one open serial file descriptor (closed in the destructor). Not thread-safe.
class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  SerialPort(SerialPort&& o) noexcept;
  SerialPort& operator=(SerialPort&& o) noexcept;

  /// Opens `device` (a tty or pty path, symlinks followed) raw 8N1 at `baud`, no flow control,
  /// non-blocking, input and output queues flushed. Closes a port already open first. Throws
  /// SerialError ("/dev/ttyUSB0: open: No such file or directory").
  void open(const std::string& device, int baud);
  void close();
  bool is_open() const { return fd_ >= 0; }
  /// The path given to open() (kept after close(), for messages and reopening).
  const std::string& device() const { return device_; }
  int baud() const { return baud_; }
  int fd() const { return fd_; }

  /// Reads what is available into buf, waiting up to `timeout` for the first byte (0: do not wait).
  IoResult read_some(std::span<std::uint8_t> buf, Duration timeout);
  /// Writes every byte, waiting up to `timeout` in all for the device to take them.
  IoResult write_all(std::span<const std::uint8_t> bytes, Duration timeout);
  /// Discards bytes received but not read yet.
  void discard_input();

 private:
  IoResult failure(const char* what, int err);
  int fd_ = -1;
  int baud_ = 0;
  std::string device_;
};

}  // namespace encircle::serial
