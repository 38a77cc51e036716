#include "encircle/calibration/calibration.hpp"

#include <glob.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "encircle/core/check.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/geometry/transform.hpp"
#include "encircle/io/image_folder.hpp"

namespace encircle::calibration {
namespace {

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

std::string fmt(double v, int precision = 4) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

// The board's corners in its own plane (z = 0), row by row as findChessboardCorners orders them.
std::vector<cv::Point3f> board_points(const Board& b) {
  std::vector<cv::Point3f> p;
  for (int r = 0; r < b.rows; ++r) {
    for (int c = 0; c < b.cols; ++c) {
      p.emplace_back(static_cast<float>(c * b.square_m), static_cast<float>(r * b.square_m), 0.f);
    }
  }
  return p;
}

// One image's corners, or the reason there are none. `size` is the size every image must have
// (set by the first readable image when empty).
struct Detection {
  bool ok = false;
  std::string reason;
  std::vector<cv::Point2f> corners;
};

Detection detect(const std::string& path, const Board& board, cv::Size& size,
                 const char* size_of = "the first image's") {
  Detection d;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    d.reason = std::filesystem::exists(path, ec) ? "not a regular file" : "does not exist";
    return d;
  }
  const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) {
    d.reason = "cannot be read as an image";
    return d;
  }
  if (size.empty()) {
    size = gray.size();
  } else if (gray.size() != size) {
    d.reason =
        "size " + size_text(gray.size()) + " differs from " + size_of + " " + size_text(size);
    return d;
  }
  const cv::Size pattern(board.cols, board.rows);
  if (!cv::findChessboardCorners(gray, pattern, d.corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    d.reason = "no " + board.text() + " chessboard found";
    d.corners.clear();
    return d;
  }
  cv::cornerSubPix(gray, d.corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
  d.ok = true;
  return d;
}

std::string skipped_text(const std::vector<SkippedImage>& skipped) {
  std::string s;
  for (const auto& k : skipped) s += "\n  " + k.path + ": " + k.reason;
  return s;
}

geometry::CameraModel model_of(const cv::Mat& K, const cv::Mat& D, cv::Size size,
                               const std::string& name) {
  geometry::CameraModel c = geometry::CameraModel::pinhole(
      size.width, size.height, K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
      K.at<double>(1, 2), name);
  std::vector<double> d(D.begin<double>(), D.end<double>());
  d.resize(5, 0.0);
  c.set_distortion(geometry::DistortionModel::kPlumbBob, d);
  return c;
}

void check_views(int usable, int min_views, std::size_t total, const char* what,
                 const std::vector<SkippedImage>& skipped) {
  if (usable >= min_views) return;
  throw CalibrationFailure(std::to_string(usable) + " usable " + what + " of " +
                           std::to_string(total) + ", at least " + std::to_string(min_views) +
                           " needed (take more views of the board, tilted and at several "
                           "distances, filling the image)" +
                           (skipped.empty() ? "" : "; skipped:" + skipped_text(skipped)));
}

Eigen::Isometry3d to_isometry(const cv::Mat& R, const cv::Mat& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    T.translation()(i) = t.at<double>(i);
    for (int j = 0; j < 3; ++j) T.linear()(i, j) = R.at<double>(i, j);
  }
  return T;
}

cv::Mat cv_rotation(const Eigen::Matrix3d& R) {
  cv::Mat m(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.at<double>(i, j) = R(i, j);
  return m;
}

cv::Mat cv_vector(const Eigen::Vector3d& v) {
  cv::Mat m(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) m.at<double>(i) = v(i);
  return m;
}

// Why a pose is unusable ("" when it is fine).
std::string pose_problem(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return "not finite";
  const Eigen::Matrix3d R = T.linear();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() <= 0)
    return "not a rotation";
  return {};
}

}  // namespace

void Board::validate() const {
  OptionChecker c("board");
  c.require(cols >= 2 && rows >= 2, "corners",
            std::to_string(cols) + "x" + std::to_string(rows) +
                " inner corners: needs at least 2x2 (COLSxROWS, e.g. 9x6)");
  c.require(cols != rows, "corners",
            std::to_string(cols) + "x" + std::to_string(rows) +
                ": a square board's orientation is ambiguous; use one with COLS != ROWS");
  c.finite("square_m", square_m).gt("square_m", square_m, 0.0);
  c.throw_if_any();
}

