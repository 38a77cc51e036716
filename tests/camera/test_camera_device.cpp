// The device path of the camera core (grab thread, newest-frame hand-over, drop and gap
// counting, decimation, unplug and recovery) over a scripted fake device: the test hands the
// fake its frames and capture times one by one and waits until the grab thread has processed
// them (it is blocked in the next grab), so every count below is exact. Real V4L2 hardware is
// not available in CI; the missing-device errors are in test_camera.cpp.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "camera_test_utils.hpp"
#include "encircle/camera/camera.hpp"

using namespace encircle;
using namespace encircle::camera;
using namespace std::chrono_literals;

namespace {

constexpr std::int64_t kP30 = 33'333'333;  // ns, seconds_to_duration(1/30)

struct Script {
  std::mutex mu;
  std::condition_variable cv;
  // (frame index, capture time); index -1 = undecodable, -2 = retrieve() throws, -3 = grab() throws
  std::deque<std::pair<int, Time>> frames;
  bool plugged = true;
  bool released = false;
  int grab_calls = 0;
  int opens = 0;
  Time now{0};  // what the fake clock says (the capture time of the last grabbed frame)
  double native_fps = 30;

  void push(int index, Time t) {
    std::lock_guard lk(mu);
    frames.emplace_back(index, t);
    cv.notify_all();
  }
  void set_plugged(bool p, Time t) {
    std::lock_guard lk(mu);
    plugged = p;
    now = t;
    cv.notify_all();
  }
  void release() {
    std::lock_guard lk(mu);
    released = true;
    cv.notify_all();
  }
  // Waits (bounded) until the grab thread has entered grab() n times.
  bool wait_grab_calls(int n) {
    std::unique_lock lk(mu);
    return cv.wait_for(lk, 10s, [&] { return grab_calls >= n; });
  }
};

class FakeDevice final : public FrameSource {
 public:
  explicit FakeDevice(std::shared_ptr<Script> s) : s_(std::move(s)) {}
  void open() override {
    std::lock_guard lk(s_->mu);
    ++s_->opens;
    if (!s_->plugged) throw SourceError("fake device does not exist");
    open_ = true;
  }
  void close() override { open_ = false; }
  bool is_open() const override { return open_; }
  GrabResult grab() override {
    std::unique_lock lk(s_->mu);
    ++s_->grab_calls;
    s_->cv.notify_all();
    s_->cv.wait(lk, [&] { return !s_->frames.empty() || !s_->plugged || s_->released; });
    if (s_->released) return {GrabStatus::kFailed, "released", true};
    if (!s_->plugged)
      return {GrabStatus::kFailed, "fake device: grab failed, the device is gone", true};
    current_ = s_->frames.front().first;
    s_->now = s_->frames.front().second;
    s_->frames.pop_front();
    if (current_ == -3) throw std::runtime_error("driver fault in grab");
    return {};
  }
  GrabResult retrieve(cv::Mat& image) override {
    if (current_ == -2) throw cv::Exception(-215, "fake assertion", "retrieve", "fake.cpp", 1);
    if (current_ < 0)
      return {GrabStatus::kFailed, "fake device: cannot decode the grabbed frame", false};
    image = test::frame_image(current_);
    return {};
  }
  bool rewind() override { return false; }
  double native_fps() const override { return s_->native_fps; }
  cv::Size frame_size() const override { return {64, 48}; }
  std::string describe() const override { return "fake device"; }

