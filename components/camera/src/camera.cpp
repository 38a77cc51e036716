#include "encircle/camera/camera.hpp"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "encircle/core/check.hpp"

namespace encircle::camera {
namespace {

using Level = CameraEvent::Level;

Time wall_clock() {
  return Time{std::chrono::duration_cast<std::chrono::nanoseconds>(
                  std::chrono::system_clock::now().time_since_epoch())
                  .count()};
}
Time monotonic_clock() {
  return Time{std::chrono::duration_cast<std::chrono::nanoseconds>(
                  std::chrono::steady_clock::now().time_since_epoch())
                  .count()};
}

Duration period_of(double fps) {
  return fps > 0 ? seconds_to_duration(1.0 / fps) : Duration{0};
}

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

}  // namespace

const char* to_string(CameraState s) {
  switch (s) {
    case CameraState::kClosed:
      return "closed";
    case CameraState::kStreaming:
      return "streaming";
    case CameraState::kLost:
      return "lost";
    case CameraState::kEnded:
      return "ended";
  }
  return "?";
}

void CameraOptions::validate() const {
  source.validate();
  OptionChecker c("camera");
  c.in("jpeg_quality", jpeg_quality, 1, 100);
  c.finite("clock_offset_s", clock_offset_s)
      .finite("start_time_s", start_time_s)
      .ge("start_time_s", start_time_s, 0.0);
  c.finite("reconnect_period_s", reconnect_period_s)
      .gt("reconnect_period_s", reconnect_period_s, 0.0);
  c.finite("max_driver_stamp_age_s", max_driver_stamp_age_s)
      .gt("max_driver_stamp_age_s", max_driver_stamp_age_s, 0.0);
  c.ge("expected_width_px", expected_width_px, 0).ge("expected_height_px", expected_height_px, 0);
  c.require((expected_width_px == 0) == (expected_height_px == 0), "expected_width_px",
            "expected_width_px and expected_height_px are given together");
  c.throw_if_any();
}

std::optional<Time> driver_stamp_to_clock(double buffer_monotonic_ms, Time monotonic_now,
                                          Time clock_now, Duration max_age) {
  if (!std::isfinite(buffer_monotonic_ms) || buffer_monotonic_ms <= 0) return std::nullopt;
  const Time buffer{static_cast<std::int64_t>(std::llround(buffer_monotonic_ms * 1e6))};
  const Duration age = monotonic_now - buffer;
  if (age < Duration{0} || age > max_age) return std::nullopt;
  return clock_now - age;
}

std::uint64_t missing_frames(Duration interval, Duration period) {
  if (period.count() <= 0 || interval.count() * 2 <= period.count() * 3) return 0;
  const auto n = static_cast<std::uint64_t>(
      std::llround(static_cast<double>(interval.count()) / static_cast<double>(period.count())));
  return n > 0 ? n - 1 : 0;
}

struct Camera::Impl {
  CameraOptions o;
  ClockFn clock;
  std::unique_ptr<FrameSource> source;
  JpegEncoder encoder;

  // Shared with the device thread (guarded by mu); only the poll thread touches the rest.
  mutable std::mutex mu;
  CameraStats stats;
  CameraState state = CameraState::kClosed;
  std::vector<CameraEvent> events;
  Duration period{0};  // delivery period
  cv::Size size;
  struct Grabbed {
    cv::Mat image;
    Time stamp;
    std::uint64_t index = 0;
  };
  std::optional<Grabbed> pending;  // device: newest frame not yet polled

  // Device thread.
  std::thread thread;
  std::condition_variable wake;
  bool stop = false;
  Time lost_at{0};
  Duration device_period{0};  // the device's own period (gap detection)

  // Paced sources (files, folders).
  bool anchored = false;
  Time play_start{0};
  Time stamp_origin{0};
  std::int64_t next_slot = 0;
  Time next_retry{INT64_MIN};
  std::uint64_t content_index = 0;  // grabs since the last open/rewind

  // Delivery.
  std::uint64_t sequence = 0;
  bool warned_size = false;
  std::optional<std::int64_t> last_device_slot;
  cv::Mat image;

  Impl(CameraOptions opts, std::unique_ptr<FrameSource> src, ClockFn c)
      : o(std::move(opts)),
        clock(c ? std::move(c) : ClockFn(wall_clock)),
        source(src ? std::move(src) : make_source(o.source)),
        encoder(o.jpeg_quality) {}

