// deployment/robots-create.yaml, seed 000's real system: the manifest validates, and each robot
// host (V4L2 camera, create_base, orbit_controller) runs for real against a fake Create on a
// pseudo-terminal, its device paths overridden with --set-style overrides as a site would (the
// camera reads opencv-doc's sample video instead of a V4L2 device). The base is started in Safe
// mode and streams odometry; without poses or a target the controller commands nothing, so the
// wheels never turn; the shutdown stops the wheels and returns the Create to Passive.
#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include "encircle/create_base/fake_create.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/runtime/overrides.hpp"
#include "encircle/test/component_host.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/wait.hpp"

using namespace encircle;
using namespace std::chrono_literals;

namespace {

const std::string kManifest = std::string(ENCIRCLE_SOURCE_DIR) + "/deployment/robots-create.yaml";
const std::string kVideo = "/usr/share/doc/opencv-doc/examples/data/vtest.avi";

}  // namespace

TEST(RobotsCreate, ManifestValidates) {
  const auto d =
      runtime::validate(runtime::load_manifest(kManifest), runtime::component_registry());
  EXPECT_EQ(d.components.at("r1").size(), 3u);
  EXPECT_EQ(d.components.at("base").size(), 4u);
}

class RobotHost : public ::testing::TestWithParam<std::string> {};

TEST_P(RobotHost, RunsAgainstTheFakeCreate) {
  ASSERT_TRUE(std::filesystem::exists(kVideo))
      << "opencv-doc's sample video is missing (scripts/setup)";
  const std::string robot = GetParam();
  create_base::FakeCreateOptions fo;
  fo.model = create_base::oi::Model::kCreate1;
  create_base::FakeCreate fake(fo);

  auto m = runtime::load_manifest(kManifest);
  m.domain = test::unique_domain();
  m.dds_config = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";
  runtime::apply_overrides(
      m, {runtime::parse_set_override(robot + "." + robot + "_base.device=" + fake.path()),
          runtime::parse_set_override(robot + "." + robot + "_camera.source=video"),
          runtime::parse_set_override(robot + "." + robot + "_camera.path=" + kVideo),
          runtime::parse_set_override(robot + "." + robot + "_camera.loop=true")});
  const auto d = runtime::validate(std::move(m), runtime::component_registry());

  dds::Participant obs(test::loopback(d.manifest.domain));
  dds::Reader<ros_msg::Odometry> odom(obs, "rt/" + robot + "/odom",
                                      test::keep_all(dds::Reliability::kBestEffort));
  dds::Reader<ros_msg::CompressedImage> images(obs, "rt/" + robot + "/camera/image/compressed",
                                               test::keep_all(dds::Reliability::kBestEffort));
  runtime::Container host(d, robot, test::test_run_options(3s));
  const auto result = host.run();
  EXPECT_EQ(result.exit_code, 0) << result.reason;

  std::size_t n_odom = 0, n_images = 0;
  for (const auto& s : odom.take()) n_odom += s.data.twist.twist.linear.x == 0.0 ? 1 : 0;
  for (const auto& s : images.take()) n_images += dds::as_span(s.data.data).size() > 0 ? 1 : 0;
  EXPECT_GT(n_odom, 10u) << "odometry at rest from the Create's sensor stream";
  EXPECT_GT(n_images, 10u);
  // The adapter's last bytes (zero Drive Direct, Start = Passive) may still be in the pty when the
  // host returns; the fake reads them on its own thread.
  EXPECT_TRUE(
      test::wait_until([&] { return fake.snapshot().mode == create_base::oi::OiMode::kPassive; },
                       "the fake Create in Passive after shutdown", std::chrono::seconds(2)));
  const auto st = fake.snapshot();
  EXPECT_EQ(st.violations, 0u) << st.last_violation;
  EXPECT_GT(st.frames_sent, 10u);
  EXPECT_EQ(st.wheels.left_mm_s, 0);
  EXPECT_EQ(st.wheels.right_mm_s, 0);
  EXPECT_GE(st.drive_directs, 1u) << "the shutdown's zero Drive Direct";
  EXPECT_EQ(st.mode, create_base::oi::OiMode::kPassive) << "returned to Passive at shutdown";
  EXPECT_NEAR(st.x_m, 0.0, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(RobotsCreate, RobotHost, ::testing::Values("r1", "r2"));