Board parse_board(const std::string& text, double square_m) {
  Board b;
  b.square_m = square_m;
  const auto x = text.find_first_of("xX");
  auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 4 ||
        !std::all_of(s.begin(), s.end(), [](unsigned char ch) { return ch >= '0' && ch <= '9'; }))
      return -1;
    return std::stoi(s);
  };
  b.cols = x == std::string::npos ? -1 : number(text.substr(0, x));
  b.rows = x == std::string::npos ? -1 : number(text.substr(x + 1));
  if (b.cols < 0 || b.rows < 0) {
    throw InvalidArgument("--board '" + text +
                          "': expected COLSxROWS inner corners, e.g. 9x6 (OpenCV's sample board)");
  }
  if (!std::isfinite(square_m) || square_m <= 0) {
    throw InvalidArgument("--square " + fmt(square_m) +
                          ": the side of one square in metres, > 0 (e.g. 0.025)");
  }
  b.validate();
  return b;
}

std::vector<std::string> expand_images(const std::vector<std::string>& arguments) {
  std::vector<std::string> out;
  for (const auto& a : arguments) {
    if (a.find_first_of("*?[") == std::string::npos) {
      out.push_back(a);
      continue;
    }
    glob_t g{};
    const int rc = ::glob(a.c_str(), 0, nullptr, &g);
    std::vector<std::string> matched;
    if (rc == 0) {
      for (std::size_t i = 0; i < g.gl_pathc; ++i) matched.emplace_back(g.gl_pathv[i]);
    }
    ::globfree(&g);
    if (matched.empty()) throw InvalidArgument("'" + a + "' matches no file");
    std::sort(matched.begin(), matched.end(), io::natural_less);
    out.insert(out.end(), matched.begin(), matched.end());
  }
  return out;
}

// ------------------------------------------------------------------------------------ mono
MonoResult calibrate_mono(const std::vector<std::string>& images, const MonoOptions& o) {
  o.board.validate();
  if (o.min_views < 1) throw InvalidArgument("--min-views must be >= 1");
  if (images.empty()) throw InvalidArgument("calibrate mono: no images given");
  MonoResult res;
  cv::Size size;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::string> used;
  for (const auto& path : images) {
    Detection d = detect(path, o.board, size);
    if (!d.ok) {
      res.skipped.push_back({path, d.reason});
      continue;
    }
    image_points.push_back(std::move(d.corners));
    used.push_back(path);
  }
  check_views(static_cast<int>(used.size()), o.min_views, images.size(), "images", res.skipped);
  const std::vector<std::vector<cv::Point3f>> object_points(used.size(), board_points(o.board));
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), D, std_in, std_ex, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  const int flags = o.fix_aspect_ratio ? cv::CALIB_FIX_ASPECT_RATIO : 0;
  res.rms_px = cv::calibrateCamera(object_points, image_points, size, K, D, rvecs, tvecs, std_in,
                                   std_ex, per_view, flags);
  if (!std::isfinite(res.rms_px) || !cv::checkRange(K) || !cv::checkRange(D))
    throw CalibrationFailure("calibrateCamera gave a non-finite result");
  for (std::size_t i = 0; i < used.size(); ++i)
    res.views.push_back({used[i], per_view.at<double>(static_cast<int>(i))});
  res.camera = model_of(K, D, size, o.camera_name);
  try {
    res.camera.validate("calibration");
  } catch (const InvalidArgument& e) {
    throw CalibrationFailure(std::string("the calibration is not a valid camera: ") + e.what());
  }
  return res;
}

