#include "encircle/serial/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace encircle::serial {
namespace {

std::string errno_text(int err) {
  return std::strerror(err);
}

bool is_disconnect(int err) {
  return err == EIO || err == ENXIO || err == ENODEV || err == EBADF;
}

int poll_ms(Duration d) {
  if (d.count() <= 0) return 0;
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(d).count();
  return static_cast<int>(ms < 1 ? 1 : (ms > 60000 ? 60000 : ms));
}

using Clock = std::chrono::steady_clock;

}  // namespace

unsigned baud_constant(int baud) {
  switch (baud) {
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    default:
      throw SerialError("unsupported baud rate " + std::to_string(baud) + " (" +
                        std::string(kSupportedBauds).substr(7) + ")");
  }
}

bool is_supported_baud(int baud) {
  try {
    baud_constant(baud);
    return true;
  } catch (const SerialError&) {
    return false;
  }
}

SerialPort::~SerialPort() {
  close();
}

SerialPort::SerialPort(SerialPort&& o) noexcept
    : fd_(o.fd_), baud_(o.baud_), device_(std::move(o.device_)) {
  o.fd_ = -1;
}

SerialPort& SerialPort::operator=(SerialPort&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = o.fd_;
    baud_ = o.baud_;
    device_ = std::move(o.device_);
    o.fd_ = -1;
  }
  return *this;
}

void SerialPort::open(const std::string& device, int baud) {
  close();
  device_ = device;
  baud_ = baud;
  const speed_t speed = baud_constant(baud);
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw SerialError(device + ": open: " + errno_text(errno));
  auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    throw SerialError(device + ": " + what + ": " + errno_text(err));
  };
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) fail("not a serial device (tcgetattr)");
  // Raw 8N1: no canonical mode, echo, signals or byte translation; 8 data bits, no parity, one
  // stop bit; no hardware (CRTSCTS) or software (IXON/IXOFF) flow control; receiver on, modem
  // control lines ignored. Reads are poll-based (VMIN = VTIME = 0 with O_NONBLOCK).
  ::cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8 | CREAD | CLOCAL;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) fail("cfsetspeed");
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) fail("tcsetattr");
  ::tcflush(fd, TCIOFLUSH);
  fd_ = fd;
}

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

IoResult SerialPort::failure(const char* what, int err) {
  IoResult r;
  r.status = is_disconnect(err) ? IoStatus::kDisconnected : IoStatus::kError;
  r.error = device_ + ": " + what + ": " + errno_text(err);
  return r;
}

IoResult SerialPort::read_some(std::span<std::uint8_t> buf, Duration timeout) {
  if (fd_ < 0) return {IoStatus::kDisconnected, 0, device_ + ": not open"};
  if (buf.empty()) return {};
  pollfd p{fd_, POLLIN, 0};
  const int n = ::poll(&p, 1, poll_ms(timeout));
  if (n < 0) {
    if (errno == EINTR) return {IoStatus::kTimeout, 0, {}};
    return failure("poll", errno);
  }
  if (n == 0) return {IoStatus::kTimeout, 0, {}};
  if ((p.revents & POLLNVAL) != 0) return failure("poll", EBADF);
  // POLLHUP with data still queued: read the data first, the hang-up shows on the next call.
  const ssize_t got = ::read(fd_, buf.data(), buf.size());
  if (got > 0) return {IoStatus::kOk, static_cast<std::size_t>(got), {}};
  if (got == 0) return {IoStatus::kDisconnected, 0, device_ + ": read: end of file (device gone)"};
  if (errno == EAGAIN || errno == EINTR) {
    if ((p.revents & (POLLHUP | POLLERR)) != 0)
      return {IoStatus::kDisconnected, 0, device_ + ": hang-up"};
    return {IoStatus::kTimeout, 0, {}};
  }
  return failure("read", errno);
}

IoResult SerialPort::write_all(std::span<const std::uint8_t> bytes, Duration timeout) {
  if (fd_ < 0) return {IoStatus::kDisconnected, 0, device_ + ": not open"};
  const auto deadline = Clock::now() + timeout;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      IoResult r = failure("write", errno);
      r.bytes = done;
      return r;
    }
    const auto left = deadline - Clock::now();
    if (left <= Duration::zero()) return {IoStatus::kTimeout, done, device_ + ": write timed out"};
    pollfd p{fd_, POLLOUT, 0};
    const int k = ::poll(&p, 1, poll_ms(left));
    if (k < 0 && errno != EINTR) {
      IoResult r = failure("poll", errno);
      r.bytes = done;
      return r;
    }
    if (k > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0 && (p.revents & POLLOUT) == 0) {
      return {IoStatus::kDisconnected, done, device_ + ": hang-up"};
    }
  }
  return {IoStatus::kOk, done, {}};
}

void SerialPort::discard_input() {
  if (fd_ >= 0) ::tcflush(fd_, TCIFLUSH);
}

}  // namespace encircle::serial
