// The one camera model: hand-worked projections and distortion, agreement with OpenCV
// (cv::projectPoints, cv::undistortPoints, cv::fisheye) over many random points for every
// distortion model, round trips, rectification, and validation naming the field.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <string>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/test/errors.hpp"

using namespace encircle;
using namespace encircle::geometry;

namespace {

constexpr int kNumTrials = 1000;
constexpr double kProjectTolPx = 1e-9;    // our forward model vs OpenCV's (same equations)
constexpr double kRoundTripTolPx = 1e-6;  // undistortion is iterative (converged to ~1e-9)

std::string error_of(const CameraModel& c) {
  return test::error_of<InvalidArgument>([&] { c.validate(); });
}

// A realistic lens of each model (coefficients of the size calibrations give).
CameraModel lens(DistortionModel model, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  CameraModel c = CameraModel::pinhole(640, 480, 600 + 50 * u(rng), 600 + 50 * u(rng),
                                       320 + 10 * u(rng), 240 + 10 * u(rng));
  switch (model) {
    case DistortionModel::kPlumbBob: {
      const double d[] = {-0.25 + 0.05 * u(rng), 0.07 * u(rng), 0.002 * u(rng), 0.002 * u(rng),
                          0.01 * u(rng)};
      c.set_distortion(model, d);
      break;
    }
    case DistortionModel::kRationalPolynomial: {
      const double d[] = {-0.25 + 0.05 * u(rng), 0.07 * u(rng), 0.002 * u(rng), 0.002 * u(rng),
                          0.01 * u(rng),         0.05 * u(rng), 0.02 * u(rng),  0.005 * u(rng)};
      c.set_distortion(model, d);
      break;
    }
    case DistortionModel::kEquidistant: {
      const double d[] = {0.1 * u(rng), 0.02 * u(rng), 0.005 * u(rng), 0.001 * u(rng)};
      c.set_distortion(model, d);
      break;
    }
  }
  return c;
}

cv::Mat cv_k(const CameraModel& c) {
  return (cv::Mat_<double>(3, 3) << c.k[0], c.k[1], c.k[2], c.k[3], c.k[4], c.k[5], c.k[6], c.k[7],
          c.k[8]);
}

cv::Mat cv_d(const CameraModel& c) {
  const auto d = c.distortion();
  return cv::Mat(std::vector<double>(d.begin(), d.end()), true);
}

const DistortionModel kModels[] = {DistortionModel::kPlumbBob, DistortionModel::kRationalPolynomial,
                                   DistortionModel::kEquidistant};

}  // namespace

// The default is the robots' camera of seed 000 §IV: 640×480, f = 643 px, c = (319.5, 239.5).
TEST(CameraModel, DefaultIsTheSeedCameraAndValid) {
  const CameraModel c;
  EXPECT_EQ(c.width_px, 640);
  EXPECT_EQ(c.height_px, 480);
  EXPECT_EQ(c.fx_px(), 643.0);
  EXPECT_EQ(c.fy_px(), 643.0);
  EXPECT_EQ(c.cx_px(), 319.5);
  EXPECT_EQ(c.cy_px(), 239.5);
  EXPECT_FALSE(c.has_distortion());
  EXPECT_EQ(c, CameraModel::pinhole(640, 480, 643, 643, 319.5, 239.5));
  EXPECT_NO_THROW(c.validate());
  // 2·atan(320/643) = 0.923559 rad = 52.92°; vertically 2·atan(240/643) = 0.714472 rad.
  EXPECT_NEAR(c.horizontal_fov_rad(), 2.0 * std::atan(320.0 / 643.0), 1e-15);
  EXPECT_NEAR(c.horizontal_fov_rad(), 0.923559, 1e-6);
  EXPECT_NEAR(c.vertical_fov_rad(), 0.714472, 1e-6);
}

// p = (0.1, −0.2, 2): u = 643·0.1/2 + 319.5 = 351.65, v = 643·(−0.2)/2 + 239.5 = 175.2.
TEST(CameraModel, IdealProjectionAndRayByHand) {
  const CameraModel c;
  const Eigen::Vector2d uv = c.project_ideal({0.1, -0.2, 2.0});
  EXPECT_NEAR(uv.x(), 351.65, 1e-12);
  EXPECT_NEAR(uv.y(), 175.2, 1e-12);
  EXPECT_TRUE(c.ray_ideal(uv).isApprox(Eigen::Vector3d(0.05, -0.1, 1.0), 1e-12));
  // Without distortion the lens projection is the same point, and ray() the same ray.
  EXPECT_TRUE(c.project({0.1, -0.2, 2.0}).isApprox(uv, 1e-14));
  EXPECT_TRUE(c.ray(uv)->isApprox(Eigen::Vector3d(0.05, -0.1, 1.0), 1e-12));
  EXPECT_EQ(*c.undistort_px(uv), uv);  // exactly the identity
  EXPECT_EQ(c.distort_px(uv), uv);
}