  bool is_device() const { return o.source.kind == SourceKind::kDevice; }
  Duration offset() const { return seconds_to_duration(o.clock_offset_s); }
  Duration reconnect() const { return seconds_to_duration(o.reconnect_period_s); }
  void event(Level l, std::string m) { events.push_back({l, std::move(m)}); }

  bool size_ok(cv::Size s) const {
    return o.expected_width_px == 0 || s.width <= 0 ||
           (s.width == o.expected_width_px && s.height == o.expected_height_px);
  }
  std::string size_problem(cv::Size s) const {
    return source->describe() + " delivers " + size_text(s) +
           " frames but the calibration is for " + std::to_string(o.expected_width_px) + "x" +
           std::to_string(o.expected_height_px);
  }

  // After a successful source->open(): rates and size. Throws CameraError on a bad size or an
  // unknown rate. Caller holds mu (or the thread is not running).
  void adopt_open_source() {
    const cv::Size s = source->frame_size();
    if (!size_ok(s)) {
      const std::string msg = size_problem(s);
      source->close();
      throw CameraError(msg);
    }
    size = s;
    const double native = source->native_fps();
    if (is_device()) {
      period = period_of(o.source.fps > 0 ? o.source.fps : native);
      device_period = period_of(native > 0 ? native : o.source.fps);
    } else {
      period = period_of(o.source.fps > 0 ? o.source.fps : native);
      if (period.count() <= 0) {
        const std::string msg = source->describe() + " reports no frame rate: set camera.fps";
        source->close();
        throw CameraError(msg);
      }
    }
    for (const auto& n : source->open_notes()) event(Level::kWarn, n);
  }

  void to_lost(const std::string& why, Time now) {
    source->close();
    state = CameraState::kLost;
    lost_at = now;
    next_retry = now + reconnect();
    ++stats.source_losses;
    event(Level::kError, why + "; retrying every " + std::to_string(o.reconnect_period_s) + " s");
  }

  // ------------------------------------------------------------------------- open / close
  std::vector<CameraEvent> open() {
    close();
    try {
      source->open();
      adopt_open_source();
      state = CameraState::kStreaming;
      event(Level::kInfo,
            "opened " + source->describe() + (size.width > 0 ? " (" + size_text(size) + ")" : ""));
    } catch (const SourceError& e) {
      if (o.fail_if_unavailable) throw;
      ++stats.open_failures;
      ++stats.source_losses;
      state = CameraState::kLost;
      next_retry = Time{INT64_MIN};  // the first poll retries
      lost_at = clock();
      event(Level::kWarn, std::string(e.what()) + "; retrying every " +
                              std::to_string(o.reconnect_period_s) + " s");
    }
    anchored = false;
    content_index = 0;
    if (is_device()) {
      stop = false;
      thread = std::thread([this] { device_loop(); });
    }
    std::vector<CameraEvent> out;
    out.swap(events);
    return out;
  }

  void close() {
    {
      std::lock_guard lk(mu);
      stop = true;
    }
    wake.notify_all();
    if (thread.joinable()) thread.join();
    source->close();
    std::lock_guard lk(mu);
    state = CameraState::kClosed;
    pending.reset();
  }