 private:
  std::shared_ptr<Script> s_;
  int current_ = 0;
  bool open_ = false;
};

// Owns the script and the camera; releases a blocked grab before the camera joins its thread.
struct Rig {
  std::shared_ptr<Script> script = std::make_shared<Script>();
  std::unique_ptr<Camera> cam;
  explicit Rig(CameraOptions o, double native_fps = 30) {
    script->native_fps = native_fps;
    o.source.kind = SourceKind::kDevice;
    auto s = script;
    cam = std::make_unique<Camera>(o, std::make_unique<FakeDevice>(script), [s] {
      std::lock_guard lk(s->mu);
      return s->now;
    });
  }
  ~Rig() {
    script->release();
    cam.reset();
  }
  // Hands over frame `index` captured at t and waits until the thread has processed it.
  void feed(int index, Time t) {
    int calls = 0;
    {
      std::lock_guard lk(script->mu);
      calls = script->grab_calls;
    }
    script->push(index, t);
    ASSERT_TRUE(script->wait_grab_calls(calls + 1)) << "grab thread stuck";
  }
};

CameraOptions device_options(double fps = 30) {
  CameraOptions o;
  o.source.kind = SourceKind::kDevice;
  o.source.fps = fps;
  o.reconnect_period_s = 0.001;
  return o;
}

bool has_event(const std::vector<CameraEvent>& ev, const std::string& text) {
  for (const auto& e : ev) {
    if (e.message.find(text) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

// Three frames grabbed before one poll: the newest is delivered, the two it replaced are
// dropped_late. Stamps are the clock at the grab plus clock_offset_s (+0.5 s).
TEST(CameraDeviceThread, NewestFrameWinsAndReplacedFramesAreDropped) {
  auto o = device_options();
  o.clock_offset_s = 0.5;
  Rig rig(o);
  rig.cam->open();
  ASSERT_TRUE(rig.script->wait_grab_calls(1));
  rig.feed(0, Time{0});
  rig.feed(1, Time{kP30});
  rig.feed(2, Time{2 * kP30});
  auto r = rig.cam->poll(Time{0});
  ASSERT_TRUE(r.frame);
  EXPECT_EQ(test::identify(r.frame->image), 2);
  EXPECT_EQ(r.frame->stamp, Time{2 * kP30} + 500ms);
  EXPECT_EQ(r.frame->source_index, 2u);
  EXPECT_EQ(r.frame->sequence, 0u);
  EXPECT_FALSE(rig.cam->poll(Time{0}).frame);  // nothing new
  const auto s = rig.cam->stats();
  EXPECT_EQ(s.frames, 1u);
  EXPECT_EQ(s.dropped_late, 2u);
  EXPECT_EQ(s.dropped_gap, 0u);
}

// Grabs 200 ms apart at 30 Hz: 200 / 33.3 = 6 periods, so 5 frames never came (dropped_gap).
TEST(CameraDeviceThread, GapBetweenGrabsCountsMissingFrames) {
  Rig rig(device_options());
  rig.cam->open();
  ASSERT_TRUE(rig.script->wait_grab_calls(1));
  rig.feed(0, Time{0});
  ASSERT_TRUE(rig.cam->poll(Time{0}).frame);
  rig.feed(1, Time{200'000'000});
  ASSERT_TRUE(rig.cam->poll(Time{0}).frame);
  EXPECT_EQ(rig.cam->stats().dropped_gap, 5u);
  EXPECT_EQ(rig.cam->stats().dropped(), 5u);
}

// A device at 60 Hz with 30 Hz requested: frames k·16.67 ms fall in 33.3 ms slots 0 0 1 1 2 2;
// the first of each slot is delivered (k = 0, 2, 4), the others are decimated (not drops).
TEST(CameraDeviceThread, FasterDeviceIsDecimatedToTheRequestedRate) {
  Rig rig(device_options(30), 60);
  rig.cam->open();
  ASSERT_TRUE(rig.script->wait_grab_calls(1));
  std::vector<int> delivered;
  for (int k = 0; k < 6; ++k) {
    rig.feed(k, Time{k * 16'666'667LL});
    const auto r = rig.cam->poll(Time{0});
    if (r.frame) delivered.push_back(test::identify(r.frame->image));
  }
  EXPECT_EQ(delivered, (std::vector<int>{0, 2, 4}));
  const auto s = rig.cam->stats();
  EXPECT_EQ(s.decimated, 3u);
  EXPECT_EQ(s.dropped(), 0u);
}

// Unplugged at 300 ms: the failing grab is counted, the camera is lost and the thread retries
// every millisecond (each failure counted). Plugged back at 1000 ms: recovered, with
// (1000 − 300) / 33.3 = 21 frame periods counted as dropped_while_lost; frames flow again.
TEST(CameraDeviceThread, UnpluggedDeviceIsRetriedAndRecovers) {
  Rig rig(device_options());
  rig.cam->open();
  ASSERT_TRUE(rig.script->wait_grab_calls(1));
  rig.feed(0, Time{0});
  ASSERT_TRUE(rig.cam->poll(Time{0}).frame);

  rig.script->set_plugged(false, Time{300'000'000});
  std::vector<CameraEvent> events;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (rig.cam->stats().open_failures < 3 && std::chrono::steady_clock::now() < deadline) {
    auto r = rig.cam->poll(Time{0});
    EXPECT_FALSE(r.frame);
    events.insert(events.end(), r.events.begin(), r.events.end());
    std::this_thread::sleep_for(1ms);
  }
  auto r = rig.cam->poll(Time{0});
  events.insert(events.end(), r.events.begin(), r.events.end());
  EXPECT_EQ(r.state, CameraState::kLost);
  auto s = rig.cam->stats();
  EXPECT_EQ(s.source_losses, 1u);
  EXPECT_EQ(s.grab_failures, 1u);
  EXPECT_GE(s.open_failures, 3u);
  EXPECT_TRUE(has_event(events, "the device is gone; retrying every"));
  EXPECT_TRUE(has_event(events, "fake device does not exist"));

  const int calls_before = [&] {
    std::lock_guard lk(rig.script->mu);
    return rig.script->grab_calls;
  }();
  rig.script->set_plugged(true, Time{1'000'000'000});
  ASSERT_TRUE(rig.script->wait_grab_calls(calls_before + 1)) << "no grab after the re-open";
  r = rig.cam->poll(Time{0});
  EXPECT_EQ(r.state, CameraState::kStreaming);
  EXPECT_TRUE(has_event(r.events, "recovered fake device"));
  s = rig.cam->stats();
  EXPECT_EQ(s.reopens, 1u);
  EXPECT_EQ(s.dropped_while_lost, 21u);

  rig.feed(3, Time{1'000'000'000 + kP30});
  r = rig.cam->poll(Time{0});
  ASSERT_TRUE(r.frame);
  EXPECT_EQ(test::identify(r.frame->image), 3);
  EXPECT_EQ(rig.cam->stats().dropped_gap, 0u) << "no gap across the outage (counted as while_lost)";
}

// A frame that cannot be decoded is a counted failure; the device stays open.
TEST(CameraDeviceThread, UndecodableFrameIsAFailureNotALoss) {
  Rig rig(device_options());
  rig.cam->open();
  ASSERT_TRUE(rig.script->wait_grab_calls(1));
  rig.feed(-1, Time{0});
  auto r = rig.cam->poll(Time{0});
  EXPECT_FALSE(r.frame);
  EXPECT_EQ(r.state, CameraState::kStreaming);
  EXPECT_TRUE(has_event(r.events, "cannot decode the grabbed frame"));
  rig.feed(1, Time{kP30});
  r = rig.cam->poll(Time{0});
  ASSERT_TRUE(r.frame);
  const auto s = rig.cam->stats();
  EXPECT_EQ(s.grab_failures, 1u);
  EXPECT_EQ(s.source_losses, 0u);
  EXPECT_EQ(s.frames, 1u);
}

// Whatever the source throws on the grab thread (a driver fault, cv::Exception) is caught there:
// the source is closed and reported lost with the reason, and the reconnect loop re-opens it. The
// process does not terminate, and frames flow again after the re-open (issue 14).
TEST(CameraDeviceThread, ExceptionsOnTheGrabThreadBecomeALostSource) {
  for (const int fault : {-3, -2}) {
    SCOPED_TRACE(fault == -3 ? "grab throws" : "retrieve throws");
    Rig rig(device_options());
    rig.cam->open();
    ASSERT_TRUE(rig.script->wait_grab_calls(1));
    rig.feed(0, Time{0});
    ASSERT_TRUE(rig.cam->poll(Time{0}).frame);
    const int opens_before = [&] {
      std::lock_guard lk(rig.script->mu);
      return rig.script->opens;
    }();
    rig.feed(fault, Time{kP30});
    std::vector<CameraEvent> events;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (rig.cam->stats().reopens < 1 && std::chrono::steady_clock::now() < deadline) {
      auto r = rig.cam->poll(Time{0});
      events.insert(events.end(), r.events.begin(), r.events.end());
      std::this_thread::sleep_for(1ms);
    }
    auto r = rig.cam->poll(Time{0});
    events.insert(events.end(), r.events.begin(), r.events.end());
    EXPECT_TRUE(has_event(events, fault == -3 ? "fake device: grab threw: driver fault in grab"
                                              : "fake device: grab threw: "))
        << (events.empty() ? std::string("no events") : events.front().message);
    if (fault == -2) {
      EXPECT_TRUE(has_event(events, "fake assertion"));
    }
    const auto s = rig.cam->stats();
    EXPECT_EQ(s.source_losses, 1u);
    EXPECT_EQ(s.grab_failures, 1u);
    EXPECT_EQ(s.reopens, 1u);
    {
      std::lock_guard lk(rig.script->mu);
      EXPECT_GT(rig.script->opens, opens_before);
    }
    rig.feed(5, Time{10 * kP30});
    r = rig.cam->poll(Time{0});
    ASSERT_TRUE(r.frame);
    EXPECT_EQ(test::identify(r.frame->image), 5);
  }
}
