#include "encircle/feature_tracker/detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

namespace encircle::feature_tracker {

namespace {

// Fixed stripe count: the merge order, and so the result, never depends on the thread count.
constexpr int kFastStripes = 4;
// FAST reads a radius-3 circle and NMS compares with the 8 neighbours' scores: a corner at a
// stripe's edge needs 3 + 1 rows beyond it.
constexpr int kFastApron = 4;

}  // namespace

void detect_fast(const cv::Mat& gray, cv::Rect region, int threshold, bool nonmax_suppression,
                 std::vector<cv::KeyPoint>& corners) {
  corners.clear();
  CV_Assert(gray.type() == CV_8UC1);
  region &= cv::Rect(0, 0, gray.cols, gray.rows);
  if (region.width <= 0 || region.height <= 0) return;
  std::array<std::vector<cv::KeyPoint>, kFastStripes> parts;
  const int x0 = std::max(region.x - kFastApron, 0);
  const int x1 = std::min(region.x + region.width + kFastApron, gray.cols);
  cv::parallel_for_(cv::Range(0, kFastStripes), [&](const cv::Range& r) {
    for (int s = r.start; s < r.end; ++s) {
      const int ys = region.y + region.height * s / kFastStripes;
      const int ye = region.y + region.height * (s + 1) / kFastStripes;
      if (ye <= ys) continue;
      const int y0 = std::max(ys - kFastApron, 0);
      const int y1 = std::min(ye + kFastApron, gray.rows);
      std::vector<cv::KeyPoint> kps;
      cv::FAST(gray(cv::Rect(x0, y0, x1 - x0, y1 - y0)), kps, threshold, nonmax_suppression);
      auto& out = parts[static_cast<std::size_t>(s)];
      out.reserve(kps.size());
      for (auto& kp : kps) {
        kp.pt.x += static_cast<float>(x0);
        kp.pt.y += static_cast<float>(y0);
        const int x = cvRound(kp.pt.x), y = cvRound(kp.pt.y);
        if (y >= ys && y < ye && x >= region.x && x < region.x + region.width) out.push_back(kp);
      }
    }
  });
  std::size_t n = 0;
  for (const auto& p : parts) n += p.size();
  corners.reserve(n);
  for (const auto& p : parts) corners.insert(corners.end(), p.begin(), p.end());
}

int BucketGrid::cell_of(cv::Point2f p) const {
  const int w = std::max(image_size.width, 1), h = std::max(image_size.height, 1);
  int cx =
      static_cast<int>(std::floor((p.x + 0.5f) * static_cast<float>(cols) / static_cast<float>(w)));
  int cy =
      static_cast<int>(std::floor((p.y + 0.5f) * static_cast<float>(rows) / static_cast<float>(h)));
  cx = std::clamp(cx, 0, cols - 1);
  cy = std::clamp(cy, 0, rows - 1);
  return cy * cols + cx;
}

std::vector<cv::Point2f> select_corners(const std::vector<cv::KeyPoint>& candidates,
                                        const std::vector<cv::Point2f>& existing,
                                        const SelectionParams& params, int wanted, cv::Mat& mask) {
  std::vector<cv::Point2f> accepted;
  if (wanted <= 0 || candidates.empty()) return accepted;
  const cv::Size size = params.grid.image_size;
  const int ncells = params.grid.num_cells();
  const bool use_distance = params.min_distance_px > 0.0;
  // A disc of radius r covers the points closer than min_distance (rasterised).
  const int radius =
      use_distance ? std::max(static_cast<int>(std::ceil(params.min_distance_px)) - 1, 0) : 0;
  if (use_distance) {
    mask.create(size, CV_8UC1);
    mask.setTo(255);
  }
  auto block = [&](cv::Point2f p) {
    if (use_distance)
      cv::circle(mask, cv::Point(cvRound(p.x), cvRound(p.y)), radius, cv::Scalar(0), cv::FILLED);
  };

  std::vector<int> count(static_cast<std::size_t>(ncells), 0);
  for (const auto& p : existing) {
    ++count[static_cast<std::size_t>(params.grid.cell_of(p))];  // clamped into the grid
    block(p);
  }

  // Bucket the admissible candidates, strongest first within a cell.
  const int b = params.border_px;
  std::vector<std::vector<const cv::KeyPoint*>> cells(static_cast<std::size_t>(ncells));
  for (const auto& kp : candidates) {
    const int x = cvRound(kp.pt.x), y = cvRound(kp.pt.y);
    if (x < b || y < b || x >= size.width - b || y >= size.height - b) continue;
    if (use_distance && mask.at<std::uint8_t>(y, x) == 0) continue;
    cells[static_cast<std::size_t>(params.grid.cell_of(kp.pt))].push_back(&kp);
  }
  for (auto& c : cells) {
    std::sort(c.begin(), c.end(), [](const cv::KeyPoint* a, const cv::KeyPoint* k) {
      if (a->response != k->response) return a->response > k->response;
      if (a->pt.y != k->pt.y) return a->pt.y < k->pt.y;
      return a->pt.x < k->pt.x;
    });
  }

  // Rounds: in round L every cell holding at most L points takes its best admissible candidate.
  std::vector<std::size_t> cursor(static_cast<std::size_t>(ncells), 0);
  for (int level = 0; level < params.max_per_cell; ++level) {
    bool any_left = false;
    for (int c = 0; c < ncells; ++c) {
      const auto ci = static_cast<std::size_t>(c);
      auto& list = cells[ci];
      if (cursor[ci] >= list.size()) continue;
      any_left = true;
      if (count[ci] > level || count[ci] >= params.max_per_cell) continue;
      while (cursor[ci] < list.size()) {
        const cv::KeyPoint* kp = list[cursor[ci]++];
        const int x = cvRound(kp->pt.x), y = cvRound(kp->pt.y);
        if (use_distance && mask.at<std::uint8_t>(y, x) == 0) continue;
        accepted.push_back(kp->pt);
        ++count[ci];
        block(kp->pt);
        break;
      }
      if (static_cast<int>(accepted.size()) >= wanted) return accepted;
    }
    if (!any_left) break;
  }
  return accepted;
}

}  // namespace encircle::feature_tracker