  // ----------------------------------------------------------------------------- device
  void device_loop() {
    std::unique_lock lk(mu);
    Time last_grab{0};
    bool have_last_grab =
        false;  // (not std::optional: GCC 12 -Wmaybe-uninitialized false positive)
    std::uint64_t grabbed = 0;
    while (!stop) {
      if (state == CameraState::kLost) {
        wake.wait_for(lk, reconnect(), [this] { return stop; });
        if (stop) break;
        lk.unlock();
        std::string error;
        try {
          source->open();
        } catch (const SourceError& e) {
          error = e.what();
        } catch (const std::exception& e) {  // a driver or OpenCV fault, not a missing device
          error = source->describe() + ": opening threw: " + e.what();
        } catch (...) {
          error = source->describe() + ": opening threw a non-standard exception";
        }
        lk.lock();
        if (!error.empty()) {
          ++stats.open_failures;
          event(Level::kDebug, error);
          continue;
        }
        try {
          adopt_open_source();
        } catch (const std::exception& e) {
          ++stats.open_failures;
          event(Level::kError, e.what());
          continue;
        }
        const Time now = clock();
        if (period.count() > 0)
          stats.dropped_while_lost += static_cast<std::uint64_t>((now - lost_at) / period);
        ++stats.reopens;
        state = CameraState::kStreaming;
        have_last_grab = false;
        event(Level::kInfo, "recovered " + source->describe() + " after " +
                                std::to_string(to_seconds(now - lost_at)) + " s");
        continue;
      }
      lk.unlock();
      // This thread is the only caller of the source while streaming: whatever the driver or
      // OpenCV throws here (cv::Exception on a broken frame, bad_alloc) must not escape it and
      // terminate the process. It becomes a lost source with the reason, reported as an event and
      // counted in grab_failures, and the reconnect loop takes over.
      GrabResult g;
      Time t{0}, mono{0};
      double driver_ms = -1.0;
      cv::Mat img;
      GrabResult r;
      try {
        g = source->grab();
        t = clock();
        mono = monotonic_clock();
        if (g.status == GrabStatus::kOk && o.use_driver_timestamp)
          driver_ms = source->driver_timestamp_ms();
        if (g.status == GrabStatus::kOk) r = source->retrieve(img);
      } catch (const std::exception& e) {
        g = GrabResult{GrabStatus::kFailed, source->describe() + ": grab threw: " + e.what(), true};
        t = clock();
      } catch (...) {
        g = GrabResult{GrabStatus::kFailed,
                       source->describe() + ": grab threw a non-standard exception", true};
        t = clock();
      }
      lk.lock();
      if (stop) break;
      if (g.status != GrabStatus::kOk) {
        ++stats.grab_failures;
        to_lost(g.error.empty() ? source->describe() + ": grab failed" : g.error, t);
        continue;
      }
      Time stamp = t + offset();
      if (o.use_driver_timestamp) {
        if (auto d = driver_stamp_to_clock(driver_ms, mono, t,
                                           seconds_to_duration(o.max_driver_stamp_age_s))) {
          stamp = *d + offset();
        }
      }
      if (have_last_grab) stats.dropped_gap += missing_frames(stamp - last_grab, device_period);
      last_grab = stamp;
      have_last_grab = true;
      ++grabbed;
      if (r.status != GrabStatus::kOk) {
        ++stats.grab_failures;
        event(Level::kWarn, r.error);
        continue;
      }
      if (pending) ++stats.dropped_late;
      pending = Grabbed{std::move(img), stamp, grabbed - 1};
    }
  }

  void poll_device(PollResult& res) {
    std::optional<Grabbed> g;
    Duration requested_period{0}, native_period{0};
    {
      std::lock_guard lk(mu);  // the grab thread updates the periods when it re-opens
      g.swap(pending);
      requested_period = period;
      native_period = device_period;
    }
    if (!g) return;
    // Decimation to the requested rate when the device runs faster (slot of P_requested).
    const double native =
        native_period.count() > 0 ? 1e9 / static_cast<double>(native_period.count()) : 0.0;
    if (o.source.fps > 0 && native > 1.05 * o.source.fps && requested_period.count() > 0) {
      const std::int64_t slot = g->stamp.ns / requested_period.count();
      if (last_device_slot && slot <= *last_device_slot) {
        std::lock_guard lk(mu);
        ++stats.decimated;
        return;
      }
      last_device_slot = slot;
    }
    deliver(res, std::move(g->image), g->stamp, g->index);
  }

  // ------------------------------------------------------------------------------ paced
  // Advances the source by one frame, handling its end; false when no frame was grabbed.
  bool advance(Time now) {
    GrabResult g = source->grab();
    if (g.status == GrabStatus::kEnd) {
      if (!o.loop) {
        state = CameraState::kEnded;
        event(Level::kInfo, "end of " + source->describe() + " after " +
                                std::to_string(content_index) + " frames");
        return false;
      }
      if (!source->rewind()) {
        to_lost(source->describe() + ": cannot restart it at its end", now);
        return false;
      }
      ++stats.loops;
      content_index = 0;
      g = source->grab();
      if (g.status == GrabStatus::kEnd) {
        to_lost(source->describe() + " has no frames", now);
        return false;
      }
    }
    if (g.status == GrabStatus::kFailed) {
      ++stats.grab_failures;
      if (g.source_lost)
        to_lost(g.error, now);
      else
        event(Level::kWarn, g.error);
      return false;
    }
    ++content_index;
    return true;
  }

