// Target detection in a rectified stereo pair (seed 001 §8; detector.hpp).
#include "encircle/stereo_target/detector.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <map>
#include <numeric>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "encircle/core/check.hpp"

namespace encircle::stereo_target {

namespace {

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

struct NamedDictionary {
  const char* name;
  int id;
};
constexpr NamedDictionary kDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
    {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
    {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
    {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
    {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
    {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
    {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
};

// Marker ids a dictionary holds.
int dictionary_size(int id) {
  return cv::aruco::getPredefinedDictionary(id)->bytesList.rows;
}

// Intersection of the lines a–c and b–d (the diagonals of a quadrilateral a b c d).
Eigen::Vector2d diagonal_intersection(const cv::Point2f& a, const cv::Point2f& b,
                                      const cv::Point2f& c, const cv::Point2f& d) {
  const Eigen::Vector3d pa(a.x, a.y, 1.0), pb(b.x, b.y, 1.0), pc(c.x, c.y, 1.0), pd(d.x, d.y, 1.0);
  const Eigen::Vector3d x = pa.cross(pc).cross(pb.cross(pd));
  if (std::abs(x.z()) < 1e-12) {  // degenerate: parallel diagonals, fall back to the mean
    return 0.25 * (pa + pb + pc + pd).head<2>();
  }
  return x.head<2>() / x.z();
}

}  // namespace

int aruco_dictionary_id(const std::string& name) {
  for (const auto& d : kDictionaries) {
    if (name == d.name) return d.id;
  }
  return -1;
}

void DetectorOptions::validate(const std::string& scope) const {
  OptionChecker c(scope);
  c.ge("min_area_px", min_area_px, 1);
  c.gt("min_radius_px", min_radius_px, 0.0);
  c.gt("max_radius_px", max_radius_px, bound(min_radius_px, "min_radius_px"));
  c.ge("hough_dp", hough_dp, 1.0);
  c.gt("hough_canny_high", hough_canny_high, 0.0);
  c.in("hough_perfectness", hough_perfectness, 0.01, 1.0);
  c.gt("max_centre_offset", max_centre_offset, 0.0);
  c.gt("radius_tolerance", radius_tolerance, 1.0);
  c.ge("max_blobs_per_colour", max_blobs_per_colour, 1);
  c.gt("marker_side_m", marker_side_m, 0.0);
  c.gt("marker_min_side_px", marker_min_side_px, 0.0);
  c.ge("marker_search_margin_px", marker_search_margin_px, 0.0);
  c.ge("marker_threshold_window_min_px", marker_threshold_window_min_px, 3);
  c.ge("marker_threshold_window_max_px", marker_threshold_window_max_px,
       marker_threshold_window_min_px);
  c.ge("marker_threshold_window_step_px", marker_threshold_window_step_px, 1);
  c.ge("row_tolerance_px", row_tolerance_px, 0.0);
  c.ge("min_disparity_px", min_disparity_px, 0.0);
  c.gt("max_disparity_px", max_disparity_px, bound(min_disparity_px, "min_disparity_px"));
  const int dict = aruco_dictionary_id(marker_dictionary);
  c.require(dict >= 0, "marker_dictionary",
            "must name a cv::aruco predefined dictionary (e.g. DICT_4X4_50)",
            "not \"" + marker_dictionary + "\"");
  if (dict >= 0) {
    const int n = dictionary_size(dict);
    for (std::size_t i = 0; i < marker_ids.size(); ++i) {
      c.require(marker_ids[i] >= 0 && marker_ids[i] < n, "marker_ids",
                "each must be an id of marker_dictionary",
                "element " + std::to_string(i) + " = " + std::to_string(marker_ids[i]) + ": " +
                    marker_dictionary + " holds ids 0.." + std::to_string(n - 1));
    }
  }
  std::map<std::string, std::size_t> seen;
  for (std::size_t i = 0; i < balls.size(); ++i) {
    const auto& b = balls[i];
    const std::string f = "balls[" + std::to_string(i) + "]";
    c.require(!b.id.empty(), (f + ".id").c_str(), "must not be empty");
    if (!b.id.empty()) {
      const auto [it, fresh] = seen.emplace(b.id, i);
      c.require(fresh, (f + ".id").c_str(), "must differ from every other ball's id",
                "\"" + b.id + "\" is also balls[" + std::to_string(it->second) + "].id");
    }
    c.require(b.id.rfind("aruco/", 0) != 0, (f + ".id").c_str(), "\"aruco/...\" names markers");
    const auto& h = b.hsv;
    c.require(h.hue_low >= 0 && h.hue_low <= 180 && h.hue_high >= 0 && h.hue_high <= 180,
              (f + ".hsv").c_str(), "hue must be in [0, 180]");
    c.require(
        h.saturation_low >= 0 && h.saturation_high <= 255 && h.saturation_low <= h.saturation_high,
        (f + ".hsv").c_str(), "saturation must be a range within [0, 255]");
    c.require(h.value_low >= 0 && h.value_high <= 255 && h.value_low <= h.value_high,
              (f + ".hsv").c_str(), "value must be a range within [0, 255]");
    c.require(std::isfinite(b.diameter_m) && b.diameter_m > 0, (f + ".diameter_m").c_str(),
              "must be > 0");
  }
  c.throw_if_any();
}

StereoDetector::StereoDetector(DetectorOptions options) : options_(std::move(options)) {
  options_.validate();
  dictionary_ = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(options_.marker_dictionary));
  aruco_params_ = cv::aruco::DetectorParameters::create();
  // Corners are refined per marker below, with a window scaled to the marker's cells.
  aruco_params_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
  aruco_params_->adaptiveThreshWinSizeMin = options_.marker_threshold_window_min_px;
  aruco_params_->adaptiveThreshWinSizeMax = options_.marker_threshold_window_max_px;
  aruco_params_->adaptiveThreshWinSizeStep = options_.marker_threshold_window_step_px;
}

StereoDetector::~StereoDetector() = default;

bool StereoDetector::find_ball(const cv::Mat& hsv, int row0, const BallTarget& ball,
                               const PrincipalPoint& pp, double expect_row, double row_tol,
                               double expect_col_max, ImageDetection& out) {
  const auto& h = ball.hsv;
  if (h.hue_low <= h.hue_high) {
    cv::inRange(hsv, cv::Scalar(h.hue_low, h.saturation_low, h.value_low),
                cv::Scalar(h.hue_high, h.saturation_high, h.value_high), mask_);
  } else {  // wraps through 0 (red)
    cv::inRange(hsv, cv::Scalar(h.hue_low, h.saturation_low, h.value_low),
                cv::Scalar(180.0, h.saturation_high, h.value_high), mask_);
    cv::inRange(hsv, cv::Scalar(0.0, h.saturation_low, h.value_low),
                cv::Scalar(h.hue_high, h.saturation_high, h.value_high), mask2_);
    cv::bitwise_or(mask_, mask2_, mask_);
  }
  // The blobs: the outer boundaries of the mask's components (cv::findContours, RETR_CCOMP: a
  // component inside another's hole is still top level), each labelled exactly in its own
  // bounding box. A full-image connected-components pass is 2 ms per colour at 640×480, and
  // over the mask's bounding box still 0.3–1.5 ms in the textured room, where stray JPEG pixels
  // of the colour spread that box over most of the image; the contour scan skips background.
  const cv::Rect box = cv::boundingRect(mask_);
  if (box.area() == 0) return false;
  contours_.clear();
  hierarchy_.clear();
  cv::findContours(mask_(box), contours_, hierarchy_, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
  struct Candidate {
    cv::Rect rect;   // the blob's bounding box, in `box`
    cv::Mat labels;  // connected components of rect
    int label = 0;   // the blob's
    int area = 0;
    cv::Point
        first;  // its first pixel in raster order (the tie-break: connected components' order)
  };
  std::vector<Candidate> cands;
  for (std::size_t k = 0; k < contours_.size(); ++k) {
    if (hierarchy_[k][3] >= 0) continue;  // a hole's boundary
    const cv::Rect rect = cv::boundingRect(contours_[k]);
    if (rect.area() < options_.min_area_px) continue;  // cannot hold min_area_px pixels
    Candidate cand;
    cand.rect = rect;
    const int n = cv::connectedComponentsWithStats(mask_(box)(rect), cand.labels, stats_,
                                                   centroids_, 8, CV_32S);
    // The outer boundary starts at the component's top-left pixel (findContours' raster scan).
    cand.first = contours_[k][0];
    cand.label = cand.labels.at<int>(cand.first.y - rect.y, cand.first.x - rect.x);
    if (cand.label <= 0 || cand.label >= n) continue;
    cand.area = stats_.at<int>(cand.label, cv::CC_STAT_AREA);
    if (cand.area < options_.min_area_px) continue;
    const double cy = centroids_.at<double>(cand.label, 1) + rect.y + row0 + box.y;
    const double cx = centroids_.at<double>(cand.label, 0) + rect.x + box.x;
    const double r_eq = std::sqrt(cand.area / CV_PI);
    if (r_eq < 0.5 * options_.min_radius_px || r_eq > options_.max_radius_px) continue;
    // Row constraint (right image): the centroid within the tolerance plus the perspective shift.
    if (std::isfinite(expect_row) && std::abs(cy - expect_row) > row_tol + 0.5 + 0.1 * r_eq)
      continue;
    if (cx > expect_col_max + 0.5 + 0.1 * r_eq) continue;
    cands.push_back(std::move(cand));
  }
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
    if (a.area != b.area) return a.area > b.area;
    return a.first.y != b.first.y ? a.first.y < b.first.y : a.first.x < b.first.x;
  });
  if (cands.size() > static_cast<std::size_t>(options_.max_blobs_per_colour)) {
    cands.resize(static_cast<std::size_t>(options_.max_blobs_per_colour));
  }
  for (const auto& cand : cands) {
    const int x0 = cand.rect.x, y0 = cand.rect.y, w = cand.rect.width, hh = cand.rect.height;
    const int pad = 4 + static_cast<int>(std::sqrt(cand.area / CV_PI));
    // The blob with `pad` px of background all round (also where it touches the box's edge).
    const cv::Rect want(x0 - pad, y0 - pad, w + 2 * pad, hh + 2 * pad);
    cv::Mat blob = cv::Mat::zeros(want.size(), CV_8UC1);
    cv::Mat part = (cand.labels == cand.label);  // 8U 0/255, the blob's pixels only
    part.copyTo(blob(cv::Rect(pad, pad, w, hh)));
    const double r_eq = std::sqrt(cand.area / CV_PI);
    const cv::Moments m = cv::moments(blob, true);
    if (m.m00 <= 0.0) continue;
    const double bx = m.m10 / m.m00, by = m.m01 / m.m00;
    // Hough verification (seed 001 §8) where the blob is large enough for a circle to be
    // measured; small blobs must be compact (the disc's fill of its bounding box is π/4).
    if (r_eq >= 3.0) {
      cv::GaussianBlur(blob, blob, cv::Size(3, 3), 0.0);
      // Classic HOUGH_GRADIENT: HOUGH_GRADIENT_ALT finds no circle in blobs under ~15 px across.
      // The centre needs hough_perfectness of a perfect circle's 2πr edge votes.
      const double votes = std::max(4.0, options_.hough_perfectness * 2.0 * CV_PI * r_eq);
      const double dp = r_eq < 10.0 ? options_.hough_dp : 2.0 * options_.hough_dp;
      std::vector<cv::Vec3f> circles;
      const auto verified = [&](const cv::Mat& img, double dx, double dy) {
        cv::HoughCircles(img, circles, cv::HOUGH_GRADIENT, dp, std::max(2.0, r_eq),
                         options_.hough_canny_high, votes,
                         static_cast<int>(std::floor(
                             std::max(options_.min_radius_px, r_eq / options_.radius_tolerance))),
                         static_cast<int>(std::ceil(
                             std::min(options_.max_radius_px, r_eq * options_.radius_tolerance))));
        for (const auto& c : circles) {
          const double off = std::hypot(c[0] - dx - bx, c[1] - dy - by);
          if (off <= options_.max_centre_offset * r_eq &&
              c[2] >= r_eq / options_.radius_tolerance &&
              c[2] <= r_eq * options_.radius_tolerance) {
            return true;
          }
        }
        return false;
      };
      // A disc centred between accumulator cells splits its votes between them and can miss the
      // threshold in both: raw 9 px-radius discs at sub-pixel phases failed 7 of 80 (a blob
      // missed, not a wrong centre). So a blob that fails is tried once more with the grid
      // moved by half a cell (the blob shifted by dp/2 in x and y); the cost is paid only then.
      bool ok = verified(blob, 0.0, 0.0);
      if (!ok) {
        const double half = 0.5 * dp;
        const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, half, 0, 1, half);
        cv::warpAffine(blob, shifted_, shift, blob.size(), cv::INTER_LINEAR);
        ok = verified(shifted_, half, half);
      }
      if (!ok) continue;
    } else {
      const double fill = cand.area / static_cast<double>(w * hh);
      const double aspect = static_cast<double>(std::max(w, hh)) / std::min(w, hh);
      if (fill < 0.55 || aspect > 1.6) continue;
    }
    // Centre: the blob's centroid (OpenCV pixel centres), corrected for perspective.
    Eigen::Vector2d c(bx + want.x + box.x, by + want.y + box.y + row0);
    if (options_.perspective_correction) {
      const Eigen::Vector2d rel(c.x() - pp.cx_px, c.y() - pp.cy_px);
      const double rho = rel.norm();
      if (rho > 1e-6) {
        const Eigen::Vector2d u = rel / rho;
        Eigen::Matrix2d cov;
        cov << m.mu20 / m.m00, m.mu11 / m.m00, m.mu11 / m.m00, m.mu02 / m.m00;
        const double a = 2.0 * std::sqrt(std::max(0.0, u.dot(cov * u)));
        const double t = 0.5 * (std::atan((rho - a) / pp.f_px) + std::atan((rho + a) / pp.f_px));
        const Eigen::Vector2d corrected = u * (pp.f_px * std::tan(t));
        c = Eigen::Vector2d(pp.cx_px, pp.cy_px) + corrected;
      }
    }
    if (std::isfinite(expect_row) && std::abs(c.y() - expect_row) > row_tol) continue;
    if (c.x() > expect_col_max) continue;
    out.id = ball.id;
    out.kind = stereo::TargetKind::kBall;
    out.uv_px = c;
    out.size_px = 2.0 * r_eq;
    return true;
  }
  return false;
}

std::vector<ImageDetection> StereoDetector::find_markers(const cv::Mat& bgr, cv::Rect roi) {
  std::vector<ImageDetection> out;
  roi &= cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (roi.area() <= 0) return out;
  cv::cvtColor(bgr(roi), grey_, cv::COLOR_BGR2GRAY);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  aruco_params_->minMarkerPerimeterRate =
      std::min(4.0, 4.0 * options_.marker_min_side_px / std::max(grey_.cols, grey_.rows));
  cv::aruco::detectMarkers(grey_, dictionary_, corners, ids, aruco_params_);
  const int cells = dictionary_->markerSize + 2;  // the bits and the black border
  for (std::size_t i = 0; i < ids.size(); ++i) {
    auto& q = corners[i];
    // Sub-pixel corners (cv::cornerSubPix, what CORNER_REFINE_SUBPIX does) with a half-window of
    // half a cell, 2–5 px: the fixed 5 px window reaches the inner bits' edges on markers under
    // ~60 px and pulls the corner (measured on rendered pairs: 0.53 px RMS at 34 px per side, 0.08
    // px with this).
    double side0 = 0.0;
    for (int k = 0; k < 4; ++k) {
      side0 += cv::norm(q[static_cast<std::size_t>(k)] - q[static_cast<std::size_t>((k + 1) % 4)]);
    }
    const int win = std::clamp(static_cast<int>(std::lround(0.5 * side0 / 4.0 / cells)), 2, 5);
    cv::cornerSubPix(
        grey_, q, cv::Size(win, win), cv::Size(-1, -1),
        cv::TermCriteria(cv::TermCriteria::MAX_ITER | cv::TermCriteria::EPS, 30, 0.01));
    for (auto& p : q) p += cv::Point2f(static_cast<float>(roi.x), static_cast<float>(roi.y));
    ImageDetection d;
    d.id = "aruco/" + std::to_string(ids[i]);
    d.kind = stereo::TargetKind::kMarker;
    d.uv_px = diagonal_intersection(q[0], q[1], q[2], q[3]);
    double side = 0.0;
    for (int k = 0; k < 4; ++k)
      side += cv::norm(q[static_cast<std::size_t>(k)] - q[static_cast<std::size_t>((k + 1) % 4)]);
    d.size_px = side / 4.0;
    out.push_back(d);
  }
  return out;
}

std::vector<ImageDetection> StereoDetector::detect_image(const cv::Mat& bgr,
                                                         const PrincipalPoint& pp) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw InvalidArgument("stereo_target: expected a BGR8 image");
  std::vector<ImageDetection> out;
  if (!options_.balls.empty()) cv::cvtColor(bgr, hsv_, cv::COLOR_BGR2HSV);
  for (const auto& b : options_.balls) {
    ImageDetection d;
    if (find_ball(hsv_, 0, b, pp, NAN, 0.0, INFINITY, d)) out.push_back(d);
  }
  if (options_.markers) {
    for (auto& m : find_markers(bgr, cv::Rect(0, 0, bgr.cols, bgr.rows)))
      out.push_back(std::move(m));
  }
  return out;
}

PairResult StereoDetector::detect(const cv::Mat& left, const cv::Mat& right,
                                  const PrincipalPoint& pp) {
  const double t0 = thread_cpu_ms();
  if (left.empty() || right.empty() || left.type() != CV_8UC3 || right.type() != CV_8UC3 ||
      left.size() != right.size()) {
    throw InvalidArgument("stereo_target: the pair must be two BGR8 images of the same size");
  }
  PairResult r;
  const double tol = options_.row_tolerance_px;
  // Balls: whole left image, then the left detection's rows in the right image.
  if (!options_.balls.empty()) cv::cvtColor(left, hsv_, cv::COLOR_BGR2HSV);
  std::vector<ImageDetection> left_balls(options_.balls.size());
  std::vector<bool> found(options_.balls.size(), false);
  for (std::size_t i = 0; i < options_.balls.size(); ++i) {
    found[i] = find_ball(hsv_, 0, options_.balls[i], pp, NAN, 0.0, INFINITY, left_balls[i]);
  }
  for (std::size_t i = 0; i < options_.balls.size(); ++i) {
    if (!found[i]) {
      r.not_detected.push_back(options_.balls[i].id);
      continue;
    }
    const auto& l = left_balls[i];
    const double half = 0.5 * l.size_px;
    const int row0 =
        std::clamp(static_cast<int>(std::floor(l.uv_px.y() - half - tol - 4.0)), 0, right.rows);
    const int row1 =
        std::clamp(static_cast<int>(std::ceil(l.uv_px.y() + half + tol + 5.0)), 0, right.rows);
    ImageDetection rd;
    bool ok = false;
    if (row1 > row0) {
      cv::cvtColor(right.rowRange(row0, row1), hsv_band_, cv::COLOR_BGR2HSV);
      ok = find_ball(hsv_band_, row0, options_.balls[i], pp, l.uv_px.y(), tol,
                     l.uv_px.x() - options_.min_disparity_px, rd);
    }
    if (ok && l.uv_px.x() - rd.uv_px.x() <= options_.max_disparity_px) {
      r.matched.push_back({l.id, l.kind, l.uv_px, rd.uv_px, l.size_px});
    } else {
      ++r.unmatched;
      r.not_detected.push_back(l.id);
    }
  }
  // Markers: in the left image around where they were in the previous pair when every expected
  // marker is found there, else in the whole left image; then on the rows the left markers span
  // in the right image.
  if (options_.markers) {
    const auto expected = [&](const std::string& id) {
      return options_.marker_ids.empty() ||
             std::any_of(options_.marker_ids.begin(), options_.marker_ids.end(),
                         [&](int k) { return id == "aruco/" + std::to_string(k); });
    };
    const auto all_expected_found = [&](const std::vector<ImageDetection>& dets) {
      if (options_.marker_ids.empty()) return false;  // any id: nothing says the search is done
      return std::all_of(options_.marker_ids.begin(), options_.marker_ids.end(), [&](int k) {
        const std::string id = "aruco/" + std::to_string(k);
        return std::any_of(dets.begin(), dets.end(),
                           [&](const ImageDetection& d) { return d.id == id; });
      });
    };
    std::vector<ImageDetection> left_markers;
    bool found_in_roi = false;
    if (marker_roi_ && marker_roi_size_ == left.size()) {
      left_markers = find_markers(left, *marker_roi_);
      found_in_roi = all_expected_found(left_markers);
    }
    if (!found_in_roi) left_markers = find_markers(left, cv::Rect(0, 0, left.cols, left.rows));
    r.markers_searched_near_previous = found_in_roi;
    marker_roi_.reset();
    if (options_.marker_search_margin_px > 0 && all_expected_found(left_markers)) {
      double u0 = INFINITY, u1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY;
      for (const auto& m : left_markers) {
        if (!expected(m.id)) continue;
        const double reach = m.size_px + options_.marker_search_margin_px;
        u0 = std::min(u0, m.uv_px.x() - reach), u1 = std::max(u1, m.uv_px.x() + reach);
        v0 = std::min(v0, m.uv_px.y() - reach), v1 = std::max(v1, m.uv_px.y() + reach);
      }
      const int x0 = static_cast<int>(std::floor(u0)), y0 = static_cast<int>(std::floor(v0));
      marker_roi_ = cv::Rect(x0, y0, static_cast<int>(std::ceil(u1)) - x0 + 1,
                             static_cast<int>(std::ceil(v1)) - y0 + 1) &
                    cv::Rect(0, 0, left.cols, left.rows);
      marker_roi_size_ = left.size();
    }
    std::vector<ImageDetection> right_markers;
    if (!left_markers.empty()) {
      double lo = INFINITY, hi = -INFINITY;
      for (const auto& m : left_markers) {
        lo = std::min(lo, m.uv_px.y() - m.size_px);
        hi = std::max(hi, m.uv_px.y() + m.size_px);
      }
      const int row0 = std::clamp(static_cast<int>(std::floor(lo - tol - 8.0)), 0, right.rows);
      const int row1 = std::clamp(static_cast<int>(std::ceil(hi + tol + 8.0)), 0, right.rows);
      right_markers = find_markers(right, cv::Rect(0, row0, right.cols, row1 - row0));
    }
    std::vector<bool> used(right_markers.size(), false);
    std::vector<std::string> matched_ids;
    for (const auto& l : left_markers) {
      int best = -1;
      double best_dy = INFINITY;
      for (std::size_t j = 0; j < right_markers.size(); ++j) {
        const auto& rm = right_markers[j];
        const double dy = std::abs(rm.uv_px.y() - l.uv_px.y());
        const double d = l.uv_px.x() - rm.uv_px.x();
        if (used[j] || rm.id != l.id || dy > tol || d <= options_.min_disparity_px ||
            d > options_.max_disparity_px) {
          continue;
        }
        if (dy < best_dy) {
          best_dy = dy;
          best = static_cast<int>(j);
        }
      }
      if (best < 0) {
        ++r.unmatched;
        continue;
      }
      used[static_cast<std::size_t>(best)] = true;
      if (!expected(l.id)) continue;  // a marker of the dictionary that is not one of ours
      r.matched.push_back(
          {l.id, l.kind, l.uv_px, right_markers[static_cast<std::size_t>(best)].uv_px, l.size_px});
      matched_ids.push_back(l.id);
    }
    for (std::size_t j = 0; j < right_markers.size(); ++j) {
      if (!used[j]) ++r.unmatched;
    }
    for (int id : options_.marker_ids) {
      const std::string name = "aruco/" + std::to_string(id);
      if (std::find(matched_ids.begin(), matched_ids.end(), name) == matched_ids.end()) {
        r.not_detected.push_back(name);
      }
    }
  }
  r.processing_ms = thread_cpu_ms() - t0;
  return r;
}

}  // namespace encircle::stereo_target
