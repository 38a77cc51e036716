#include "encircle/geometry/camera_info_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "camera_rules.hpp"
#include "yaml_detail.hpp"

namespace encircle::geometry {
namespace detail {
namespace {
std::string where(const std::string& origin, int line) {
  return line > 0 ? origin + ":" + std::to_string(line) : origin;
}

}  // namespace

int line_of(const YAML::Node& n) {
  return n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
}

[[noreturn]] void fail(const std::string& origin, int line, const std::string& msg) {
  throw CalibrationError(where(origin, line) + ": " + msg);
}

namespace {
// YAML's spellings of the special floats, which strtod does not know.
std::optional<double> yaml_special_float(const std::string& s) {
  if (s == ".nan" || s == ".NaN" || s == ".NAN") return std::nan("");
  if (s == ".inf" || s == ".Inf" || s == ".INF" || s == "+.inf" || s == "+.Inf" || s == "+.INF") {
    return HUGE_VAL;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-.INF") return -HUGE_VAL;
  return std::nullopt;
}
}  // namespace

// A number from a scalar; non-finite values are returned (the caller reports them with context).
double to_double(const YAML::Node& n, const std::string& origin, const std::string& key) {
  if (!n.IsScalar()) fail(origin, line_of(n), key + ": expected a number");
  const std::string s = n.Scalar();
  if (auto v = yaml_special_float(s)) return *v;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) {
    fail(origin, line_of(n), key + ": '" + s + "' is not a number");
  }
  return v;
}

int to_positive_int(const YAML::Node& n, const std::string& origin, const std::string& key) {
  if (!n.IsScalar()) fail(origin, line_of(n), key + ": expected a positive integer");
  const std::string s = n.Scalar();
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || v <= 0 || v > 1'000'000) {
    fail(origin, line_of(n), key + ": expected a positive integer, found '" + s + "'");
  }
  return static_cast<int>(v);
}

// {rows, cols, data} (and dt for cv::FileStorage files): rows x cols values, every one finite.
// The caller checks the shape.
Matrix to_matrix(const YAML::Node& n, const std::string& origin, const std::string& key,
                 bool opencv) {
  if (!n.IsMap()) fail(origin, line_of(n), key + ": expected a map with rows, cols and data");
  for (const auto& kv : n) {
    const std::string k = kv.first.Scalar();
    if (k != "rows" && k != "cols" && k != "data" && !(opencv && k == "dt")) {
      fail(origin, line_of(kv.first),
           key + ": unknown key '" + k + "' (expected rows, cols, data)");
    }
  }
  for (const char* k : {"rows", "cols", "data"}) {
    if (!n[k]) fail(origin, line_of(n), key + ": missing key '" + k + "'");
  }
  Matrix m;
  m.rows = to_positive_int(n["rows"], origin, key + ".rows");
  m.cols = to_positive_int(n["cols"], origin, key + ".cols");
  const YAML::Node data = n["data"];
  if (!data.IsSequence()) fail(origin, line_of(data), key + ".data: expected a list of numbers");
  const std::size_t want = static_cast<std::size_t>(m.rows) * static_cast<std::size_t>(m.cols);
  if (data.size() != want) {
    fail(origin, line_of(data),
         key + ".data: expected " + std::to_string(want) +
             " values (rows x cols = " + std::to_string(m.rows) + "x" + std::to_string(m.cols) +
             "), found " + std::to_string(data.size()));
  }
  for (std::size_t i = 0; i < data.size(); ++i) {
    const std::string ki = key + ".data[" + std::to_string(i) + "]";
    const double v = to_double(data[i], origin, ki);
    if (!std::isfinite(v))
      fail(origin, line_of(data[i]), ki + " = " + data[i].Scalar() + ": must be finite");
    m.data.push_back(v);
  }
  return m;
}

void require_shape(const Matrix& m, int rows, int cols, const std::string& origin, int line,
                   const std::string& key) {
  if (m.rows != rows || m.cols != cols) {
    fail(origin, line,
         key + ": must be " + std::to_string(rows) + "x" + std::to_string(cols) + ", found " +
             std::to_string(m.rows) + "x" + std::to_string(m.cols));
  }
}

}  // namespace detail

