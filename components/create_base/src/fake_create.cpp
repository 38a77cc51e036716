#include "encircle/create_base/fake_create.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>

#include "encircle/create_base/odometry.hpp"
#include "encircle/serial/fake_device.hpp"

namespace encircle::create_base {
namespace {

using namespace std::chrono_literals;

/// Data bytes after an opcode (the OI quick-reference tables); -1: variable (Stream, Query List,
/// Song), -2: unknown for this model.
int data_bytes(std::uint8_t op, oi::Model m) {
  switch (op) {
    case 128:
    case 131:
    case 132:
    case 134:
    case 135:
    case 136:
    case 143:
      return 0;
    case 130:
      return m == oi::Model::kCreate1 ? 0 : -2;  // Control (Create 1 legacy)
    case 133:
    case 173:
    case 7:
      return m == oi::Model::kCreate2 ? 0 : -2;  // Power, Stop, Reset
    case 129:
    case 138:
    case 141:
    case 142:
    case 147:
    case 150:
      return 1;
    case 139:
    case 144:
      return 3;
    case 137:
    case 145:
      return 4;
    case 146:
      return m == oi::Model::kCreate2 ? 4 : -2;  // Drive PWM
    case 148:
    case 149:
    case 140:
      return -1;
    default:
      return -2;
  }
}

std::int16_t s16(const std::uint8_t* d) {
  return static_cast<std::int16_t>((d[0] << 8) | d[1]);
}

}  // namespace

struct FakeCreate::Impl {
  FakeCreateOptions o;
  mutable std::mutex mu;
  FakeCreateSnapshot snap;
  oi::Sensors sensors;
  std::vector<std::uint8_t> stream_ids;
  std::vector<std::uint8_t> pending;  // bytes of an incomplete command
  double dist_acc_mm = 0, angle_acc_deg = 0, left_counts = 0, right_counts = 0;
  DriveListener listener;
  // Declared last: destroyed (its thread joined) before the state its hooks use.
  serial::FakeDeviceLoop loop;

  explicit Impl(const FakeCreateOptions& opt)
      : o(opt), loop(opt.link_path, std::chrono::milliseconds(15), mu) {
    sensors.charge_mah = static_cast<std::uint16_t>(o.battery_charge_mah);
    sensors.capacity_mah = static_cast<std::uint16_t>(o.battery_capacity_mah);
    sensors.voltage_mv = 15600;
    sensors.current_ma = -300;
    sensors.temperature_c = 28;
  }

  void violation(const std::string& what) {
    ++snap.violations;
    snap.last_violation = what;
  }

  void stop_motors() { snap.wheels = {}; }

  // One complete command in `c` (opcode first). Called with mu held.
  void execute(const std::vector<std::uint8_t>& c, Clock::time_point arrival) {
    const std::uint8_t op = c[0];
    const bool driving_mode = snap.mode == oi::OiMode::kSafe || snap.mode == oi::OiMode::kFull;
    if (op != 128 && snap.mode == oi::OiMode::kOff) {
      violation("opcode " + std::to_string(op) + " before Start (OI off)");
      return;
    }
    ++snap.commands;
    switch (op) {
      case 128:
        snap.mode = oi::OiMode::kPassive;
        stop_motors();
        break;
      case 130:
      case 131:
        snap.mode = oi::OiMode::kSafe;
        break;
      case 132:
        snap.mode = oi::OiMode::kFull;
        break;
      case 173:
        snap.mode = oi::OiMode::kOff;
        stop_motors();
        snap.streaming = false;
        break;
      case 145: {
        const int r = s16(&c[1]), l = s16(&c[3]);
        ++snap.drive_directs;
        if (std::abs(r) > oi::kMaxWheelSpeedMmS || std::abs(l) > oi::kMaxWheelSpeedMmS) {
          violation("Drive Direct beyond ±500 mm/s (" + std::to_string(r) + ", " +
                    std::to_string(l) + ")");
          break;
        }
        if (!driving_mode) {
          violation("Drive Direct in " + oi::to_string(snap.mode) + " mode (ignored by the robot)");
          break;
        }
        snap.wheels = {r, l};
        sensors.requested_right_mm_s = static_cast<std::int16_t>(r);
        sensors.requested_left_mm_s = static_cast<std::int16_t>(l);
        if (listener) listener(snap.wheels, arrival);
        break;
      }
      case 137:
        if (!driving_mode) violation("Drive in " + oi::to_string(snap.mode) + " mode");
        break;
      case 148: {
        std::vector<std::uint8_t> ids(c.begin() + 2, c.end());
        for (auto id : ids) {
          if (oi::packet_size(id, o.model) == 0 || oi::encode_packet(id, sensors).empty()) {
            violation("Stream of packet " + std::to_string(id) +
                      " (not a single packet this fake streams for the " + oi::to_string(o.model) +
                      ")");
            return;
          }
        }
        stream_ids = ids;
        snap.streaming = !ids.empty();
        break;
      }
      case 150:
        snap.streaming = c[1] != 0 && !stream_ids.empty();
        break;
      case 142:
      case 149: {
        std::vector<std::uint8_t> ids = op == 142
                                            ? std::vector<std::uint8_t>{c[1]}
                                            : std::vector<std::uint8_t>(c.begin() + 2, c.end());
        oi::Bytes reply;
        for (auto id : ids) {
          auto d = oi::encode_packet(id, sensors);
          if (d.empty())
            d.assign(static_cast<std::size_t>(std::max(1, oi::packet_size(id, o.model))), 0);
          reply.insert(reply.end(), d.begin(), d.end());
        }
        loop.write(reply, 50ms);
        break;
      }
      default:
        break;  // valid opcodes the adapter does not use: accepted, no effect here
    }
  }

