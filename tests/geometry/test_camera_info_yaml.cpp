// Calibration files (ROS camera_info YAML): a good file, cv::FileStorage's layout, the YAML
// writer's round trip, and a corpus of bad files, each with its own error naming file, line and
// key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>

#include <filesystem>

#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/test/errors.hpp"

using namespace encircle::geometry;

namespace {

/// A scratch folder unique to this test and process, removed at the end.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::path(::testing::TempDir()) /
            ("encircle_geometry_" + std::string(info->test_suite_name()) + "_" + info->name() +
             "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string str(const std::string& child = {}) const {
    return child.empty() ? path_.string() : (path_ / child).string();
  }

 private:
  std::filesystem::path path_;
};

std::vector<double> coefficients(const CameraModel& c) {
  return {c.distortion().begin(), c.distortion().end()};
}

// As written by ROS camera_calibration (line numbers matter for the expected errors below):
//   1 image_width, 4 camera_matrix (data on 7), 8 distortion_model, 9 distortion_coefficients
//   (data on 12), 13 rectification_matrix (data on 16), 17 projection_matrix (data on 20).
const std::string kGood = R"(image_width: 640
image_height: 480
camera_name: r1_camera
camera_matrix:
  rows: 3
  cols: 3
  data: [643.0, 0.0, 320.5, 0.0, 644.0, 240.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.01, 0.001, -0.002, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [640.0, 0.0, 321.0, 0.0, 0.0, 641.0, 241.0, 0.0, 0.0, 0.0, 1.0, 0.0]
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << "test bug: '" << from << "' not in the good file";
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

std::string error_of(const std::string& text) {
  return encircle::test::error_of<CalibrationError>([&] { parse_calibration(text, "cal.yaml"); });
}

}  // namespace

TEST(Calibration, GoodRosFileParsesEveryField) {
  const auto c = parse_calibration(kGood, "cal.yaml");
  EXPECT_EQ(c.camera_name, "r1_camera");
  EXPECT_EQ(c.width_px, 640);
  EXPECT_EQ(c.height_px, 480);
  EXPECT_EQ(c.distortion_model, DistortionModel::kPlumbBob);
  EXPECT_EQ(coefficients(c), (std::vector<double>{-0.1, 0.01, 0.001, -0.002, 0.0}));
  EXPECT_EQ(c.k, (std::array<double, 9>{643.0, 0.0, 320.5, 0.0, 644.0, 240.5, 0.0, 0.0, 1.0}));
  EXPECT_EQ(c.r, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  EXPECT_EQ(c.p, (std::array<double, 12>{640.0, 0.0, 321.0, 0.0, 0.0, 641.0, 241.0, 0.0, 0.0, 0.0,
                                         1.0, 0.0}));
  EXPECT_DOUBLE_EQ(c.fx_px(), 643.0);
  EXPECT_DOUBLE_EQ(c.fy_px(), 644.0);
  EXPECT_DOUBLE_EQ(c.cx_px(), 320.5);
  EXPECT_DOUBLE_EQ(c.cy_px(), 240.5);
}

TEST(Calibration, CameraNameIsOptional) {
  const auto c = parse_calibration(replace(kGood, "camera_name: r1_camera\n", ""), "cal.yaml");
  EXPECT_EQ(c.camera_name, "");
}

TEST(Calibration, LoadsFromFile) {
  ScratchDir dir;
  const std::string path = dir.str("cal.yaml");
  std::ofstream(path) << kGood;
  EXPECT_EQ(load_calibration(path).k, parse_calibration(kGood, "x").k);
}

TEST(Calibration, MissingFileNamesThePath) {
  try {
    load_calibration("/nonexistent/cal.yaml");
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_STREQ(e.what(), "calibration file '/nonexistent/cal.yaml' does not exist");
  }
}

TEST(Calibration, FolderIsNotAFile) {
  ScratchDir dir;
  try {
    load_calibration(dir.str());
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("is not a regular file"), std::string::npos) << e.what();
  }
}

TEST(Calibration, UnreadableFileSaysSo) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads any file: permissions cannot be tested";
  ScratchDir dir;
  const std::string path = dir.str("cal.yaml");
  std::ofstream(path) << kGood;
  std::filesystem::permissions(path, std::filesystem::perms::none);
  try {
    load_calibration(path);
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be read"), std::string::npos) << e.what();
  }
}