// ---------------------------------------------------------------------------------- stereo
StereoResult calibrate_stereo(const std::vector<std::string>& left,
                              const std::vector<std::string>& right, const StereoOptions& o) {
  o.board.validate();
  if (o.min_views < 1) throw InvalidArgument("--min-views must be >= 1");
  if (!(o.alpha == -1.0 || (o.alpha >= 0.0 && o.alpha <= 1.0)))
    throw InvalidArgument("--alpha " + fmt(o.alpha) +
                          ": must be in [0, 1] (or -1: OpenCV's default)");
  if (left.empty()) throw InvalidArgument("calibrate stereo: --left matches no image");
  if (left.size() != right.size()) {
    throw InvalidArgument("calibrate stereo: --left gives " + std::to_string(left.size()) +
                          " images and --right " + std::to_string(right.size()) +
                          "; pairs are taken in sorted order, so the counts must be equal");
  }
  StereoResult res;
  cv::Size size;  // one size for both cameras
  std::vector<std::vector<cv::Point2f>> points_l, points_r;
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < left.size(); ++i) {
    Detection dl = detect(left[i], o.board, size);
    Detection dr = detect(right[i], o.board, size);
    if (!dl.ok) res.skipped.push_back({left[i], dl.reason});
    if (!dr.ok) res.skipped.push_back({right[i], dr.reason});
    if (!dl.ok || !dr.ok) {
      if (dl.ok) res.skipped.push_back({left[i], "its pair " + right[i] + " is unusable"});
      if (dr.ok) res.skipped.push_back({right[i], "its pair " + left[i] + " is unusable"});
      continue;
    }
    points_l.push_back(std::move(dl.corners));
    points_r.push_back(std::move(dr.corners));
    used.push_back(i);
  }
  check_views(static_cast<int>(used.size()), o.min_views, left.size(),
              "pairs (board found in both images)", res.skipped);
  const std::vector<std::vector<cv::Point3f>> object_points(used.size(), board_points(o.board));
  const int flags = o.fix_aspect_ratio ? cv::CALIB_FIX_ASPECT_RATIO : 0;
  cv::Mat K1 = cv::Mat::eye(3, 3, CV_64F), D1, K2 = cv::Mat::eye(3, 3, CV_64F), D2;
  std::vector<cv::Mat> rv, tv;
  res.info.rms_left_px = cv::calibrateCamera(object_points, points_l, size, K1, D1, rv, tv, flags);
  res.info.rms_right_px = cv::calibrateCamera(object_points, points_r, size, K2, D2, rv, tv, flags);
  cv::Mat R, T, E, F, per_view;
  res.info.rms_stereo_px = cv::stereoCalibrate(
      object_points, points_l, points_r, K1, D1, K2, D2, size, R, T, E, F, per_view,
      cv::CALIB_FIX_INTRINSIC,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-6));
  if (!std::isfinite(res.info.rms_stereo_px) || !cv::checkRange(R) || !cv::checkRange(T))
    throw CalibrationFailure("stereoCalibrate gave a non-finite result");
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY,
                    o.alpha);
  geometry::StereoPair pair;
  pair.left = model_of(K1, D1, size, "left");
  pair.right = model_of(K2, D2, size, "right");
  for (int i = 0; i < 9; ++i) {
    pair.left.r[static_cast<std::size_t>(i)] = R1.at<double>(i / 3, i % 3);
    pair.right.r[static_cast<std::size_t>(i)] = R2.at<double>(i / 3, i % 3);
  }
  for (int i = 0; i < 12; ++i) {
    pair.left.p[static_cast<std::size_t>(i)] = P1.at<double>(i / 4, i % 4);
    pair.right.p[static_cast<std::size_t>(i)] = P2.at<double>(i / 4, i % 4);
  }
  geometry::StereoExtrinsics x;
  const Eigen::Isometry3d RT = to_isometry(R, T);
  x.r_right_left = RT.linear();
  x.t_right_left_m = RT.translation();
  pair.extrinsics = x;
  try {
    pair.validate("calibration");
  } catch (const InvalidArgument& e) {
    throw CalibrationFailure(std::string("the calibration is not a valid stereo pair: ") +
                             e.what());
  }
  res.pair = pair;
  res.info.extrinsics = x;
  res.info.width_px = size.width;
  res.info.height_px = size.height;
  res.info.baseline_m = x.t_right_left_m.norm();
  res.info.images_used = static_cast<int>(used.size());
  res.info.board = o.board.text();
  res.info.square_m = o.board.square_m;
  for (std::size_t k = 0; k < used.size(); ++k) {
    const int r = static_cast<int>(k);
    res.views.push_back(
        {left[used[k]], right[used[k]], per_view.at<double>(r, 0), per_view.at<double>(r, 1)});
  }
  return res;
}

void write_stereo(const StereoResult& result, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create '" + dir + "': " + ec.message());
  auto write = [&](const char* name, const std::string& text) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write '" + path + "'");
  };
  write("left.yaml", geometry::calibration_to_yaml(result.pair.left));
  write("right.yaml", geometry::calibration_to_yaml(result.pair.right));
  write("stereo.yaml", geometry::stereo_calibration_to_yaml(result.info));
}

