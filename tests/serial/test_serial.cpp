// The serial layer on a pseudo-terminal: raw bytes both ways, timeouts, errors naming the device,
// unplug (hang-up seen by the reader) and replug at the same link path; the device fakes' loop.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "encircle/serial/fake_device.hpp"
#include "encircle/serial/pty.hpp"
#include "encircle/serial/serial_port.hpp"

namespace encircle::serial {
namespace {

using namespace std::chrono_literals;

std::string link_path(const char* name) {
  return (std::filesystem::temp_directory_path() /
          (std::string("encircle_test_") + name + "_" + std::to_string(::getpid())))
      .string();
}

TEST(SerialPort, OpenErrorNamesTheDevice) {
  SerialPort p;
  try {
    p.open("/dev/encircle-no-such-device", 57600);
    FAIL();
  } catch (const SerialError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/encircle-no-such-device: open"), std::string::npos);
  }
  EXPECT_THROW(p.open("/dev/null", 57600), SerialError);  // not a tty: tcgetattr fails
  EXPECT_THROW(baud_constant(12345), SerialError);
}

TEST(SerialPort, RawBytesBothWaysIncludingControlCharacters) {
  PseudoTerminal pty;
  SerialPort p;
  p.open(pty.path(), 115200);
  // Bytes a cooked tty would translate or swallow: CR, LF, XON/XOFF, ^C, 0x00, 0xFF.
  const std::array<std::uint8_t, 8> out{0x0D, 0x0A, 0x11, 0x13, 0x03, 0x00, 0xFF, 0x80};
  ASSERT_TRUE(p.write_all(out, 100ms).ok());
  std::array<std::uint8_t, 16> got{};
  std::size_t n = 0;
  while (n < out.size()) {
    auto r = pty.read_some(std::span(got).subspan(n), 500ms);
    ASSERT_TRUE(r.ok()) << r.error;
    n += r.bytes;
  }
  EXPECT_TRUE(std::equal(out.begin(), out.end(), got.begin()));
  ASSERT_TRUE(pty.write_all(out, 100ms).ok());
  n = 0;
  while (n < out.size()) {
    auto r = p.read_some(std::span(got).subspan(n), 500ms);
    ASSERT_TRUE(r.ok()) << r.error;
    n += r.bytes;
  }
  EXPECT_TRUE(std::equal(out.begin(), out.end(), got.begin()));
  // Nothing more: a timeout, not an error.
  EXPECT_EQ(p.read_some(got, 20ms).status, IoStatus::kTimeout);
}

TEST(SerialPort, UnplugIsADisconnectAndReplugReopensAtTheSamePath) {
  const std::string link = link_path("replug");
  PseudoTerminal pty(link);
  SerialPort p;
  p.open(link, 57600);
  pty.unplug();
  std::array<std::uint8_t, 8> buf{};
  IoResult r;
  for (int i = 0; i < 20 && r.status != IoStatus::kDisconnected; ++i) r = p.read_some(buf, 50ms);
  EXPECT_EQ(r.status, IoStatus::kDisconnected);
  EXPECT_NE(r.error.find(link), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(link));
  EXPECT_THROW(p.open(link, 57600), SerialError);
  pty.replug();
  ASSERT_NO_THROW(p.open(link, 57600));
  const std::array<std::uint8_t, 2> hello{1, 2};
  ASSERT_TRUE(pty.write_all(hello, 100ms).ok());
  r = p.read_some(buf, 500ms);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.bytes, 2u);
}

// A tiny echo device on the fakes' loop: what the adapter writes comes back on the next tick.
struct EchoDevice {
  std::mutex mu;
  std::vector<std::uint8_t> got, to_echo;
  int ticks = 0, replugs = 0;
  FakeDeviceLoop loop{link_path("loop"), 10ms, mu};
  EchoDevice() {
    loop.start({[this](std::span<const std::uint8_t> b, FakeDeviceLoop::Clock::time_point) {
                  got.insert(got.end(), b.begin(), b.end());
                  to_echo.insert(to_echo.end(), b.begin(), b.end());
                },
                [this] {
                  ++ticks;
                  if (!to_echo.empty()) loop.write(std::exchange(to_echo, {}), 50ms);
                },
                [this] { ++replugs; }});
  }
  template <class F>
  auto locked(F f) {
    std::lock_guard lk(mu);
    return f();
  }
};

std::vector<std::uint8_t> read_for(SerialPort& p, std::size_t n, Duration timeout) {
  std::vector<std::uint8_t> out;
  std::array<std::uint8_t, 64> buf{};
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
    const IoResult r = p.read_some(buf, 20ms);
    if (r.ok()) out.insert(out.end(), buf.begin(), buf.begin() + static_cast<long>(r.bytes));
  }
  return out;
}

TEST(FakeDeviceLoop, BytesReachTheDeviceItsTicksAnswerAndInjectedBytesArrive) {
  EchoDevice d;
  SerialPort p;
  p.open(d.loop.path(), 115200);
  const std::vector<std::uint8_t> hello{0x80, 0x00, 0xFF, 0x0A};
  ASSERT_TRUE(p.write_all(hello, 100ms).ok());
  EXPECT_EQ(read_for(p, 4, 2s), hello) << "echoed on a tick";
  EXPECT_EQ(d.locked([&] { return d.got; }), hello);
  EXPECT_GT(d.locked([&] { return d.ticks; }), 0);
  const std::vector<std::uint8_t> garbage{0x13, 0x37};
  d.loop.inject(garbage);
  EXPECT_EQ(read_for(p, 2, 2s), garbage);
}

TEST(FakeDeviceLoop, UnplugHangsUpTicksStopAndReplugIsAPowerCycleAtTheSamePath) {
  EchoDevice d;
  SerialPort p;
  p.open(d.loop.path(), 57600);
  d.loop.unplug();  // returns once the loop has closed the pair
  EXPECT_FALSE(d.locked([&] { return d.loop.plugged(); }));
  std::array<std::uint8_t, 8> buf{};
  IoResult r;
  for (int i = 0; i < 20 && r.status != IoStatus::kDisconnected; ++i) r = p.read_some(buf, 50ms);
  EXPECT_EQ(r.status, IoStatus::kDisconnected);
  const int ticks = d.locked([&] { return d.ticks; });
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(d.locked([&] { return d.ticks; }), ticks) << "no device time while unplugged";
  d.loop.replug();
  EXPECT_TRUE(d.locked([&] { return d.loop.plugged(); }));
  EXPECT_EQ(d.locked([&] { return d.replugs; }), 1);
  ASSERT_NO_THROW(p.open(d.loop.path(), 57600));
  const std::vector<std::uint8_t> again{7, 8, 9};
  ASSERT_TRUE(p.write_all(again, 100ms).ok());
  EXPECT_EQ(read_for(p, 3, 2s), again);
}

}  // namespace
}  // namespace encircle::serial
