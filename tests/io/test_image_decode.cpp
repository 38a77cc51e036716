// io/image_decode.hpp: the bindings' one decoder of CompressedImage bytes — pixels checked against
// OpenCV's own imdecode of the same bytes, each refusal by its kind with a reason naming the
// sizes, and a header-declared size refused before anything is decoded.
#include "encircle/io/image_decode.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

using namespace encircle::io;
using Bytes = std::vector<std::uint8_t>;

namespace {
cv::Mat frame(int w, int h) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(30, 90, 200));
  cv::circle(img, {w / 2, h / 2}, std::min(w, h) / 3, cv::Scalar(255, 255, 255), -1);
  return img;
}
Bytes encode(const std::string& ext, const cv::Mat& img) {
  Bytes out;
  EXPECT_TRUE(cv::imencode(ext, img, out));
  return out;
}
double max_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  double m = 0;
  cv::minMaxLoc(cv::abs(a - b), nullptr, &m);
  return m;
}
}  // namespace

TEST(ImageDecode, JpegAndPngDecodeAsOpenCvDecodesThem) {
  for (const std::string ext : {".jpg", ".png"}) {
    const Bytes b = encode(ext, frame(64, 48));
    for (const auto colour : {ImageColour::bgr, ImageColour::grey}) {
      const DecodedImage d = decode_compressed_image(b, {64, 48, 0}, colour);
      ASSERT_TRUE(d.ok()) << ext << ": " << d.why;
      EXPECT_TRUE(d.why.empty());
      const int flag = colour == ImageColour::grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR;
      const cv::Mat ref = cv::imdecode(b, flag);
      ASSERT_EQ(d.image.type(), ref.type()) << ext;
      ASSERT_EQ(d.image.size(), ref.size()) << ext;
      EXPECT_EQ(max_abs_diff(d.image, ref), 0.0) << ext;
    }
    // The feature tracker's rule: any size up to a largest side.
    EXPECT_TRUE(decode_compressed_image(b, {0, 0, 64}, ImageColour::grey).ok()) << ext;
  }
}

TEST(ImageDecode, AnotherSizeThanTheCalibrationsIsRefusedNamingBoth) {
  const Bytes b = encode(".jpg", frame(64, 48));
  const DecodedImage d = decode_compressed_image(b, {640, 480, 0});
  EXPECT_EQ(d.refusal, ImageRefusal::size_mismatch);
  EXPECT_TRUE(d.image.empty());
  EXPECT_NE(d.why.find("the jpeg declares 64x48, its camera_info says 640x480"), std::string::npos)
      << d.why;
  EXPECT_EQ(std::string(to_string(d.refusal)), "size_mismatch");
}

TEST(ImageDecode, AHeaderClaimingAHugeImageIsRefusedBeforeDecoding) {
  // 15 bytes: SOI and a start-of-frame claiming 65535 x 65535; no image data at all.
  const Bytes huge = {0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x0B, 8, 0xFF, 0xFF, 0xFF, 0xFF, 1, 1, 0x11, 0};
  const DecodedImage big = decode_compressed_image(huge, {0, 0, 8192});
  EXPECT_EQ(big.refusal, ImageRefusal::too_large);
  EXPECT_NE(big.why.find("declares 65535x65535, more than 8192 px a side"), std::string::npos)
      << big.why;
  EXPECT_EQ(decode_compressed_image(huge, {640, 480, 0}).refusal, ImageRefusal::size_mismatch);
  // The same header claiming 64x48 passes the size check and the decoder refuses it.
  Bytes small = huge;
  small[7] = 0x00, small[8] = 48, small[9] = 0x00, small[10] = 64;
  const DecodedImage d = decode_compressed_image(small, {64, 48, 0});
  EXPECT_EQ(d.refusal, ImageRefusal::undecodable);
  EXPECT_NE(d.why.find("15 bytes"), std::string::npos) << d.why;
}

TEST(ImageDecode, FormatsOtherThanJpegAndPngNeverReachADecoder) {
  // OpenCV would decode a BMP (and TIFF, WebP, PXM, ...); a camera stream only carries JPEG/PNG.
  const Bytes bmp = encode(".bmp", frame(64, 48));
  ASSERT_FALSE(cv::imdecode(bmp, cv::IMREAD_COLOR).empty());  // it is a real image
  const DecodedImage d = decode_compressed_image(bmp, {64, 48, 0});
  EXPECT_EQ(d.refusal, ImageRefusal::not_an_image);
  EXPECT_NE(d.why.find("not a JPEG or PNG"), std::string::npos) << d.why;
  EXPECT_EQ(decode_compressed_image(Bytes{}, {64, 48, 0}).refusal, ImageRefusal::not_an_image);
  EXPECT_EQ(decode_compressed_image(Bytes{1, 2, 3}, {0, 0, 8192}).refusal,
            ImageRefusal::not_an_image);
}
