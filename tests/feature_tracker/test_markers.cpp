// encircle::marker_detector: the AR-tag detector of its own (robot-side; feature_tracker sends the
// corners in distributed CoSLAM, coslam_core uses it on its image path).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "encircle/core/check.hpp"
#include "encircle/feature_tracker/markers.hpp"
#include "encircle/test/errors.hpp"

namespace encircle::feature_tracker {
namespace {

/// White 640×480 with DICT_4X4_50 marker `id` drawn `side` px wide at (x, y).
void draw(cv::Mat& img, int id, int x, int y, int side) {
  cv::Mat m;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), id, side, m, 1);
  m.copyTo(img(cv::Rect(x, y, side, side)));
}

TEST(MarkerDetector, CornersOfTwoMarkersInIdOrderGreyOrColour) {
  cv::Mat grey(480, 640, CV_8UC1, cv::Scalar(255));
  draw(grey, 9, 400, 60, 120);  // drawn first, reported second
  draw(grey, 3, 60, 250, 150);
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  for (const cv::Mat* img : {&grey, &bgr}) {
    const auto found = detect_markers(*img);
    ASSERT_EQ(found.size(), 2u);
    EXPECT_EQ(found[0].id, 3);
    EXPECT_EQ(found[1].id, 9);
    // Outer corners of the black square in the pixel-centre convention (cv::aruco order:
    // top-left, top-right, bottom-right, bottom-left).
    constexpr double kTol = 1.0;  // px
    EXPECT_NEAR(found[0].corners_px[0].x(), 59.5, kTol);
    EXPECT_NEAR(found[0].corners_px[0].y(), 249.5, kTol);
    EXPECT_NEAR(found[0].corners_px[1].x(), 209.5, kTol);
    EXPECT_NEAR(found[0].corners_px[3].y(), 399.5, kTol);
    EXPECT_NEAR(found[1].corners_px[2].x(), 519.5, kTol);
    EXPECT_NEAR(found[1].corners_px[2].y(), 179.5, kTol);
  }
  // A dictionary the tags are not in finds none of them.
  MarkerDetectorOptions other;
  other.dictionary = cv::aruco::DICT_6X6_250;
  EXPECT_TRUE(detect_markers(grey, other).empty());
}

TEST(MarkerDetector, BadInputIsRefusedByName) {
  using ::testing::HasSubstr;
  EXPECT_THAT(test::error_of<InvalidArgument>([] { detect_markers(cv::Mat()); }),
              HasSubstr("empty image"));
  const cv::Mat wide(48, 64, CV_16UC1, cv::Scalar(0));
  EXPECT_THAT(test::error_of<InvalidArgument>([&] { detect_markers(wide); }),
              HasSubstr("must be CV_8UC1 or CV_8UC3"));
  MarkerDetectorOptions o;
  o.dictionary = 21;
  const cv::Mat grey(48, 64, CV_8UC1, cv::Scalar(255));
  EXPECT_THAT(test::error_of<InvalidArgument>([&] { detect_markers(grey, o); }),
              HasSubstr("dictionary"));
}

}  // namespace
}  // namespace encircle::feature_tracker
