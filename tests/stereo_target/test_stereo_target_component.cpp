// The stereo_target component on topics (wall clock). From observations: a hand-worked pair to
// a hand-worked target in world; a pair without a recent pose, bad observations — counted and
// named. From images: a rendered JPEG pair with a ball and a marker to observations and targets
// in world within the detector's accuracy; pairs with stamps beyond tolerance, of different
// sizes and undecodable images counted and skipped.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

#include "encircle/camera/jpeg.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/test/harness.hpp"
#include "encircle/test/rendered_pair.hpp"

void encircle_register_component_stereo_target(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

constexpr double kF = 700.0, kCx = 319.5, kCy = 239.5, kB = 0.2;

// The rig 1 m above the world origin looking along world +x: rig z -> world x, rig x -> world −y,
// rig y -> world −z.
Eigen::Isometry3d rig_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(0, 0, 1);
  return T;
}

/// A StereoTargets sample as plain values.
struct Targets {
  struct One {
    std::string id;
    std::uint8_t kind = 0;
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), p_rig = Eigen::Vector3d::Zero();
    std::array<double, 9> cov{}, qcov{};
    double disparity_px = 0, detection_sigma_px = 0;
  };
  Time stamp;
  std::uint32_t observation_seq = 0;
  std::string rig;
  double rig_z = 0;
  std::vector<One> targets;
  std::vector<std::string> rejected;
};
Targets copy_of(const msg::StereoTargets& m) {
  Targets t;
  t.stamp = dds::from_msg_time(m.header.stamp);
  t.observation_seq = m.observation_seq;
  t.rig = std::string(dds::view(m.rig));
  t.rig_z = m.rig_pose.position.z;
  for (const auto& x : dds::as_span(m.targets)) {
    Targets::One o;
    o.id = std::string(dds::view(x.target_id));
    o.kind = x.kind;
    o.p = dds::to_eigen(x.position);
    o.p_rig = dds::to_eigen(x.position_rig);
    for (int i = 0; i < 9; ++i)
      o.cov[static_cast<std::size_t>(i)] = x.covariance[i],
      o.qcov[static_cast<std::size_t>(i)] = x.quantization_covariance[i];
    o.disparity_px = x.disparity_px;
    o.detection_sigma_px = x.detection_sigma_px;
    t.targets.push_back(o);
  }
  for (const auto* r : dds::as_span(m.rejected)) t.rejected.emplace_back(dds::view(r));
  return t;
}

class StereoTargetOnTopics : public ::testing::Test {
 protected:
  void start(const std::string& params) {
    host_.emplace(reg_, domain_,
                  "- type: stereo_target\n  name: st\n  params: {rig: rig1, " + params + "}\n");
    host_->start();
    ASSERT_TRUE(test::readers_matched(pose_));
    ASSERT_TRUE(test::writers_matched(targets_));
  }

  void send_pose(Time stamp, double cov_diag = 0.0) {
    dds::Sample<ros_msg::PoseWithCovarianceStamped> s;
    dds::fill_header(s->header, stamp, "world");
    s->pose.pose = dds::to_pose(rig_pose());
    for (int i = 0; i < 6; ++i) s->pose.covariance[7 * i] = cov_diag;
    pose_.write(*s);
  }

  /// Takes StereoTargets until one is stamped `stamp` (bounded).
  std::optional<Targets> wait_targets(Time stamp) {
    std::optional<Targets> found;
    EXPECT_TRUE(test::wait_until(
        [&] {
          targets_.wait_for_data(50ms);
          test::drain(targets_, [&](const auto& s) {
            if (!found && dds::from_msg_time(s.data.header.stamp) == stamp) found = copy_of(s.data);
          });
          return found.has_value();
        },
        "the pair's targets"));
    return found;
  }