TEST(CameraModel, ContainsCoversPixelCentresMinusHalfToSizeMinusHalf) {
  const CameraModel c;
  EXPECT_TRUE(c.contains({-0.5, -0.5}));
  EXPECT_TRUE(c.contains({639.5, 479.5}));
  EXPECT_FALSE(c.contains({639.6, 100}));
  EXPECT_FALSE(c.contains({100, -0.6}));
  EXPECT_FALSE(c.contains({5.0, 100}, 10.0));  // inside, but within the margin
  EXPECT_TRUE(c.sees_ideal({0.0, 0.0, 1.0}));
  EXPECT_FALSE(c.sees_ideal({0.0, 0.0, -1.0}));  // behind
}

// plumb_bob with k1 = 0.1 only, x = (0.5, 0): r² = 0.25, radial = 1.025, x_d = 0.5125.
// With p1 = 0.01 only, x = (0.2, 0.1): x_d = 0.2 + p1·2xy = 0.2004, y_d = 0.1 + p1·(r² + 2y²)
// = 0.1 + 0.01·0.07 = 0.1007.
TEST(CameraModel, PlumbBobByHand) {
  CameraModel c;
  const double radial[] = {0.1, 0, 0, 0, 0};
  c.set_distortion(DistortionModel::kPlumbBob, radial);
  EXPECT_TRUE(c.distort_normalized({0.5, 0.0}).isApprox(Eigen::Vector2d(0.5125, 0.0), 1e-15));
  // Through K: u = 643·0.5125 + 319.5 = 649.0375.
  EXPECT_NEAR(c.project({0.5, 0.0, 1.0}).x(), 649.0375, 1e-9);
  const double tangential[] = {0, 0, 0.01, 0, 0};
  c.set_distortion(DistortionModel::kPlumbBob, tangential);
  EXPECT_TRUE(c.distort_normalized({0.2, 0.1}).isApprox(Eigen::Vector2d(0.2004, 0.1007), 1e-15));
}

// rational_polynomial with k4 = 0.1 only (the denominator), x = (0.5, 0): x_d = 0.5 / 1.025.
// equidistant with k = 0, x = (1, 0): θ = atan(1) = π/4, x_d = θ / r = π/4.
TEST(CameraModel, RationalAndEquidistantByHand) {
  CameraModel c;
  const double rational[] = {0, 0, 0, 0, 0, 0.1, 0, 0};
  c.set_distortion(DistortionModel::kRationalPolynomial, rational);
  EXPECT_NEAR(c.distort_normalized({0.5, 0.0}).x(), 0.5 / 1.025, 1e-15);
  const double fisheye[] = {0.0, 0.0, 0.0, 0.0};  // θ_d = θ
  c.set_distortion(DistortionModel::kEquidistant, fisheye);
  EXPECT_NEAR(c.distort_normalized({1.0, 0.0}).x(), std::atan(1.0), 1e-15);
}

// Property: project() equals cv::projectPoints (cv::fisheye::projectPoints for equidistant) on
// random lenses and random points in front of the camera.
TEST(CameraModel, ProjectionAgreesWithOpenCv) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const DistortionModel model : kModels) {
    SCOPED_TRACE(to_string(model));
    for (int t = 0; t < 20; ++t) {
      const CameraModel c = lens(model, rng);
      std::vector<cv::Point3d> pts;
      for (int i = 0; i < kNumTrials / 20; ++i) pts.emplace_back(0.5 * u(rng), 0.4 * u(rng), 1.0);
      std::vector<cv::Point2d> cv_uv;
      if (model == DistortionModel::kEquidistant) {
        cv::fisheye::projectPoints(pts, cv_uv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv_k(c),
                                   cv_d(c));
      } else {
        cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv_k(c), cv_d(c), cv_uv);
      }
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const Eigen::Vector2d uv = c.project({pts[i].x, pts[i].y, pts[i].z});
        ASSERT_NEAR(uv.x(), cv_uv[i].x, kProjectTolPx) << t << " " << i;
        ASSERT_NEAR(uv.y(), cv_uv[i].y, kProjectTolPx) << t << " " << i;
      }
    }
  }
}

