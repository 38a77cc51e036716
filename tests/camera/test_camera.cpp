// The camera core on files and folders with hand-picked poll times (deterministic): the frame
// schedule and its stamps, late polls and dropped frames, loop / stop at the end, start time and
// clock offset, the lost folder and its recovery, frame sizes against the calibration, JPEG
// quality; a V4L2 device that does not exist (error, then counted retries); the pure helpers.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "camera_test_utils.hpp"
#include "encircle/camera/camera.hpp"
#include "encircle/core/check.hpp"

using namespace encircle;
using namespace encircle::camera;
using encircle::camera::test::ScratchDir;
using namespace std::chrono_literals;

namespace {

const Time kT0 = Time::from_seconds(1000.0);

CameraOptions folder_options(const std::string& path, double fps = 10) {
  CameraOptions o;
  o.source.kind = SourceKind::kImageFolder;
  o.source.path = path;
  o.source.fps = fps;
  return o;
}

Time at_ms(std::int64_t ms) {
  return kT0 + std::chrono::milliseconds(ms);
}

struct Polled {
  bool frame = false;
  int content = -1;  // identified frame index
  Time stamp;
  std::uint64_t source_index = 0;
  CameraState state = CameraState::kClosed;
  std::vector<CameraEvent> events;
};

Polled poll_at(Camera& cam, Time t) {
  auto r = cam.poll(t);
  Polled p;
  p.state = r.state;
  p.events = r.events;
  if (r.frame) {
    p.frame = true;
    p.stamp = r.frame->stamp;
    p.source_index = r.frame->source_index;
    p.content = test::identify(decode_image(r.frame->jpeg));
    EXPECT_EQ(test::identify(r.frame->image), p.content) << "image and JPEG are the same frame";
  }
  return p;
}

bool has_event(const std::vector<CameraEvent>& ev, CameraEvent::Level l, const std::string& text) {
  for (const auto& e : ev) {
    if (e.level == l && e.message.find(text) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

// fps = 10 -> P = 100 ms. The first poll (t0) anchors the schedule: slot k is due at t0 + k·P
// and stamped t0 + k·P; polls between slots return nothing.
TEST(CameraSchedule, FolderFramesAreStampedOnTheirSlots) {
  ScratchDir dir;
  test::write_folder(dir.path(), 5);
  Camera cam(folder_options(dir.str()));
  cam.open();
  EXPECT_EQ(cam.frame_period(), 100ms);
  auto p = poll_at(cam, at_ms(0));
  ASSERT_TRUE(p.frame);
  EXPECT_EQ(p.content, 0);
  EXPECT_EQ(p.stamp, at_ms(0));
  EXPECT_FALSE(poll_at(cam, at_ms(50)).frame);
  EXPECT_FALSE(poll_at(cam, at_ms(99)).frame);
  p = poll_at(cam, at_ms(100));
  ASSERT_TRUE(p.frame);
  EXPECT_EQ(p.content, 1);
  EXPECT_EQ(p.stamp, at_ms(100));
  // A poll 30 ms late still gets slot 2, stamped on its slot (not at the poll).
  p = poll_at(cam, at_ms(230));
  ASSERT_TRUE(p.frame);
  EXPECT_EQ(p.content, 2);
  EXPECT_EQ(p.stamp, at_ms(200));
  EXPECT_EQ(cam.stats().frames, 3u);
  EXPECT_EQ(cam.stats().dropped(), 0u);
}

// Polled at 350 ms after slot 1: slot 2 was never served (dropped_late = 1) and the content
// skips with it, so the folder plays in real time: slot 3 shows frame 3, stamped t0 + 300 ms.
TEST(CameraSchedule, LatePollDropsTheMissedSlots) {
  ScratchDir dir;
  test::write_folder(dir.path(), 8);
  Camera cam(folder_options(dir.str()));
  cam.open();
  ASSERT_TRUE(poll_at(cam, at_ms(0)).frame);
  ASSERT_TRUE(poll_at(cam, at_ms(100)).frame);
  auto p = poll_at(cam, at_ms(350));
  ASSERT_TRUE(p.frame);
  EXPECT_EQ(p.content, 3);
  EXPECT_EQ(p.source_index, 3u);
  EXPECT_EQ(p.stamp, at_ms(300));
  EXPECT_EQ(cam.stats().dropped_late, 1u);
  // Three slots late (4, 5, 6 missed; 7 served).
  p = poll_at(cam, at_ms(720));
  ASSERT_TRUE(p.frame);
  EXPECT_EQ(p.content, 7);
  EXPECT_EQ(cam.stats().dropped_late, 4u);
  EXPECT_EQ(cam.stats().dropped(), 4u);
  EXPECT_EQ(cam.stats().frames, 4u);
}

// 3 images, loop: slots 0..6 show 0 1 2 0 1 2 0; stamps keep increasing; 2 loops.
TEST(CameraSchedule, LoopRestartsTheFolderWithIncreasingStamps) {
  ScratchDir dir;
  test::write_folder(dir.path(), 3);
  Camera cam(folder_options(dir.str()));
  cam.open();
  const int expected[] = {0, 1, 2, 0, 1, 2, 0};
  for (int k = 0; k < 7; ++k) {
    const auto p = poll_at(cam, at_ms(100 * k));
    ASSERT_TRUE(p.frame) << k;
    EXPECT_EQ(p.content, expected[k]) << k;
    EXPECT_EQ(p.stamp, at_ms(100 * k)) << k;
  }
  EXPECT_EQ(cam.stats().loops, 2u);
  EXPECT_EQ(cam.stats().frames, 7u);
}

// Without loop: frames 0 1 2, then the state is kEnded (one "end of" event), nothing more.
TEST(CameraSchedule, StopAtTheEnd) {
  ScratchDir dir;
  test::write_folder(dir.path(), 3);
  auto o = folder_options(dir.str());
  o.loop = false;
  Camera cam(o);
  cam.open();
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(poll_at(cam, at_ms(100 * k)).frame) << k;
  auto p = poll_at(cam, at_ms(300));
  EXPECT_FALSE(p.frame);
  EXPECT_EQ(p.state, CameraState::kEnded);
  EXPECT_TRUE(has_event(p.events, CameraEvent::Level::kInfo, "end of image folder"));
  p = poll_at(cam, at_ms(400));
  EXPECT_FALSE(p.frame);
  EXPECT_EQ(p.state, CameraState::kEnded);
  EXPECT_TRUE(p.events.empty());
  EXPECT_EQ(cam.stats().frames, 3u);
  EXPECT_EQ(cam.stats().dropped(), 0u);
}

// start_time_s = 5000 s: stamps 5000.0, 5000.1, ... whatever the clock (here t0 = 1000 s);
// pacing still follows the clock.
TEST(CameraSchedule, ConfiguredStartTimeSetsTheStamps) {
  ScratchDir dir;
  test::write_folder(dir.path(), 3);
  auto o = folder_options(dir.str());
  o.start_time_s = 5000.0;
  o.clock_offset_s = 7.0;  // applies to clock-derived stamps only
  Camera cam(o);
  cam.open();
  EXPECT_EQ(poll_at(cam, at_ms(0)).stamp, Time::from_seconds(5000.0));
  EXPECT_EQ(poll_at(cam, at_ms(100)).stamp, Time::from_seconds(5000.1));
}

// clock_offset_s = -0.25: every stamp is 250 ms before the clock-derived slot time.
TEST(CameraSchedule, ClockOffsetShiftsClockDerivedStamps) {
  ScratchDir dir;
  test::write_folder(dir.path(), 3);
  auto o = folder_options(dir.str());
  o.clock_offset_s = -0.25;
  Camera cam(o);
  cam.open();
  EXPECT_EQ(poll_at(cam, at_ms(0)).stamp, at_ms(-250));
  EXPECT_EQ(poll_at(cam, at_ms(100)).stamp, at_ms(-150));
}

TEST(CameraSchedule, PollBeforeOpenIsMisuse) {
  ScratchDir dir;
  test::write_folder(dir.path(), 1);
  Camera cam(folder_options(dir.str()));
  EXPECT_THROW(cam.poll(kT0), std::logic_error);
}

// The folder disappears after slot 1 (reconnect period 250 ms):
//   200 ms: the read fails, the folder is gone -> lost (losses 1, grab failures 1), retry at 450;
//   300 ms: before the retry time, no attempt;
//   500 ms: retry fails (open failures 1), next at 750;
//   the folder comes back;
//   800 ms: re-opened (reopens 1); slots 3..7 passed without a source (dropped_while_lost 5);
//           slot 8 shows the folder's first frame again, stamped t0 + 800 ms.
TEST(CameraRecovery, DeletedFolderIsRetriedAndRecovers) {
  ScratchDir dir;
  const auto seq = dir.path() / "seq";
  const auto hidden = dir.path() / "hidden";
  test::write_folder(seq, 5);
  auto o = folder_options(seq.string());
  o.reconnect_period_s = 0.25;
  Camera cam(o);
  cam.open();
  ASSERT_TRUE(poll_at(cam, at_ms(0)).frame);
  ASSERT_TRUE(poll_at(cam, at_ms(100)).frame);
  std::filesystem::rename(seq, hidden);

  auto p = poll_at(cam, at_ms(200));
  EXPECT_FALSE(p.frame);
  EXPECT_EQ(p.state, CameraState::kLost);
  EXPECT_TRUE(
      has_event(p.events, CameraEvent::Level::kError, "the folder is gone; retrying every 0.25"));
  EXPECT_EQ(cam.stats().source_losses, 1u);
  EXPECT_EQ(cam.stats().grab_failures, 1u);

  EXPECT_FALSE(poll_at(cam, at_ms(300)).frame);
  EXPECT_EQ(cam.stats().open_failures, 0u);
  p = poll_at(cam, at_ms(500));
  EXPECT_FALSE(p.frame);
  EXPECT_EQ(p.state, CameraState::kLost);
  EXPECT_TRUE(has_event(p.events, CameraEvent::Level::kDebug, "does not exist"));
  EXPECT_EQ(cam.stats().open_failures, 1u);

  std::filesystem::rename(hidden, seq);
  EXPECT_FALSE(poll_at(cam, at_ms(700)).frame);  // before the retry time (750)
  p = poll_at(cam, at_ms(800));
  ASSERT_TRUE(p.frame);
  EXPECT_EQ(p.state, CameraState::kStreaming);
  EXPECT_TRUE(has_event(p.events, CameraEvent::Level::kInfo, "recovered image folder"));
  EXPECT_EQ(p.content, 0);
  EXPECT_EQ(p.stamp, at_ms(800));
  const auto s = cam.stats();
  EXPECT_EQ(s.reopens, 1u);
  EXPECT_EQ(s.dropped_while_lost, 5u);
  EXPECT_EQ(s.dropped(), 6u);  // 5 slots while lost + the failed read
  EXPECT_EQ(s.frames, 3u);
  ASSERT_TRUE(poll_at(cam, at_ms(900)).frame);
}

// A missing folder at start: with fail_if_unavailable, open() throws naming it; without, the
// camera starts lost and the first poll retries.
TEST(CameraRecovery, MissingSourceAtStart) {
  ScratchDir dir;
  const auto seq = dir.path() / "later";
  auto o = folder_options(seq.string());
  o.reconnect_period_s = 0.1;
  {
    Camera cam(o);
    try {
      cam.open();
      FAIL() << "no error";
    } catch (const SourceError& e) {
      EXPECT_EQ(std::string(e.what()), "image folder '" + seq.string() + "' does not exist");
    }
  }
  o.fail_if_unavailable = false;
  Camera cam(o);
  const auto ev = cam.open();
  EXPECT_TRUE(has_event(ev, CameraEvent::Level::kWarn, "does not exist; retrying every 0.1"));
  EXPECT_EQ(cam.state(), CameraState::kLost);
  EXPECT_FALSE(poll_at(cam, at_ms(0)).frame);  // retried at once, still missing
  EXPECT_EQ(cam.stats().open_failures, 2u);
  test::write_folder(seq, 2);
  EXPECT_FALSE(poll_at(cam, at_ms(50)).frame);
  const auto p = poll_at(cam, at_ms(100));
  ASSERT_TRUE(p.frame);
  EXPECT_EQ(p.stamp, at_ms(100));  // the schedule starts with the first frame
  EXPECT_EQ(cam.stats().reopens, 1u);
  EXPECT_EQ(cam.stats().source_losses, 1u);
}

TEST(CameraSize, SourceSizeMustMatchTheCalibration) {
  ScratchDir dir;
  test::write_folder(dir.path(), 2, {64, 48});
  auto o = folder_options(dir.str());
  o.expected_width_px = 640;
  o.expected_height_px = 480;
  Camera cam(o);
  try {
    cam.open();
    FAIL() << "no error";
  } catch (const CameraError& e) {
    EXPECT_EQ(std::string(e.what()),
              "image folder '" + dir.str() +
                  "' (2 images) delivers 64x48 frames but the calibration is for 640x480");
  }
}

TEST(CameraSize, FrameOfAnotherSizeIsRejected) {
  ScratchDir dir;
  test::write_folder(dir.path(), 1, {64, 48}, "a_");
  test::write_folder(dir.path(), 1, {32, 24}, "b_");  // b_0.png sorts after a_0.png
  auto o = folder_options(dir.str());
  o.expected_width_px = 64;
  o.expected_height_px = 48;
  Camera cam(o);
  cam.open();
  ASSERT_TRUE(poll_at(cam, at_ms(0)).frame);
  const auto p = poll_at(cam, at_ms(100));
  EXPECT_FALSE(p.frame);
  EXPECT_TRUE(has_event(p.events, CameraEvent::Level::kError, "delivers 32x24 frames"));
  EXPECT_EQ(cam.stats().rejected, 1u);
  EXPECT_EQ(cam.stats().dropped(), 1u);
}

// A 5-frame MJPG video at its own rate (12.5 Hz -> P = 80 ms).
TEST(CameraVideo, PlaysAtTheFileRateAndLoops) {
  ScratchDir dir;
  const std::string path = dir.str("clip.avi");
  CameraOptions o;
  o.source.kind = SourceKind::kVideoFile;
  o.source.fps = 0;  // the file's own rate
  if (test::write_video(path, 5, 12.5)) {
    o.source.path = path;
  } else if (!test::sample_video().empty()) {
    GTEST_SKIP() << "this OpenCV cannot write MJPG; the sample video's frames cannot be identified";
  } else {
    GTEST_SKIP() << "no MJPG writer and no opencv-doc sample video";
  }
  Camera cam(o);
  cam.open();
  EXPECT_EQ(cam.frame_period(), 80ms);
  for (int k = 0; k < 7; ++k) {
    const auto p = poll_at(cam, at_ms(80 * k));
    ASSERT_TRUE(p.frame) << k;
    EXPECT_EQ(p.content, k % 5) << k;
    EXPECT_EQ(p.stamp, at_ms(80 * k));
  }
  EXPECT_EQ(cam.stats().loops, 1u);
}

// Debian's sample video (768x576, 10 Hz), when installed: played at 25 Hz with fps override.
TEST(CameraVideo, SampleVideoAtAnOverriddenRate) {
  if (test::sample_video().empty()) GTEST_SKIP() << "opencv-doc's vtest.avi is not installed";
  CameraOptions o;
  o.source.kind = SourceKind::kVideoFile;
  o.source.path = test::sample_video();
  o.source.fps = 25;
  Camera cam(o);
  cam.open();
  EXPECT_EQ(cam.frame_period(), 40ms);
  EXPECT_EQ(cam.frame_size(), cv::Size(768, 576));
  for (int k = 0; k < 5; ++k) {
    const auto r = cam.poll(at_ms(40 * k));
    ASSERT_TRUE(r.frame) << k;
    EXPECT_EQ(r.frame->image.size(), cv::Size(768, 576));
    EXPECT_EQ(r.frame->source_index, static_cast<std::uint64_t>(k));
    EXPECT_EQ(decode_image(r.frame->jpeg).size(), cv::Size(768, 576));
  }
}

// ---------------------------------------------------------------------------------- JPEG
// On a textured 640x480 frame, higher quality -> more bytes and less error (PSNR up).
TEST(Jpeg, SizeAndFidelityGrowWithQuality) {
  const cv::Mat img = test::textured_image();
  std::size_t last_bytes = 0;
  double last_psnr = 0;
  for (int q : {20, 50, 75, 90, 98}) {
    JpegEncoder enc(q);
    const auto bytes = enc.encode(img);
    const cv::Mat back = decode_image(bytes);
    const double psnr = cv::PSNR(img, back);
    EXPECT_GT(bytes.size(), last_bytes) << "quality " << q;
    EXPECT_GT(psnr, last_psnr) << "quality " << q;
    last_bytes = bytes.size();
    last_psnr = psnr;
  }
}

// The sized decode refuses an image whose header declares another size than the calibration's
// before decoding it, and names both sizes; bytes that are no image are InvalidArgument.
TEST(Jpeg, SizedDecodeChecksTheDeclaredSizeFirst) {
  JpegEncoder enc(75);
  const std::vector<std::uint8_t> bytes = enc.encode(test::textured_image());  // 640x480
  EXPECT_EQ(decode_image(bytes, 640, 480).size(), cv::Size(640, 480));
  try {
    (void)decode_image(bytes, 320, 240);
    ADD_FAILURE() << "accepted a 640x480 image as 320x240";
  } catch (const ImageSizeError& e) {
    EXPECT_NE(std::string(e.what()).find("declares 640x480, its camera_info says 320x240"),
              std::string::npos)
        << e.what();
  }
  // A header claiming 65535 x 65535 on a few bytes: refused by the header, nothing decoded.
  const std::vector<std::uint8_t> huge = {0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x0B, 8, 0xFF,
                                          0xFF, 0xFF, 0xFF, 1,    1,    0x11, 0};
  EXPECT_THROW((void)decode_image(huge, 640, 480), ImageSizeError);
  const std::vector<std::uint8_t> junk = {1, 2, 3};
  EXPECT_THROW((void)decode_image(junk, 640, 480), InvalidArgument);
}

TEST(Jpeg, CameraQualityOptionReachesTheEncoder) {
  ScratchDir dir;
  cv::imwrite(dir.str("t.png"), test::textured_image({320, 240}));
  std::size_t low = 0, high = 0;
  for (int q : {30, 95}) {
    auto o = folder_options(dir.str());
    o.jpeg_quality = q;
    Camera cam(o);
    cam.open();
    const auto r = cam.poll(kT0);
    ASSERT_TRUE(r.frame);
    (q == 30 ? low : high) = r.frame->jpeg.size();
  }
  EXPECT_LT(low, high);
}

TEST(Jpeg, BadQualityOrImageIsRejected) {
  EXPECT_THROW(JpegEncoder(0), InvalidArgument);
  EXPECT_THROW(JpegEncoder(101), InvalidArgument);
  JpegEncoder enc(80);
  EXPECT_THROW(enc.encode(cv::Mat()), InvalidArgument);
  EXPECT_THROW(enc.encode(cv::Mat(10, 10, CV_16UC1, cv::Scalar(0))), InvalidArgument);
  EXPECT_THROW(decode_image(std::vector<std::uint8_t>{1, 2, 3}), InvalidArgument);
  EXPECT_NO_THROW(enc.encode(cv::Mat(10, 10, CV_8UC1, cv::Scalar(9))));
}

// ------------------------------------------------------------------------------- device
TEST(CameraDevice, MissingDeviceFailsAtOpen) {
  CameraOptions o;
  o.source.kind = SourceKind::kDevice;
  o.source.device = "/dev/video99";
  Camera cam(o);
  try {
    cam.open();
    FAIL() << "no error";
  } catch (const SourceError& e) {
    EXPECT_STREQ(e.what(),
                 "V4L2 device /dev/video99 does not exist (camera unplugged? see ls /dev/video*)");
  }
  EXPECT_EQ(cam.state(), CameraState::kClosed);
}

// Without fail_if_unavailable the device thread retries every reconnect period; each failed
// attempt is counted and reported (debug), the camera stays lost and poll() returns no frame.
// Waits on the count with a generous bound; asserts counts, never time.
TEST(CameraDevice, MissingDeviceIsRetried) {
  CameraOptions o;
  o.source.kind = SourceKind::kDevice;
  o.source.device = "99";
  o.fail_if_unavailable = false;
  o.reconnect_period_s = 0.01;
  Camera cam(o);
  const auto ev = cam.open();
  EXPECT_TRUE(has_event(ev, CameraEvent::Level::kWarn, "/dev/video99 does not exist"));
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  std::vector<CameraEvent> seen;
  while (cam.stats().open_failures < 4 && std::chrono::steady_clock::now() < deadline) {
    auto r = cam.poll(kT0);
    EXPECT_FALSE(r.frame);
    EXPECT_EQ(r.state, CameraState::kLost);
    seen.insert(seen.end(), r.events.begin(), r.events.end());
    std::this_thread::sleep_for(5ms);
  }
  // The device thread may have made every retry between two polls: collect what it queued since.
  const auto last = cam.poll(kT0);
  seen.insert(seen.end(), last.events.begin(), last.events.end());
  const auto s = cam.stats();
  EXPECT_GE(s.open_failures, 4u);  // the first open + at least 3 retries
  EXPECT_EQ(s.source_losses, 1u);
  EXPECT_EQ(s.reopens, 0u);
  EXPECT_EQ(s.frames, 0u);
  EXPECT_TRUE(has_event(seen, CameraEvent::Level::kDebug, "/dev/video99 does not exist"));
  cam.close();
  EXPECT_EQ(cam.state(), CameraState::kClosed);
}

// ------------------------------------------------------------------------------ helpers
// Buffer at 1000.000 s monotonic, read at 1000.030 s monotonic when the clock says 1.7e9 s:
// the frame was captured 30 ms before the clock reading.
TEST(DriverStamp, MapsMonotonicBufferTimeToTheClock) {
  const Time mono_now = Time::from_seconds(1000.030);
  const Time clock_now = Time::from_seconds(1.7e9);
  const auto s = driver_stamp_to_clock(1000000.0, mono_now, clock_now, 500ms);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(*s, clock_now - 30ms);
  EXPECT_FALSE(driver_stamp_to_clock(1000031.0, mono_now, clock_now, 500ms));  // in the future
  EXPECT_FALSE(driver_stamp_to_clock(999000.0, mono_now, clock_now, 500ms));   // 1.03 s old
  EXPECT_FALSE(driver_stamp_to_clock(0.0, mono_now, clock_now, 500ms));        // none
  EXPECT_FALSE(driver_stamp_to_clock(std::nan(""), mono_now, clock_now, 500ms));
}

// At 30 Hz (P = 33.3 ms): up to 1.5 P (50 ms) nothing is missing; 51 ms rounds to 2 periods
// (1 missing); 100 ms is 3 periods (2 missing); 1 s is 30 periods (29 missing).
TEST(MissingFrames, CountsPeriodsBetweenGrabs) {
  const Duration p = seconds_to_duration(1.0 / 30);
  EXPECT_EQ(missing_frames(33ms, p), 0u);
  EXPECT_EQ(missing_frames(49ms, p), 0u);
  EXPECT_EQ(missing_frames(51ms, p), 1u);
  EXPECT_EQ(missing_frames(100ms, p), 2u);
  EXPECT_EQ(missing_frames(1s, p), 29u);
  EXPECT_EQ(missing_frames(1s, Duration{0}), 0u);  // unknown period
}

TEST(CameraOptions, InvalidOptionsNameTheField) {
  auto o = folder_options("x");
  o.jpeg_quality = 0;
  o.reconnect_period_s = -1;
  try {
    o.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(),
                 "camera.jpeg_quality = 0: must be in [1, 100]\ncamera.reconnect_period_s = -1: "
                 "must be > 0");
  }
  o = folder_options("x");
  o.expected_width_px = 640;
  EXPECT_THROW(o.validate(), InvalidArgument);
  EXPECT_THROW(Camera{o}, InvalidArgument);
}