  runtime::Registry reg_ = test::registry_with({encircle_register_component_stereo_target});
  int domain_ = test::unique_domain();
  dds::Participant p_{test::loopback(domain_)};
  test::StatusMonitor status_{p_, "st"};
  std::optional<test::ComponentHost> host_;
  dds::Writer<ros_msg::PoseWithCovarianceStamped> pose_{p_, "rt/rig1/camera/pose",
                                                        test::profile("state")};
  dds::Reader<msg::StereoTargets> targets_{p_, "rt/stereo/rig1/targets",
                                           test::observer_of("state")};
  dds::Reader<msg::StereoTarget> target_{p_, "rt/stereo/rig1/target", test::observer_of("state")};
};

class FromObservations : public StereoTargetOnTopics {
 protected:
  void send(Time stamp, std::uint32_t seq, const std::vector<std::array<double, 4>>& px) {
    dds::Sample<msg::StereoObservations> s;
    dds::fill_header(s->header, stamp, seq, "rig1/rig");
    dds::set_string(s->rig, "rig1");
    s->f_px = kF;
    s->cx_px = kCx;
    s->cy_px = kCy;
    s->baseline_m = kB;
    s->width = 640;
    s->height = 480;
    s->quantization_sigma_px = std::sqrt(1.0 / 12.0);
    auto* o = dds::resize_sequence(s->observations, static_cast<std::uint32_t>(px.size()));
    for (std::size_t i = 0; i < px.size(); ++i) {
      dds::set_string(o[i].target_id, "t" + std::to_string(i));
      o[i].kind = encircle_msg_STEREO_BALL;
      o[i].left_px = {px[i][0], px[i][1], 0};
      o[i].right_px = {px[i][2], px[i][3], 0};
    }
    obs_.write(*s);
  }
  dds::Writer<msg::StereoObservations> obs_{p_, "rt/stereo/rig1/observations",
                                            test::profile("state")};
};