  void poll_paced(Time now, PollResult& res) {
    if (state == CameraState::kLost) {
      if (now < next_retry) return;
      try {
        source->open();
        adopt_open_source();
      } catch (const SourceError& e) {
        ++stats.open_failures;
        next_retry = now + reconnect();
        event(Level::kDebug, e.what());
        return;
      } catch (const CameraError& e) {
        ++stats.open_failures;
        next_retry = now + reconnect();
        event(Level::kError, e.what());
        return;
      }
      content_index = 0;
      state = CameraState::kStreaming;
      if (anchored) {
        const std::int64_t due = (now - play_start) / period;
        if (due > next_slot)
          stats.dropped_while_lost += static_cast<std::uint64_t>(due - next_slot);
        next_slot = std::max(next_slot, due);
        ++stats.reopens;
        event(Level::kInfo, "recovered " + source->describe() + " after " +
                                std::to_string(to_seconds(now - lost_at)) + " s");
      } else if (stats.source_losses > 0) {
        ++stats.reopens;
        event(Level::kInfo, "opened " + source->describe() + " after " +
                                std::to_string(stats.open_failures) + " failed attempts");
      }
    }
    if (state != CameraState::kStreaming) return;
    if (!anchored) {
      anchored = true;
      play_start = now;
      stamp_origin = o.start_time_s > 0 ? Time::from_seconds(o.start_time_s) : now + offset();
      next_slot = 0;
    }
    const std::int64_t due = (now - play_start) / period;
    if (due < next_slot) return;
    for (std::int64_t i = next_slot; i < due; ++i) {
      if (!advance(now)) return;
      ++stats.dropped_late;
    }
    if (!advance(now)) return;
    next_slot = due + 1;
    cv::Mat img;
    const GrabResult r = source->retrieve(img);
    if (r.status != GrabStatus::kOk) {
      ++stats.grab_failures;
      if (r.source_lost)
        to_lost(r.error, now);
      else
        event(Level::kWarn, r.error);
      return;
    }
    deliver(res, std::move(img), stamp_origin + period * due, content_index - 1);
  }

  // --------------------------------------------------------------------------- delivery
  void deliver(PollResult& res, cv::Mat img, Time stamp, std::uint64_t index) {
    if (!size_ok(img.size())) {
      std::lock_guard lk(mu);
      ++stats.rejected;
      if (!warned_size)
        event(Level::kError, size_problem(img.size()) + ": frame rejected (reported once)");
      warned_size = true;
      return;
    }
    image = std::move(img);
    CapturedFrame f;
    f.stamp = stamp;
    f.sequence = sequence++;
    f.source_index = index;
    f.image = image;
    if (o.encode_jpeg) {
      const auto& bytes = encoder.encode(image);
      f.jpeg = std::span<const std::uint8_t>(bytes.data(), bytes.size());
    }
    res.frame = std::move(f);
    std::lock_guard lk(mu);
    ++stats.frames;
  }

  PollResult poll(Time now) {
    PollResult res;
    {
      std::lock_guard lk(mu);
      if (state == CameraState::kClosed) throw std::logic_error("camera: poll() before open()");
    }
    if (is_device()) {
      poll_device(res);
    } else {
      poll_paced(now, res);
    }
    std::lock_guard lk(mu);
    res.state = state;
    res.events.swap(events);
    return res;
  }
};

Camera::Camera(CameraOptions options, ClockFn clock)
    : Camera(std::move(options), nullptr, std::move(clock)) {}

Camera::Camera(CameraOptions options, std::unique_ptr<FrameSource> source, ClockFn clock)
    : options_(std::move(options)) {
  options_.validate();
  impl_ = std::make_unique<Impl>(options_, std::move(source), std::move(clock));
}

Camera::~Camera() {
  impl_->close();
}

std::vector<CameraEvent> Camera::open() {
  return impl_->open();
}

PollResult Camera::poll(Time now) {
  return impl_->poll(now);
}

void Camera::close() {
  impl_->close();
}

CameraState Camera::state() const {
  std::lock_guard lk(impl_->mu);
  return impl_->state;
}

CameraStats Camera::stats() const {
  std::lock_guard lk(impl_->mu);
  return impl_->stats;
}

Duration Camera::frame_period() const {
  std::lock_guard lk(impl_->mu);
  return impl_->period;
}

cv::Size Camera::frame_size() const {
  std::lock_guard lk(impl_->mu);
  return impl_->size;
}

std::string Camera::describe() const {
  return impl_->source->describe();
}

}  // namespace encircle::camera
