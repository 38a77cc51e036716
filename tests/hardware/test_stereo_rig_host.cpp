// deployment/stereo-rig.yaml, seed 001's real system: the manifest validates, and its robot host
// (mocap, stereo_camera, stereo_target, nbv_planner, goto_controller, create_base, pan_servo)
// runs for real against the device fakes — a fake Create and a fake Maestro on pseudo-terminals,
// a fake NatNet server on 127.0.0.1 — its site parameters overridden as a site would
// (runtime::parse_set_override, the same text as --set). The two cameras are OpenCV's real stereo
// chessboard pairs (opencv-doc) from two folders, rectified with their own calibration made here
// by encircle calibrate's core. The motion capture streams no pose, so nothing moves: no velocity
// or pan command, the wheels stay at zero, and the shutdown sends a zero Drive Direct and returns
// the Create to Passive.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "encircle/calibration/calibration.hpp"
#include "encircle/create_base/fake_create.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/natnet_fake/fake_server.hpp"
#include "encircle/pan_servo/fake_maestro.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/runtime/overrides.hpp"
#include "encircle/test/component_host.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/scratch_dir.hpp"
#include "encircle/test/wait.hpp"

using namespace encircle;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

const std::string kManifest = std::string(ENCIRCLE_SOURCE_DIR) + "/deployment/stereo-rig.yaml";
const std::string kData = "/usr/share/doc/opencv-doc/examples/data/";

// Serves the fake Motive (CONNECT, MODELDEF, KEEPALIVE) without streaming frames: no pose.
class SilentMotive {
 public:
  explicit SilentMotive(natnet_fake::FakeNatNetServer& s)
      : thread_([this, &s] {
          while (!stop_) s.serve(5ms);
        }) {}
  ~SilentMotive() {
    stop_ = true;
    thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

TEST(StereoRig, ManifestValidates) {
  const auto d =
      runtime::validate(runtime::load_manifest(kManifest), runtime::component_registry());
  EXPECT_EQ(d.components.at("r1").size(), 7u);
}

TEST(StereoRig, RobotHostRunsAgainstTheFakesAndNothingMovesWithoutPoses) {
  ASSERT_TRUE(fs::exists(kData + "left01.jpg"))
      << "opencv-doc's stereo samples are missing (scripts/setup)";
  const test::ScratchDir scratch("encircle_stereo_rig");
  const fs::path& dir = scratch.path();
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  std::vector<std::string> left, right;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char l[16], r[16];
    std::snprintf(l, sizeof l, "left%02d.jpg", i);
    std::snprintf(r, sizeof r, "right%02d.jpg", i);
    fs::copy_file(kData + l, dir / "left" / l);
    fs::copy_file(kData + r, dir / "right" / r);
    left.push_back((dir / "left" / l).string());
    right.push_back((dir / "right" / r).string());
  }
  calibration::StereoOptions co;
  co.board = calibration::parse_board("9x6", 0.025);
  const auto cal = calibration::calibrate_stereo(left, right, co);
  calibration::write_stereo(cal, (dir / "cal").string());
  const auto rect = cal.pair.rectified();

  create_base::FakeCreateOptions fo;
  fo.model = create_base::oi::Model::kCreate1;
  create_base::FakeCreate create(fo);
  pan_servo::FakeMaestro maestro(pan_servo::FakeMaestroOptions{});
  natnet_fake::FakeNatNetServer motive({}, {{"r1", 1, -1, {}}, {"rig1", 2, -1, {}}});
  SilentMotive serving(motive);

  auto m = runtime::load_manifest(kManifest);
  m.domain = test::unique_domain();
  m.dds_config = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";
  std::vector<runtime::ParamOverride> site;
  for (const std::string& s : std::vector<std::string>{
           "r1.base.device=" + create.path(), "r1.pan.device=" + maestro.path(),
           "r1.mocap.command_port=" + std::to_string(motive.port()), "r1.rig.left_source=folder",
           "r1.rig.right_source=folder", "r1.rig.left_path=" + (dir / "left").string(),
           "r1.rig.right_path=" + (dir / "right").string(), "r1.rig.fps=10",
           "r1.rig.calibration_dir=" + (dir / "cal").string(),
           "r1.nbv.f_px=" + std::to_string(rect.f_px), "r1.nbv.cx_px=" + std::to_string(rect.cx_px),
           "r1.nbv.cy_px=" + std::to_string(rect.cy_px),
           "r1.nbv.baseline_m=" + std::to_string(rect.baseline_m)}) {
    site.push_back(runtime::parse_set_override(s));
  }
  runtime::apply_overrides(m, site);
  const auto d = runtime::validate(std::move(m), runtime::component_registry());

  dds::Participant obs(test::loopback(d.manifest.domain));
  dds::Reader<ros_msg::CompressedImage> images(obs, "rt/rig1/left/image/compressed",
                                               test::keep_all(dds::Reliability::kBestEffort));
  dds::Reader<ros_msg::Twist> cmd_vel(obs, "rt/r1/cmd_vel", test::keep_all());
  dds::Reader<msg::PanCommand> pan_cmd(obs, "rt/r1/pan/command", test::keep_all());
  dds::Reader<ros_msg::Odometry> odom(obs, "rt/r1/odom",
                                      test::keep_all(dds::Reliability::kBestEffort));
  runtime::Container host(d, "r1", test::test_run_options(3s));
  const auto result = host.run();
  EXPECT_EQ(result.exit_code, 0) << result.reason;

  std::size_t n_images = 0, n_odom = 0;
  for (const auto& s : images.take()) n_images += dds::as_span(s.data.data).size() > 0 ? 1 : 0;
  for (const auto& s : odom.take()) n_odom += s.data.twist.twist.linear.x == 0.0 ? 1 : 0;
  EXPECT_GT(n_images, 10u) << "rectified pairs of the real sample images at 10 Hz for 3 s";
  EXPECT_GT(n_odom, 10u) << "odometry at rest from the Create's sensor stream";
  EXPECT_TRUE(cmd_vel.take().empty()) << "a velocity command without any pose";
  EXPECT_TRUE(pan_cmd.take().empty()) << "a pan command without any pose";

  EXPECT_TRUE(
      test::wait_until([&] { return create.snapshot().mode == create_base::oi::OiMode::kPassive; },
                       "the fake Create in Passive after shutdown", std::chrono::seconds(2)));
  const auto c = create.snapshot();
  EXPECT_EQ(c.violations, 0u) << c.last_violation;
  EXPECT_EQ(c.wheels.left_mm_s, 0);
  EXPECT_EQ(c.wheels.right_mm_s, 0);
  EXPECT_GE(c.drive_directs, 1u) << "the shutdown's zero Drive Direct";
  EXPECT_EQ(c.mode, create_base::oi::OiMode::kPassive) << "returned to Passive at shutdown";
  EXPECT_NEAR(c.x_m, 0.0, 1e-9);
  const auto s = maestro.snapshot();
  EXPECT_EQ(s.violations, 0u) << s.last_violation;
  EXPECT_EQ(s.set_targets, 0u) << "the servo was moved without a command";
  EXPECT_GT(s.queries_answered, 5u) << "the adapter polls the Maestro";
  EXPECT_GE(motive.stats().connects, 1u) << "mocap connected to the (fake) Motive";
  EXPECT_EQ(motive.stats().violations, 0u);
}