// cv::FileStorage writes "%YAML:1.0", !!opencv-matrix with dt, D as a column, and no model, R or
// P: those default to plumb_bob (5 coefficients), I and [K | 0].
TEST(Calibration, OpenCvFileStorageLayoutIsAccepted) {
  ScratchDir dir;
  const std::string path = dir.str("opencv.yaml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 600, 0, 319, 0, 601, 239, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(5, 1) << 0.1, -0.2, 0.003, 0.004, 0.05);
    fs << "avg_reprojection_error"
       << 0.25;  // extra keys of the OpenCV calibration sample are ignored
  }
  const auto c = load_calibration(path);
  EXPECT_EQ(c.distortion_model, DistortionModel::kPlumbBob);
  EXPECT_EQ(coefficients(c), (std::vector<double>{0.1, -0.2, 0.003, 0.004, 0.05}));
  EXPECT_EQ(c.k, (std::array<double, 9>{600, 0, 319, 0, 601, 239, 0, 0, 1}));
  EXPECT_EQ(c.r, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  EXPECT_EQ(c.p, (std::array<double, 12>{600, 0, 319, 0, 0, 601, 239, 0, 0, 0, 1, 0}));
}

// The file OpenCV's calibration sample wrote for its own left01..14.jpg (Debian opencv-doc).
TEST(Calibration, OpenCvSampleOutputLoads) {
  const std::string path = "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "opencv-doc is not installed";
  const auto c = load_calibration(path);
  EXPECT_EQ(c.width_px, 640);
  EXPECT_EQ(c.height_px, 480);
  EXPECT_EQ(c.distortion_model, DistortionModel::kPlumbBob);
  ASSERT_EQ(c.distortion().size(), 5u);
  EXPECT_DOUBLE_EQ(c.d[0], -2.6637260909660682e-01);
  EXPECT_DOUBLE_EQ(c.fx_px(), 5.3591573396163199e+02);
  EXPECT_DOUBLE_EQ(c.cx_px(), 3.4228315473308373e+02);
  EXPECT_DOUBLE_EQ(c.p[5], c.fy_px());  // P = [K | 0]
}

TEST(Calibration, OpenCvFourCoefficientsArePaddedWithK3) {
  ScratchDir dir;
  const std::string path = dir.str("opencv4.yaml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "image_width" << 320 << "image_height" << 240;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 300, 0, 160, 0, 300, 120, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(1, 4) << 0.1, -0.2, 0.003, 0.004);
  }
  const auto c = load_calibration(path);
  EXPECT_EQ(c.distortion_model, DistortionModel::kPlumbBob);
  EXPECT_EQ(coefficients(c), (std::vector<double>{0.1, -0.2, 0.003, 0.004, 0.0}));
}

TEST(Calibration, PinholeHelperIsValid) {
  // 640x480, f = 643 (the simulated camera): K = [643 0 320; 0 643 240; 0 0 1], P = [K | 0].
  const auto c = CameraModel::pinhole(640, 480, 643, 643, 320, 240, "sim");
  EXPECT_NO_THROW(c.validate("pinhole"));
  EXPECT_EQ(c.p, (std::array<double, 12>{643, 0, 320, 0, 0, 643, 240, 0, 0, 0, 1, 0}));
  EXPECT_EQ(coefficients(c), std::vector<double>(5, 0.0));
  EXPECT_EQ(parse_calibration(calibration_to_yaml(c), "x"), c);
}

// Property: calibration_to_yaml() then parse_calibration() gives back exactly the same numbers (17
// significant digits) for random valid calibrations, including rotated R and a stereo Tx.
TEST(Calibration, YamlRoundTripIsExact) {
  constexpr int kNumTrials = 200;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const DistortionModel models[] = {DistortionModel::kPlumbBob,
                                    DistortionModel::kRationalPolynomial,
                                    DistortionModel::kEquidistant};
  for (int t = 0; t < kNumTrials; ++t) {
    CameraModel c;
    c.camera_name = "cam \"" + std::to_string(t) + "\": x";  // quotes and colon survive
    c.width_px = 100 + static_cast<int>(900 * (u(rng) + 1) / 2);
    c.height_px = 100 + static_cast<int>(700 * (u(rng) + 1) / 2);
    c.distortion_model = models[t % 3];
    for (int i = 0; i < distortion_coefficient_count(c.distortion_model); ++i)
      c.d[static_cast<std::size_t>(i)] = 0.3 * u(rng);
    const double fx = 300 + 500 * (u(rng) + 1), fy = fx * (1 + 0.01 * u(rng));
    const double cx = c.width_px * (0.5 + 0.2 * u(rng)), cy = c.height_px * (0.5 + 0.2 * u(rng));
    c.k = {fx, 0.001 * u(rng), cx, 0, fy, cy, 0, 0, 1};
    // R from a random axis-angle (Rodrigues by hand).
    double ax = u(rng), ay = u(rng), az = u(rng);
    const double n = std::sqrt(ax * ax + ay * ay + az * az);
    ax /= n, ay /= n, az /= n;
    const double th = 0.1 * u(rng), s = std::sin(th), co = std::cos(th), v = 1 - co;
    c.r = {co + ax * ax * v,     ax * ay * v - az * s, ax * az * v + ay * s,
           ay * ax * v + az * s, co + ay * ay * v,     ay * az * v - ax * s,
           az * ax * v - ay * s, az * ay * v + ax * s, co + az * az * v};
    c.p = {fx, 0, cx, -fx * 0.2 * (u(rng) + 1), 0, fy, cy, 0, 0, 0, 1, 0};
    ASSERT_NO_THROW(c.validate("trial")) << t;
    const auto back = parse_calibration(calibration_to_yaml(c), "roundtrip");
    EXPECT_EQ(back.camera_name, c.camera_name);
    EXPECT_EQ(back.width_px, c.width_px);
    EXPECT_EQ(back.height_px, c.height_px);
    EXPECT_EQ(back.distortion_model, c.distortion_model);
    EXPECT_EQ(back.d, c.d) << t;
    EXPECT_EQ(back.k, c.k) << t;
    EXPECT_EQ(back.r, c.r) << t;
    EXPECT_EQ(back.p, c.p) << t;
    EXPECT_EQ(back, c) << t;
  }
}

// ---------------------------------------------------------------------------- bad files
struct BadCase {
  const char* name;
  std::string text;
  std::string error;  // exact expected message
};

TEST(Calibration, BadFilesGiveTheirOwnError) {
  const std::string k_data = "data: [643.0, 0.0, 320.5, 0.0, 644.0, 240.5, 0.0, 0.0, 1.0]";
  const std::string p_data =
      "data: [640.0, 0.0, 321.0, 0.0, 0.0, 641.0, 241.0, 0.0, 0.0, 0.0, 1.0, 0.0]";
  const std::string d_block = "  rows: 1\n  cols: 5\n  data: [-0.1, 0.01, 0.001, -0.002, 0.0]";
  const BadCase cases[] = {
      {"missing camera_matrix",
       replace(kGood, "camera_matrix:\n  rows: 3\n  cols: 3\n  " + k_data + "\n", ""),
       "cal.yaml: missing key 'camera_matrix'"},
      {"missing projection_matrix",
       replace(kGood, "projection_matrix:\n  rows: 3\n  cols: 4\n  " + p_data + "\n", ""),
       "cal.yaml: missing key 'projection_matrix'"},
      {"missing distortion_model", replace(kGood, "distortion_model: plumb_bob\n", ""),
       "cal.yaml: missing key 'distortion_model'"},
      {"missing image_height", replace(kGood, "image_height: 480\n", ""),
       "cal.yaml: missing key 'image_height'"},
      {"K has 8 values",
       replace(kGood, k_data, "data: [643.0, 0.0, 320.5, 0.0, 644.0, 240.5, 0.0, 0.0]"),
       "cal.yaml:7: camera_matrix.data: expected 9 values (rows x cols = 3x3), found 8"},
      {"K is 3x4",
       replace(kGood, "  cols: 3\n  " + k_data,
               "  cols: 4\n  data: [643.0, 0.0, 320.5, 0, 0.0, 644.0, 240.5, 0, 0.0, 0.0, 1.0, 0]"),
       "cal.yaml:4: camera_matrix: must be 3x3, found 3x4"},
      {"P is 3x3",
       replace(kGood, "  cols: 4\n  " + p_data,
               "  cols: 3\n  data: [640.0, 0.0, 321.0, 0.0, 641.0, 241.0, 0.0, 0.0, 1.0]"),
       "cal.yaml:17: projection_matrix: must be 3x4, found 3x3"},
      {"NaN in K", replace(kGood, "0.0, 644.0, 240.5", "0.0, .nan, 240.5"),
       "cal.yaml:7: camera_matrix.data[4] = .nan: must be finite"},
      {"inf in P", replace(kGood, "0.0, 641.0, 241.0", "0.0, 641.0, .inf"),
       "cal.yaml:20: projection_matrix.data[6] = .inf: must be finite"},
      {"negative fx", replace(kGood, "[643.0, 0.0, 320.5", "[-643.0, 0.0, 320.5"),
       "cal.yaml:4: camera_matrix: fx = data[0] = -643: focal length must be > 0"},
      {"zero fy", replace(kGood, "0.0, 644.0, 240.5", "0.0, 0.0, 240.5"),
       "cal.yaml:4: camera_matrix: fy = data[4] = 0: focal length must be > 0"},
      {"negative P fx", replace(kGood, "[640.0, 0.0, 321.0", "[-640.0, 0.0, 321.0"),
       "cal.yaml:17: projection_matrix: fx' = data[0] = -640: focal length must be > 0"},
      {"4 coefficients for plumb_bob",
       replace(kGood, d_block, "  rows: 1\n  cols: 4\n  data: [-0.1, 0.01, 0.001, -0.002]"),
       "cal.yaml:9: distortion_coefficients: model plumb_bob needs 5 coefficients, found 4"},
      {"D as a column (ROS layout)",
       replace(kGood, d_block, "  rows: 5\n  cols: 1\n  data: [-0.1, 0.01, 0.001, -0.002, 0.0]"),
       "cal.yaml:9: distortion_coefficients: must be 1xN, found 5x1"},
      {"unknown model", replace(kGood, "distortion_model: plumb_bob", "distortion_model: fisheye"),
       "cal.yaml:8: distortion_model = 'fisheye': must be one of plumb_bob, rational_polynomial, "
       "equidistant"},
      {"text in data", replace(kGood, "[-0.1, 0.01", "[-0.1, abc"),
       "cal.yaml:12: distortion_coefficients.data[1]: 'abc' is not a number"},
      {"negative width", replace(kGood, "image_width: 640", "image_width: -5"),
       "cal.yaml:1: image_width: expected a positive integer, found '-5'"},
      {"fractional height", replace(kGood, "image_height: 480", "image_height: 480.5"),
       "cal.yaml:2: image_height: expected a positive integer, found '480.5'"},
      {"cx outside the image", replace(kGood, "0.0, 320.5, 0.0", "0.0, 900.0, 0.0"),
       "cal.yaml:4: camera_matrix: cx = data[2] = 900: principal point must be inside the image "
       "[0, 640]"},
      {"K last row", replace(kGood, "240.5, 0.0, 0.0, 1.0]", "240.5, 0.0, 0.0, 2.0]"),
       "cal.yaml:4: camera_matrix: must have the form [fx s cx; 0 fy cy; 0 0 1]"},
      {"R not a rotation",
       replace(kGood, "data: [1.0, 0.0, 0.0, 0.0, 1.0", "data: [2.0, 0.0, 0.0, 0.0, 1.0"),
       "cal.yaml:13: rectification_matrix: must be a rotation (R Rᵀ = I)"},
      {"R a reflection",
       replace(kGood, "0.0, 0.0, 0.0, 1.0]\nprojection", "0.0, 0.0, 0.0, -1.0]\nprojection"),
       "cal.yaml:13: rectification_matrix: must be a rotation (det = +1), det = -1"},
      {"P last row", replace(kGood, "0.0, 0.0, 1.0, 0.0]", "0.0, 0.0, 0.0, 0.0]"),
       "cal.yaml:17: projection_matrix: must have the form [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]"},
      {"matrix key typo", replace(kGood, "camera_matrix:\n  rows: 3", "camera_matrix:\n  row: 3"),
       "cal.yaml:5: camera_matrix: unknown key 'row' (expected rows, cols, data)"},
      {"matrix not a map",
       replace(kGood, "camera_matrix:\n  rows: 3\n  cols: 3\n  " + k_data, "camera_matrix: 5"),
       "cal.yaml:4: camera_matrix: expected a map with rows, cols and data"},
      {"invalid YAML",
       replace(kGood, "data: [-0.1, 0.01, 0.001, -0.002, 0.0]", "data: [-0.1, 0.01"),
       ""},  // the parser's message varies with yaml-cpp versions: checked by prefix below
      {"not a map", "- 1\n- 2\n",
       "cal.yaml: expected a map of calibration keys (image_width, camera_matrix, ...)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string e = error_of(c.text);
    if (c.error.empty()) {
      EXPECT_EQ(e.rfind("cal.yaml:", 0), 0u) << e;
      EXPECT_NE(e.find("invalid YAML"), std::string::npos) << e;
    } else {
      EXPECT_EQ(e, c.error);
    }
  }
}