namespace {
using detail::fail;
using detail::line_of;
using detail::Matrix;
using detail::require_shape;
using detail::to_matrix;
using detail::to_positive_int;

// Where each key was found (1-based line), to prefix semantic errors with file:line.
using KeyLines = std::map<std::string, int>;

template <std::size_t N>
std::array<double, N> to_array(const std::vector<double>& v) {
  std::array<double, N> a{};
  for (std::size_t i = 0; i < N; ++i) a[i] = v[i];
  return a;
}

int line_for(const KeyLines& lines, const std::string& key) {
  auto it = lines.find(key);
  return it == lines.end() ? 0 : it->second;
}

// The YAML key of each CameraModel field.
const char* key_of(detail::CameraField f) {
  switch (f) {
    case detail::CameraField::kWidth:
      return "image_width";
    case detail::CameraField::kHeight:
      return "image_height";
    case detail::CameraField::kDistortion:
      return "distortion_coefficients";
    case detail::CameraField::kK:
      return "camera_matrix";
    case detail::CameraField::kR:
      return "rectification_matrix";
    case detail::CameraField::kP:
      return "projection_matrix";
  }
  return "?";
}

// CameraModel::validate's rules, the first broken one reported under its key and line.
void validate_in_file(const CameraModel& c, const std::string& origin, const KeyLines& lines) {
  const auto problems = detail::camera_problems(c);
  if (problems.empty()) return;
  const auto& p = problems.front();
  const std::string key = key_of(p.field);
  fail(origin, line_for(lines, key), detail::format_problem(p, {key, "data", ".data"}));
}

}  // namespace

