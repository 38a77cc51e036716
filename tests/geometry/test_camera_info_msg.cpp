// The one CameraInfo <-> CameraModel conversion (dds/camera_info.hpp): exact round trips for every
// distortion model, the conventions of real publishers (R, P or D not filled), and refusals
// naming the field.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/test/errors.hpp"

using namespace encircle;
using encircle::geometry::CameraModel;
using encircle::geometry::DistortionModel;

namespace {

std::string error_of(const ros_msg::CameraInfo& m) {
  return test::error_of<InvalidArgument>(
      [&] { dds::camera_model_from(m, "coslam: camera_info[r1]"); });
}

// What an uncalibrated-looking publisher sends: size and K only (R, P zero, D empty).
void fill_k_only(ros_msg::CameraInfo& m, double fx = 600.0) {
  m.width = 640;
  m.height = 480;
  const double k[9] = {fx, 0, 320, 0, 601, 240, 0, 0, 1};
  for (int i = 0; i < 9; ++i) m.k[i] = k[i];
}

}  // namespace

// Property: model -> CameraInfo -> model gives back exactly the same numbers (camera_name is not
// in the message), for random valid models of each distortion model, with a rotated R and a
// stereo baseline in P.
TEST(CameraInfoConversion, RoundTripIsExact) {
  constexpr int kNumTrials = 300;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const DistortionModel models[] = {DistortionModel::kPlumbBob,
                                    DistortionModel::kRationalPolynomial,
                                    DistortionModel::kEquidistant};
  for (int t = 0; t < kNumTrials; ++t) {
    CameraModel c =
        CameraModel::pinhole(200 + t, 150 + t, 400 + 300 * (u(rng) + 1), 400 + 300 * (u(rng) + 1),
                             100 + 20 * u(rng), 75 + 20 * u(rng));
    c.distortion_model = models[t % 3];
    for (int i = 0; i < geometry::distortion_coefficient_count(c.distortion_model); ++i)
      c.d[static_cast<std::size_t>(i)] = 0.2 * u(rng);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.1 * u(rng), Eigen::Vector3d(u(rng), u(rng), 1).normalized())
            .toRotationMatrix();
    for (int i = 0; i < 9; ++i) c.r[static_cast<std::size_t>(i)] = R(i / 3, i % 3);
    c.p[3] = -c.p[0] * 0.2 * (u(rng) + 1);
    ASSERT_NO_THROW(c.validate()) << t;
    dds::Sample<ros_msg::CameraInfo> m;
    dds::to_camera_info(c, *m);
    EXPECT_EQ(m->binning_x, 1u);
    EXPECT_EQ(dds::view(m->distortion_model), geometry::to_string(c.distortion_model));
    EXPECT_EQ(dds::as_span(m->d).size(), c.distortion().size());
    EXPECT_EQ(dds::camera_model_from(*m), c) << t;
  }
}

// R and P all zero are "not filled": I and [K | 0]; D empty with an empty model: no distortion.
TEST(CameraInfoConversion, UnfilledRPAndDTakeTheirDefaults) {
  dds::Sample<ros_msg::CameraInfo> m;
  fill_k_only(*m);
  const CameraModel c = dds::camera_model_from(*m);
  EXPECT_EQ(c.distortion_model, DistortionModel::kPlumbBob);
  EXPECT_FALSE(c.has_distortion());
  EXPECT_TRUE(c.rectification_matrix().isIdentity());
  EXPECT_EQ(c.p, (std::array<double, 12>{600, 0, 320, 0, 0, 601, 240, 0, 0, 0, 1, 0}));
  // plumb_bob with OpenCV's four coefficients: k3 = 0.
  dds::set_string(m->distortion_model, "plumb_bob");
  const double four[] = {0.1, -0.05, 0.001, 0.002};
  dds::assign_sequence(m->d, std::span<const double>(four));
  const CameraModel c4 = dds::camera_model_from(*m);
  EXPECT_EQ(c4.d, (std::array<double, 8>{0.1, -0.05, 0.001, 0.002, 0, 0, 0, 0}));
}

TEST(CameraInfoConversion, BadInfoIsRefusedNamingTheField) {
  dds::Sample<ros_msg::CameraInfo> m;
  fill_k_only(*m, 0.0);
  // P not filled: [K | 0], so its focal length is 0 too.
  EXPECT_EQ(error_of(*m),
            "coslam: camera_info[r1].k: fx = k[0] = 0: focal length must be > 0\n"
            "coslam: camera_info[r1].p: fx' = p[0] = 0: focal length must be > 0");
  fill_k_only(*m);
  dds::set_string(m->distortion_model, "fisheye");
  EXPECT_EQ(error_of(*m),
            "coslam: camera_info[r1].distortion_model = 'fisheye': must be one of plumb_bob, "
            "rational_polynomial, equidistant");
  dds::set_string(m->distortion_model, "rational_polynomial");
  const double three[] = {0.1, 0.2, 0.3};
  dds::assign_sequence(m->d, std::span<const double>(three));
  EXPECT_EQ(error_of(*m),
            "coslam: camera_info[r1].d: model rational_polynomial needs 8 coefficients, found 3");
  dds::set_string(m->distortion_model, "plumb_bob");
  const double bad[] = {0.1, std::nan(""), 0, 0, 0};
  dds::assign_sequence(m->d, std::span<const double>(bad));
  EXPECT_EQ(error_of(*m), "coslam: camera_info[r1].d[1] = nan: must be finite");
  fill_k_only(*m);
  dds::assign_sequence(m->d, std::span<const double>());
  m->width = 2'000'000;
  EXPECT_EQ(error_of(*m), "coslam: camera_info[r1].width = 2000000: must be <= 1000000");
  fill_k_only(*m);
  m->width = 0;
  EXPECT_NE(error_of(*m).find("coslam: camera_info[r1].width_px = 0: must be > 0"),
            std::string::npos);
}