// q = (0.1, −0.05, 2) in the rig frame projects to (389.5, 222) / (319.5, 222) (x_L − cx = 700 ·
// 0.2/2 = 70, x_R − cx = 0, y − cy = −17.5); in world (2, −0.1, 1.05). With σ_q² = 1/12 only
// (no detection, calibration or pose noise configured), the depth variance — world xx — is
// (1/12)·2·(z²/(b f))² = 1.3605e-4 m², and the quantization-only covariance equals the full one.
TEST_F(FromObservations, HandWorkedPairGivesHandWorkedTargetInWorld) {
  start("source: observations");
  ASSERT_TRUE(test::readers_matched(obs_));
  const Time t = runtime::wall_now();
  send_pose(t);
  ASSERT_TRUE(status_.wait_for_counter("in.pose", 1));
  send(t, 7, {{389.5, 222.0, 319.5, 222.0}, {389.5, 222.0, 389.5, 222.0}});
  const auto got = wait_targets(t);
  ASSERT_TRUE(got);
  const Targets& m = *got;
  EXPECT_EQ(m.observation_seq, 7u);
  EXPECT_EQ(m.rig, "rig1");
  ASSERT_EQ(m.targets.size(), 1u);
  const auto& tg = m.targets[0];
  EXPECT_EQ(tg.id, "t0");
  EXPECT_NEAR((tg.p - Eigen::Vector3d(2.0, -0.1, 1.05)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(tg.p_rig.z(), 2.0, 1e-9);
  EXPECT_NEAR(tg.cov[0], (1.0 / 6.0) * std::pow(4.0 / 140.0, 2), 1e-12);
  for (std::size_t i = 0; i < 9; ++i) EXPECT_NEAR(tg.cov[i], tg.qcov[i], 1e-15);
  EXPECT_DOUBLE_EQ(tg.disparity_px, 70.0);
  EXPECT_EQ(m.rejected, (std::vector<std::string>{"t1: non_positive_disparity"}));
  EXPECT_NEAR(m.rig_z, 1.0, 1e-12);
  // The same target on the per-target topic.
  bool seen = false;
  ASSERT_TRUE(test::wait_until(
      [&] {
        target_.wait_for_data(50ms);
        test::drain(target_, [&](const auto& s) {
          seen = seen || std::string(dds::view(s.data.target_id)) == "t0";
        });
        return seen;
      },
      "the per-target sample"));
  ASSERT_TRUE(status_.wait_until(
      [](const auto& s) { return s.counter("rejected_non_positive_disparity") >= 1; },
      "the rejection counter"));
}

// A pair 0.5 s after the only pose (pose_max_gap_s 0.05): no targets, counted; before any pose:
// pose missing, counted.
TEST_F(FromObservations, PairsWithoutARecentPoseAreCountedAndSkipped) {
  start("source: observations");
  ASSERT_TRUE(test::readers_matched(obs_));
  const Time t = runtime::wall_now();
  send(t, 1, {{389.5, 222.0, 319.5, 222.0}});
  ASSERT_TRUE(status_.wait_for_counter("pairs_pose_missing", 1));
  {
    dds::Sample<ros_msg::PoseWithCovarianceStamped> bad;
    dds::fill_header(bad->header, t, "world");
    bad->pose.pose = dds::to_pose(rig_pose());
    bad->pose.pose.orientation.w = std::numeric_limits<double>::quiet_NaN();
    pose_.write(*bad);
    ASSERT_TRUE(status_.wait_for_counter("poses_invalid", 1));
  }
  send_pose(t);
  ASSERT_TRUE(status_.wait_for_counter("in.pose", 2));
  send(t + 500ms, 2, {{389.5, 222.0, 319.5, 222.0}});
  ASSERT_TRUE(status_.wait_for_counter("pairs_pose_too_old", 1));
  EXPECT_EQ(status_.last().counter("targets"), 0.0);
}

// From images: the rig's pair rendered with a red ball 2.5 m ahead and marker 4 at 2 m; the
// camera_info pair of a rectified rig (right P[3] = −f·b).
class FromImages : public StereoTargetOnTopics {
 protected:
  void send_info(double right_p3 = -kF * kB) {
    for (int side = 0; side < 2; ++side) {
      dds::Sample<ros_msg::CameraInfo> s;
      dds::fill_header(s->header, runtime::wall_now(), side == 0 ? "rig1/left" : "rig1/right");
      s->width = 640;
      s->height = 480;
      dds::set_string(s->distortion_model, "plumb_bob");
      const double p[12] = {kF, 0, kCx, side == 0 ? 0.0 : right_p3, 0, kF, kCy, 0, 0, 0, 1, 0};
      for (int i = 0; i < 12; ++i) s->p[i] = p[i];
      const double k[9] = {kF, 0, kCx, 0, kF, kCy, 0, 0, 1};
      for (int i = 0; i < 9; ++i) s->k[i] = k[i], s->r[i] = (i % 4 == 0) ? 1.0 : 0.0;
      (side == 0 ? left_info_ : right_info_).write(*s);
    }
  }
  void send_image(dds::Writer<ros_msg::CompressedImage>& w, Time stamp,
                  const std::vector<std::uint8_t>& bytes) {
    dds::Sample<ros_msg::CompressedImage> s;
    dds::fill_header(s->header, stamp, "rig1");
    dds::set_string(s->format, "jpeg");
    dds::borrow_sequence(s->data, std::span<const std::uint8_t>(bytes));
    w.write(*s);
  }
  std::vector<std::uint8_t> jpeg(const cv::Mat& m) { return camera::JpegEncoder(95).encode(m); }

  dds::Writer<ros_msg::CompressedImage> left_{p_, "rt/rig1/left/image/compressed",
                                              test::profile("sensor_stream")};
  dds::Writer<ros_msg::CompressedImage> right_{p_, "rt/rig1/right/image/compressed",
                                               test::profile("sensor_stream")};
  dds::Writer<ros_msg::CameraInfo> left_info_{p_, "rt/rig1/left/camera_info",
                                              test::profile("latched")};
  dds::Writer<ros_msg::CameraInfo> right_info_{p_, "rt/rig1/right/camera_info",
                                               test::profile("latched")};
  dds::Reader<msg::StereoObservations> observations_{p_, "rt/stereo/rig1/observations",
                                                     test::observer_of("state")};
};

TEST_F(FromImages, RenderedPairGivesObservationsAndTargetsInWorld) {
  start("marker_ids: [4]");
  ASSERT_TRUE(test::readers_matched(left_));
  ASSERT_TRUE(test::readers_matched(right_));
  send_info();
  test::RenderedPairOptions ro;
  ro.jpeg_quality = 0;  // the test encodes
  const Eigen::Vector3d ball_rig(-0.3, 0.1, 2.5), marker_rig(0.3, -0.1, 2.0);
  const auto pair = test::render_pair(ro, {{ball_rig, 0.02, cv::Vec3b(40, 40, 210)}},
                                      {{4, marker_rig, 0.0, 0.2}});
  const auto l = jpeg(pair.left), r = jpeg(pair.right);
  // sensor_stream may be best effort: send pairs until one is triangulated (bounded).
  std::optional<Targets> got;
  for (int attempt = 0; attempt < 20 && !got; ++attempt) {
    const Time t = runtime::wall_now();
    send_pose(t);
    send_image(left_, t, l);
    send_image(right_, t, r);
    for (int i = 0; i < 10 && !got; ++i) {
      targets_.wait_for_data(50ms);
      test::drain(targets_, [&](const auto& s) {
        if (s.data.targets._length == 2) got = copy_of(s.data);
      });
    }
  }
  (void)status_.wait_for_counter("observations", 1);
  ASSERT_TRUE(got) << status_.last().describe();
  const Eigen::Isometry3d T = rig_pose();
  for (const auto& tg : got->targets) {
    const std::string& id = tg.id;
    const Eigen::Vector3d truth = T * (id == "ball/red" ? ball_rig : marker_rig);
    const Eigen::Vector3d& p = tg.p;
    // Within 3 σ of the full covariance's depth (the detector's accuracy at 2–2.5 m) and 2 cm.
    EXPECT_LT((p - truth).norm(), 0.02) << id;
    EXPECT_GT(tg.detection_sigma_px, 0.0) << id;
    EXPECT_EQ(tg.kind, id == "ball/red" ? encircle_msg_STEREO_BALL : encircle_msg_STEREO_MARKER);
  }
  bool obs_seen = false;
  test::drain(observations_, [&](const auto& s) {
    obs_seen = obs_seen || (s.data.observations._length == 2 && s.data.f_px == kF &&
                            s.data.baseline_m > 0.199 &&
                            s.data.not_detected._length == 2);  // ball/green, ball/blue
  });
  EXPECT_TRUE(obs_seen);
}

TEST_F(FromImages, BadPairsAreCountedAndSkipped) {
  start("stamp_tolerance_s: 0.002");
  ASSERT_TRUE(test::readers_matched(left_));
  ASSERT_TRUE(test::readers_matched(right_));
  test::RenderedPairOptions ro;
  const auto pair = test::render_pair(ro, {});
  const auto l = jpeg(pair.left);
  cv::Mat small;
  cv::resize(pair.right, small, cv::Size(320, 240));
  const auto r_small = jpeg(small);
  const std::vector<std::uint8_t> garbage(100, 0x5a);
  // Before any camera_info: counted.
  const auto pairs = [&](const std::string& counter, const std::vector<std::uint8_t>& right,
                         Duration skew) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const Time t = runtime::wall_now();
      send_image(left_, t, l);
      send_image(right_, t + skew, right);
      if (status_.wait_until([&](const auto& s) { return s.counter(counter) >= 1; }, counter,
                             1500ms))
        return true;
    }
    return false;
  };
  EXPECT_TRUE(pairs("pairs_without_camera_info", l, 0ms));
  send_info(+kF * kB);  // a negative baseline: not a rectified pair
  ASSERT_TRUE(status_.wait_for_counter("camera_info_invalid", 1));
  send_info();
  EXPECT_TRUE(pairs("pairs_stamp_mismatch", l, 10ms));
  EXPECT_TRUE(pairs("pairs_size_mismatch", r_small, 0ms));
  EXPECT_TRUE(pairs("images_undecodable", garbage, 0ms));
  EXPECT_EQ(status_.last().state, encircle_msg_STATE_ACTIVE);
  EXPECT_EQ(status_.last().last_error, "");
}

}  // namespace