CameraModel parse_calibration(const std::string& yaml_text, const std::string& origin) {
  // cv::FileStorage writes "%YAML:1.0", which is not a valid YAML directive: blank it (keeping
  // the line count) and accept that layout's conventions (see below).
  std::string text = yaml_text;
  bool opencv = false;
  if (text.rfind("%YAML:", 0) == 0) {
    opencv = true;
    text[0] = '#';
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail(origin, e.mark.line >= 0 ? e.mark.line + 1 : 0, "invalid YAML: " + e.msg);
  }
  if (!root.IsMap())
    fail(origin, 0, "expected a map of calibration keys (image_width, camera_matrix, ...)");
  KeyLines lines;
  for (const auto& kv : root) lines[kv.first.Scalar()] = line_of(kv.first);
  auto get = [&](const char* key, bool required) -> YAML::Node {
    YAML::Node n = root[key];
    if (!n && required) fail(origin, 0, "missing key '" + std::string(key) + "'");
    return n;
  };

  CameraModel c;
  c.width_px = to_positive_int(get("image_width", true), origin, "image_width");
  c.height_px = to_positive_int(get("image_height", true), origin, "image_height");
  if (auto n = get("camera_name", false); n && !n.IsNull()) {
    if (!n.IsScalar()) fail(origin, line_of(n), "camera_name: expected a string");
    c.camera_name = n.Scalar();
  }
  const Matrix k = to_matrix(get("camera_matrix", true), origin, "camera_matrix", opencv);
  require_shape(k, 3, 3, origin, lines["camera_matrix"], "camera_matrix");
  c.k = to_array<9>(k.data);

  // ROS layout: every key required. cv::FileStorage layout (OpenCV's calibration sample): D may
  // be a column, the model follows from the count (4 = k1 k2 p1 p2, padded with k3 = 0), R
  // defaults to I and P to [K | 0].
  const Matrix d =
      to_matrix(get("distortion_coefficients", true), origin, "distortion_coefficients", opencv);
  if (d.rows != 1 && !(opencv && d.cols == 1)) {
    fail(origin, lines["distortion_coefficients"],
         "distortion_coefficients: must be 1xN, found " + std::to_string(d.rows) + "x" +
             std::to_string(d.cols));
  }
  std::string model_name;
  std::vector<double> coefficients = d.data;
  if (auto n = get("distortion_model", !opencv)) {
    if (!n.IsScalar()) fail(origin, line_of(n), "distortion_model: expected a string");
    model_name = n.Scalar();
  } else if (coefficients.size() == 4 || coefficients.size() == 5) {
    model_name = "plumb_bob";
    coefficients.resize(5, 0.0);
  } else if (coefficients.size() == 8) {
    model_name = "rational_polynomial";
  } else {
    fail(origin, lines["distortion_coefficients"],
         "distortion_coefficients: " + std::to_string(coefficients.size()) +
             " coefficients match no supported model (4 or 5: plumb_bob, 8: rational_polynomial)");
  }
  if (auto n = get("rectification_matrix", !opencv)) {
    const Matrix r = to_matrix(n, origin, "rectification_matrix", opencv);
    require_shape(r, 3, 3, origin, lines["rectification_matrix"], "rectification_matrix");
    c.r = to_array<9>(r.data);
  } else {
    c.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  }
  if (auto n = get("projection_matrix", !opencv)) {
    const Matrix p = to_matrix(n, origin, "projection_matrix", opencv);
    require_shape(p, 3, 4, origin, lines["projection_matrix"], "projection_matrix");
    c.p = to_array<12>(p.data);
  } else {
    c.p = {c.k[0], c.k[1], c.k[2], 0, c.k[3], c.k[4], c.k[5], 0, c.k[6], c.k[7], c.k[8], 0};
  }
  // The rules in CameraModel::validate's order: model and coefficient count first.
  const auto model = distortion_model_from_string(model_name);
  if (!model) {
    fail(origin, lines["distortion_model"],
         "distortion_model = '" + model_name +
             "': must be one of plumb_bob, rational_polynomial, equidistant");
  }
  const auto count = static_cast<std::size_t>(distortion_coefficient_count(*model));
  if (coefficients.size() != count) {
    fail(origin, lines["distortion_coefficients"],
         "distortion_coefficients: model " + model_name + " needs " + std::to_string(count) +
             " coefficients, found " + std::to_string(coefficients.size()));
  }
  c.set_distortion(*model, coefficients);
  validate_in_file(c, origin, lines);
  return c;
}

CameraModel load_calibration(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty()) throw CalibrationError("calibration file: no path given");
  if (!fs::exists(path, ec))
    throw CalibrationError("calibration file '" + path + "' does not exist");
  if (!fs::is_regular_file(path, ec))
    throw CalibrationError("calibration file '" + path + "' is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw CalibrationError("calibration file '" + path +
                           "' cannot be read: " + std::strerror(errno));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_calibration(ss.str(), path);
}

std::string calibration_to_yaml(const CameraModel& c) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  auto matrix = [&](const char* key, int rows, int cols, const double* v, std::size_t n) {
    e << YAML::Key << key << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "rows" << YAML::Value << rows;
    e << YAML::Key << "cols" << YAML::Value << cols;
    e << YAML::Key << "data" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (std::size_t i = 0; i < n; ++i) e << v[i];
    e << YAML::EndSeq << YAML::EndMap;
  };
  e << YAML::BeginMap;
  e << YAML::Key << "image_width" << YAML::Value << c.width_px;
  e << YAML::Key << "image_height" << YAML::Value << c.height_px;
  e << YAML::Key << "camera_name" << YAML::Value << YAML::DoubleQuoted << c.camera_name;
  matrix("camera_matrix", 3, 3, c.k.data(), c.k.size());
  const auto d = c.distortion();
  e << YAML::Key << "distortion_model" << YAML::Value << to_string(c.distortion_model);
  matrix("distortion_coefficients", 1, static_cast<int>(d.size()), d.data(), d.size());
  matrix("rectification_matrix", 3, 3, c.r.data(), c.r.size());
  matrix("projection_matrix", 3, 4, c.p.data(), c.p.size());
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace encircle::geometry