// ------------------------------------------------------------------------------ board pose
BoardPose board_pose(const std::string& image, const geometry::CameraModel& camera,
                     const Board& board) {
  board.validate();
  cv::Size size(camera.width_px, camera.height_px);
  const Detection d = detect(image, board, size, "the calibration's");
  if (!d.ok) throw CalibrationFailure(image + ": " + d.reason);
  const auto dist = camera.distortion();
  const cv::Mat K(3, 3, CV_64F, const_cast<double*>(camera.k.data()));
  const cv::Mat D(1, static_cast<int>(dist.size()), CV_64F, const_cast<double*>(dist.data()));
  const std::vector<cv::Point3f> object = board_points(board);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, d.corners, K, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE) ||
      !cv::checkRange(rvec) || !cv::checkRange(tvec))
    throw CalibrationFailure(image + ": solvePnP found no pose of the board");
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, K, D, projected);
  double sum = 0;
  for (std::size_t i = 0; i < projected.size(); ++i) {
    const cv::Point2f e = projected[i] - d.corners[i];
    sum += e.x * e.x + e.y * e.y;
  }
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  BoardPose p;
  p.T_camera_board = to_isometry(R, tvec);
  p.rms_px = std::sqrt(sum / static_cast<double>(projected.size()));
  return p;
}

// -------------------------------------------------------------------------------- hand-eye
HandEyeResult calibrate_hand_eye(const std::vector<PosePair>& pairs, const HandEyeOptions& o) {
  static const std::map<std::string, cv::HandEyeCalibrationMethod> kMethods = {
      {"tsai", cv::CALIB_HAND_EYE_TSAI},
      {"park", cv::CALIB_HAND_EYE_PARK},
      {"horaud", cv::CALIB_HAND_EYE_HORAUD},
      {"andreff", cv::CALIB_HAND_EYE_ANDREFF},
      {"daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS}};
  const auto method = kMethods.find(o.method);
  if (method == kMethods.end()) {
    throw InvalidArgument("--method '" + o.method +
                          "': one of tsai, park, horaud, andreff, daniilidis");
  }
  if (o.min_pairs < 3) throw InvalidArgument("hand-eye: min_pairs must be >= 3");
  if (static_cast<int>(pairs.size()) < o.min_pairs) {
    throw CalibrationFailure("hand-eye: " + std::to_string(pairs.size()) +
                             " pose pairs, at least " + std::to_string(o.min_pairs) +
                             " needed (move the body through rotations about different axes)");
  }
  std::vector<cv::Mat> R_body, t_body, R_board, t_board;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    for (const auto& [T, what] : {std::pair{&pairs[i].T_world_body, "body pose"},
                                  std::pair{&pairs[i].T_camera_board, "board pose"}}) {
      if (auto why = pose_problem(*T); !why.empty()) {
        throw InvalidArgument("hand-eye pair " + std::to_string(i + 1) + ": the " + what + " is " +
                              why);
      }
    }
    R_body.push_back(cv_rotation(pairs[i].T_world_body.linear()));
    t_body.push_back(cv_vector(pairs[i].T_world_body.translation()));
    R_board.push_back(cv_rotation(pairs[i].T_camera_board.linear()));
    t_board.push_back(cv_vector(pairs[i].T_camera_board.translation()));
  }
  cv::Mat R, t;
  cv::calibrateHandEye(R_body, t_body, R_board, t_board, R, t, method->second);
  if (!cv::checkRange(R) || !cv::checkRange(t) || R.empty())
    throw CalibrationFailure("calibrateHandEye gave no finite result (motions degenerate?)");
  HandEyeResult res;
  res.T_body_camera = to_isometry(R, t);
  if (!pose_problem(res.T_body_camera).empty()) {
    throw CalibrationFailure(
        "calibrateHandEye gave no rotation (motions degenerate? rotate the body about at least "
        "two different axes)");
  }
  res.pairs_used = static_cast<int>(pairs.size());
  // Consistency: the board in world through each pair.
  std::vector<Eigen::Isometry3d> boards;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pairs) {
    boards.push_back(p.T_world_body * res.T_body_camera * p.T_camera_board);
    mean += boards.back().translation();
  }
  mean /= static_cast<double>(boards.size());
  const Eigen::Quaterniond q0(boards.front().linear());
  double t2 = 0, a2 = 0;
  for (const auto& b : boards) {
    t2 += (b.translation() - mean).squaredNorm();
    const double a = Eigen::Quaterniond(b.linear()).angularDistance(q0);
    a2 += a * a;
  }
  res.translation_rms_m = std::sqrt(t2 / static_cast<double>(boards.size()));
  res.rotation_rms_deg = std::sqrt(a2 / static_cast<double>(boards.size())) * 180.0 / M_PI;
  return res;
}