// Property: every pixel of the image undistorts to a point that distorts back onto it, the
// batch form gives the same numbers, and both agree with cv::undistortPoints run to convergence.
TEST(CameraModel, UndistortionRoundTripsAndAgreesWithOpenCv) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const cv::TermCriteria converge(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 2000, 1e-15);
  for (const DistortionModel model : kModels) {
    SCOPED_TRACE(to_string(model));
    for (int t = 0; t < 10; ++t) {
      const CameraModel c = lens(model, rng);
      std::vector<Eigen::Vector2d> raw;
      for (int i = 0; i < kNumTrials / 10; ++i)
        raw.emplace_back(-0.5 + 640 * u(rng), -0.5 + 480 * u(rng));
      raw.emplace_back(-0.5, -0.5);  // a corner: the strongest distortion
      const std::vector<Eigen::Vector2d> batch = c.undistort_px(raw);
      std::vector<cv::Point2d> src, dst;
      for (const auto& p : raw) src.emplace_back(p.x(), p.y());
      if (model == DistortionModel::kEquidistant) {
        cv::fisheye::undistortPoints(src, dst, cv_k(c), cv_d(c), cv::noArray(), cv_k(c), converge);
      } else {
        cv::undistortPoints(src, dst, cv_k(c), cv_d(c), cv::noArray(), cv_k(c), converge);
      }
      for (std::size_t i = 0; i < raw.size(); ++i) {
        const auto ideal = c.undistort_px(raw[i]);
        ASSERT_TRUE(ideal.has_value()) << t << " " << i;
        EXPECT_EQ(batch[i], *ideal);
        EXPECT_NEAR((c.distort_px(*ideal) - raw[i]).norm(), 0.0, kRoundTripTolPx) << t << " " << i;
        EXPECT_NEAR(ideal->x(), dst[i].x, kRoundTripTolPx) << t << " " << i;
        EXPECT_NEAR(ideal->y(), dst[i].y, kRoundTripTolPx) << t << " " << i;
        // ray() is the same undistortion, as a ray.
        const Eigen::Vector3d r = *c.ray(raw[i]);
        EXPECT_NEAR((c.project(r) - raw[i]).norm(), 0.0, kRoundTripTolPx);
      }
    }
  }
}

// A distortion that folds the image over (k1 = −2: the radial factor 1 − 2r² turns negative at
// the corners) cannot be inverted there: nullopt, NaN in the batch, never a wrong point.
TEST(CameraModel, NonInvertibleDistortionIsReportedNotGuessed) {
  CameraModel c;
  const double d[] = {-2.0, 0, 0, 0, 0};
  c.set_distortion(DistortionModel::kPlumbBob, d);
  EXPECT_FALSE(c.undistort_px(Eigen::Vector2d(-0.5, -0.5)).has_value());
  EXPECT_FALSE(c.ray(Eigen::Vector2d(-0.5, -0.5)).has_value());
  const std::vector<Eigen::Vector2d> pts{{-0.5, -0.5}, {319.5, 239.5}};
  const auto batch = c.undistort_px(pts);
  EXPECT_TRUE(std::isnan(batch[0].x()));
  EXPECT_TRUE(batch[1].isApprox(Eigen::Vector2d(319.5, 239.5), 1e-12));  // the centre is fine
}

// Rectification: cv::undistortPoints(K, D, R, P) with a rotated R and a P of its own (a stereo
// member: other focal length and a baseline column, which does not move pixels).
TEST(CameraModel, RectificationAgreesWithOpenCv) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const DistortionModel model : kModels) {
    SCOPED_TRACE(to_string(model));
    CameraModel c = lens(model, rng);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, -1.0, 0.2).normalized()).toRotationMatrix();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) c.r[static_cast<std::size_t>(3 * i + j)] = R(i, j);
    c.p = {580, 0, 330, -580 * 0.2, 0, 580, 236, 0, 0, 0, 1, 0};
    ASSERT_NO_THROW(c.validate());
    const cv::Mat Rcv = (cv::Mat_<double>(3, 3) << R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1),
                         R(1, 2), R(2, 0), R(2, 1), R(2, 2));
    const cv::Mat Pcv = (cv::Mat_<double>(3, 4) << 580, 0, 330, -116, 0, 580, 236, 0, 0, 0, 1, 0);
    const cv::TermCriteria converge(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 2000, 1e-15);
    std::vector<cv::Point2d> src, dst;
    for (int k = 0; k < 200; ++k) src.emplace_back(20 + 600 * u(rng), 20 + 440 * u(rng));
    if (model == DistortionModel::kEquidistant) {
      cv::fisheye::undistortPoints(src, dst, cv_k(c), cv_d(c), Rcv, Pcv, converge);
    } else {
      cv::undistortPoints(src, dst, cv_k(c), cv_d(c), Rcv, Pcv, converge);
    }
    for (std::size_t k = 0; k < src.size(); ++k) {
      const auto rect = c.rectify_px({src[k].x, src[k].y});
      ASSERT_TRUE(rect.has_value());
      EXPECT_NEAR(rect->x(), dst[k].x, kRoundTripTolPx) << k;
      EXPECT_NEAR(rect->y(), dst[k].y, kRoundTripTolPx) << k;
    }
    // The rectified model's K is P's left 3×3 and it has no distortion.
    const CameraModel rect = c.rectified();
    EXPECT_FALSE(rect.has_distortion());
    EXPECT_EQ(rect.fx_px(), 580.0);
    EXPECT_EQ(rect.cx_px(), 330.0);
    EXPECT_EQ(rect.p, c.p);
    EXPECT_TRUE(rect.rectification_matrix().isIdentity());
  }
}