  void parse(const std::uint8_t* b, std::size_t n, Clock::time_point arrival) {
    for (std::size_t i = 0; i < n; ++i) {
      pending.push_back(b[i]);
      const std::uint8_t op = pending[0];
      const int fixed = data_bytes(op, o.model);
      if (fixed == -2) {
        violation("unknown opcode " + std::to_string(op) + " for the " + oi::to_string(o.model));
        pending.clear();
        continue;
      }
      std::size_t need;
      if (fixed >= 0) {
        need = 1 + static_cast<std::size_t>(fixed);
      } else if (op == 140) {  // Song: [140][n][len][note, duration]*len
        need = pending.size() >= 3 ? 3 + 2u * pending[2] : 3;
      } else {  // Stream / Query List: [op][n][ids...]
        need = pending.size() >= 2 ? 2u + pending[1] : 2;
      }
      if (pending.size() < need) continue;
      execute(pending, arrival);
      pending.clear();
    }
  }

  void integrate(double dt) {
    const double b = oi::spec(o.model).wheel_separation_m;
    const double r = snap.wheels.right_mm_s / 1000.0, l = snap.wheels.left_mm_s / 1000.0;
    const double v = (r + l) / 2, w = (r - l) / b;
    const double dyaw = w * dt, ds = v * dt;
    const double mid = snap.yaw_rad + dyaw / 2;
    snap.x_m += ds * std::cos(mid);
    snap.y_m += ds * std::sin(mid);
    snap.yaw_rad = std::remainder(snap.yaw_rad + dyaw, 2 * M_PI);
    dist_acc_mm += ds * 1000.0;
    angle_acc_deg += dyaw * 180.0 / M_PI;
    left_counts += l * dt * 1000.0 / kCreate2MmPerCount;
    right_counts += r * dt * 1000.0 / kCreate2MmPerCount;
  }

  void safety() {
    // Safe mode (OI spec "Modes"): a wheel drop, or a cliff while moving forward, stops the
    // motors and reverts to Passive.
    if (snap.mode != oi::OiMode::kSafe) return;
    const bool forward = snap.wheels.right_mm_s + snap.wheels.left_mm_s > 0;
    if (sensors.any_wheel_drop() || (sensors.any_cliff() && forward)) {
      stop_motors();
      snap.mode = oi::OiMode::kPassive;
    }
  }

  void send_frame() {
    // Distance/angle since the last frame, as integers; the fractions carry over.
    const double d = std::trunc(dist_acc_mm), a = std::trunc(angle_acc_deg);
    sensors.distance_mm = static_cast<std::int16_t>(d);
    sensors.angle_deg = static_cast<std::int16_t>(a);
    dist_acc_mm -= d;
    angle_acc_deg -= a;
    sensors.left_encoder_counts = static_cast<std::uint16_t>(
        static_cast<long long>(std::floor(std::abs(left_counts))) & 0xFFFF);
    sensors.right_encoder_counts = static_cast<std::uint16_t>(
        static_cast<long long>(std::floor(std::abs(right_counts))) & 0xFFFF);
    sensors.oi_mode = static_cast<std::uint8_t>(snap.mode);
    const oi::Bytes f = oi::encode_stream_frame(stream_ids, sensors, o.model);
    if (loop.write(f, 20ms).ok()) ++snap.frames_sent;
  }

  serial::FakeDeviceLoop::Hooks hooks() {
    return {[this](std::span<const std::uint8_t> b, serial::FakeDeviceLoop::Clock::time_point t) {
              snap.bytes_received += b.size();
              parse(b.data(), b.size(), t);
            },
            [this] {
              integrate(0.015);
              safety();
              if (snap.streaming && snap.mode != oi::OiMode::kOff) send_frame();
            },
            [this] { pending.clear(); }};
  }
};

FakeCreate::FakeCreate(const FakeCreateOptions& o) : impl_(std::make_unique<Impl>(o)) {
  impl_->loop.start(impl_->hooks());
}

FakeCreate::~FakeCreate() {
  impl_->loop.stop();
}

std::string FakeCreate::path() const {
  return impl_->loop.path();
}

FakeCreateSnapshot FakeCreate::snapshot() const {
  std::lock_guard lk(impl_->mu);  // the pty is only opened/closed under this lock
  FakeCreateSnapshot s = impl_->snap;
  s.plugged = impl_->loop.plugged();
  return s;
}

void FakeCreate::set_bumps(bool left, bool right) {
  std::lock_guard lk(impl_->mu);
  impl_->sensors.bump_left = left;
  impl_->sensors.bump_right = right;
}

void FakeCreate::set_wheel_drop(bool dropped) {
  std::lock_guard lk(impl_->mu);
  impl_->sensors.wheel_drop_left = impl_->sensors.wheel_drop_right = dropped;
}

void FakeCreate::set_cliff(bool front_left) {
  std::lock_guard lk(impl_->mu);
  impl_->sensors.cliff_front_left = front_left;
}

void FakeCreate::inject(const oi::Bytes& bytes) {
  impl_->loop.inject(bytes);
}

// A robot whose cable is pulled keeps its OI mode and its last Drive Direct (the adapter's job is
// to send a zero as soon as it is back).
void FakeCreate::unplug() {
  impl_->loop.unplug();
}
void FakeCreate::replug() {
  impl_->loop.replug();
}

void FakeCreate::set_drive_listener(DriveListener l) {
  std::lock_guard lk(impl_->mu);
  impl_->listener = std::move(l);
}

}  // namespace encircle::create_base