std::vector<PosePair> load_pose_pairs_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InvalidArgument("pose file '" + path + "' cannot be read");
  static const char* const kColumns[] = {"body_x",   "body_y",   "body_z",   "body_qx", "body_qy",
                                         "body_qz",  "body_qw",  "board_x",  "board_y", "board_z",
                                         "board_qx", "board_qy", "board_qz", "board_qw"};
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      const auto a = cell.find_first_not_of(" \t\r");
      const auto b = cell.find_last_not_of(" \t\r");
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    return cells;
  };
  std::vector<int> index;  // kColumns[k] is cells[index[k]]
  std::vector<PosePair> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = path + ":" + std::to_string(number);
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const auto cells = split(line);
    if (index.empty()) {
      for (const char* c : kColumns) {
        const auto it = std::find(cells.begin(), cells.end(), c);
        if (it == cells.end()) {
          throw InvalidArgument(where + ": the header has no column '" + c +
                                "' (needs body_x..body_qw, board_x..board_qw)");
        }
        index.push_back(static_cast<int>(it - cells.begin()));
      }
      continue;
    }
    double v[14];
    for (int k = 0; k < 14; ++k) {
      const auto i = static_cast<std::size_t>(index[static_cast<std::size_t>(k)]);
      if (i >= cells.size())
        throw InvalidArgument(where + ": column '" + kColumns[k] + "' is missing");
      const std::string& s = cells[i];
      char* end = nullptr;
      v[k] = std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v[k]))
        throw InvalidArgument(where + ": " + kColumns[k] + " = '" + s + "' is not a finite number");
    }
    PosePair p;
    for (int side = 0; side < 2; ++side) {
      const double* x = v + 7 * side;
      const Eigen::Quaterniond q(x[6], x[3], x[4], x[5]);
      if (std::abs(q.norm() - 1.0) > 1e-3) {
        throw InvalidArgument(where + ": the " + (side == 0 ? "body" : "board") +
                              " quaternion has norm " + fmt(q.norm(), 6) + ", not 1");
      }
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = q.normalized().toRotationMatrix();
      T.translation() = Eigen::Vector3d(x[0], x[1], x[2]);
      (side == 0 ? p.T_world_body : p.T_camera_board) = T;
    }
    out.push_back(p);
  }
  if (index.empty()) throw InvalidArgument("pose file '" + path + "' has no header line");
  return out;
}

Eigen::Isometry3d camera_T_rig(const geometry::StereoPair& pair) {
  const Eigen::Matrix3d R1 = pair.left.rectification_matrix();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R1.transpose();
  T.translation() = R1.transpose() * Eigen::Vector3d(0.5 * pair.baseline_m(), 0.0, 0.0);
  return T;
}

std::string hand_eye_to_yaml(const HandEyeResult& r, const HandEyeOptions& o,
                             const geometry::StereoPair* pair) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  auto offset = [&](const char* key, const Eigen::Isometry3d& T) {
    const auto v = geometry::xyz_rpy_from_isometry(T);
    e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double x : v) e << x;
    e << YAML::EndSeq;
  };
  e << YAML::BeginMap;
  e << YAML::Key << "method" << YAML::Value << o.method;
  e << YAML::Key << "pairs_used" << YAML::Value << r.pairs_used;
  e << YAML::Key << "translation_rms_m" << YAML::Value << r.translation_rms_m;
  e << YAML::Key << "rotation_rms_deg" << YAML::Value << r.rotation_rms_deg;
  e << YAML::Key << "T_body_camera" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "rows" << YAML::Value << 4 << YAML::Key << "cols" << YAML::Value << 4;
  e << YAML::Key << "data" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) e << r.T_body_camera.matrix()(i, j);
  e << YAML::EndSeq << YAML::EndMap;
  offset("camera_offset", r.T_body_camera);
  if (pair) offset("rig_offset", r.T_body_camera * camera_T_rig(*pair));
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace encircle::calibration
