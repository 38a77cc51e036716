#include "encircle/feature_tracker/markers.hpp"

#include <algorithm>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "encircle/core/check.hpp"

namespace encircle::feature_tracker {

void MarkerDetectorOptions::validate() const {
  OptionChecker c("coslam.markers");
  c.in("dictionary", dictionary, 0, 20);
  c.throw_if_any();
}

std::vector<MarkerObservation> detect_markers(const cv::Mat& image,
                                              const MarkerDetectorOptions& options) {
  options.validate();
  if (image.empty()) throw InvalidArgument("coslam.detect_markers: empty image");
  cv::Mat grey;
  if (image.type() == CV_8UC1) {
    grey = image;
  } else if (image.type() == CV_8UC3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    throw InvalidArgument("coslam.detect_markers: image type " + std::to_string(image.type()) +
                          ": must be CV_8UC1 or CV_8UC3");
  }
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(options.dictionary);
  const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  if (options.subpixel_corners) params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey, dict, corners, ids, params);
  std::vector<MarkerObservation> out;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    MarkerObservation m;
    m.id = ids[i];
    for (std::size_t k = 0; k < 4; ++k)
      m.corners_px[k] = Eigen::Vector2d(corners[i][k].x, corners[i][k].y);
    out.push_back(m);
  }
  std::sort(out.begin(), out.end(),
            [](const MarkerObservation& a, const MarkerObservation& b) { return a.id < b.id; });
  return out;
}

}  // namespace encircle::feature_tracker