TEST(CameraModel, IdealModelIsTheUndistortedPinhole) {
  std::mt19937 rng(2);
  const CameraModel c = lens(DistortionModel::kPlumbBob, rng);
  const CameraModel i = c.ideal();
  EXPECT_FALSE(i.has_distortion());
  EXPECT_EQ(i.k, c.k);
  EXPECT_EQ(i.width_px, c.width_px);
  EXPECT_TRUE(i.projection_matrix().leftCols<3>().isApprox(c.camera_matrix()));
  // A world point: the lens images it at the raw pixel, whose undistortion is the ideal pixel.
  const Eigen::Vector3d p(0.3, -0.2, 1.5);
  EXPECT_NEAR((*c.undistort_px(c.project(p)) - i.project_ideal(p)).norm(), 0.0, kRoundTripTolPx);
}

TEST(CameraModel, DistortionCoefficientCountsFollowTheModel) {
  EXPECT_EQ(distortion_coefficient_count(DistortionModel::kPlumbBob), 5);
  EXPECT_EQ(distortion_coefficient_count(DistortionModel::kRationalPolynomial), 8);
  EXPECT_EQ(distortion_coefficient_count(DistortionModel::kEquidistant), 4);
  for (const DistortionModel m : kModels) EXPECT_EQ(distortion_model_from_string(to_string(m)), m);
  EXPECT_FALSE(distortion_model_from_string("fisheye").has_value());
  CameraModel c;
  const double four[] = {0.1, 0.2, 0.3, 0.4};  // OpenCV's k1 k2 p1 p2: k3 = 0
  c.set_distortion(DistortionModel::kPlumbBob, four);
  EXPECT_EQ(std::vector<double>(c.distortion().begin(), c.distortion().end()),
            (std::vector<double>{0.1, 0.2, 0.3, 0.4, 0.0}));
  c.set_distortion(DistortionModel::kRationalPolynomial, {});  // none
  EXPECT_FALSE(c.has_distortion());
  const double three[] = {0.1, 0.2, 0.3};
  try {
    c.set_distortion(DistortionModel::kEquidistant, three, "cam");
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "cam.d: model equidistant needs 4 coefficients, found 3");
  }
}

TEST(CameraModel, ValidateNamesTheFieldAndTheRule) {
  CameraModel c;
  c.k[0] = 0;
  EXPECT_EQ(error_of(c), "camera.k: fx = k[0] = 0: focal length must be > 0");
  c = CameraModel{};
  c.d[1] = std::nan("");
  EXPECT_EQ(error_of(c), "camera.d[1] = nan: must be finite");
  c = CameraModel{};
  c.d[6] = 0.5;  // plumb_bob uses 5
  EXPECT_EQ(error_of(c),
            "camera.d[6] = 0.5: model plumb_bob uses 5 coefficients: the rest must be 0");
  c = CameraModel{};
  c.width_px = 0;
  c.k[5] = 500;  // outside the 480-pixel-high image
  EXPECT_EQ(error_of(c),
            "camera.width_px = 0: must be > 0\n"
            "camera.k: cx = k[2] = 319.5: principal point must be inside the image [0, 0]\n"
            "camera.k: cy = k[5] = 500: principal point must be inside the image [0, 480]");
  c = CameraModel{};
  c.r[8] = -1;
  EXPECT_EQ(error_of(c), "camera.r: must be a rotation (det = +1), det = -1");
  c = CameraModel{};
  c.r[0] = 2;
  EXPECT_EQ(error_of(c), "camera.r: must be a rotation (R Rᵀ = I)");
  c = CameraModel{};
  c.p[10] = 0;
  EXPECT_EQ(error_of(c), "camera.p: must have the form [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]");
  c = CameraModel{};
  c.k[6] = 1;
  try {
    c.validate("coslam.cameras[1]");
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "coslam.cameras[1].k: must have the form [fx s cx; 0 fy cy; 0 0 1]");
  }
}
