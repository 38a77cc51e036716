// io/image_header.hpp: the size a JPEG or PNG declares, read without decoding — checked against
// OpenCV's encoder and decoder (an independent implementation of both formats) on synthetic and
// real images, and on every truncation and a set of hand-made damaged headers.
#include "encircle/io/image_header.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

using encircle::io::encoded_image_size;
using Bytes = std::vector<std::uint8_t>;

namespace {
Bytes encode(const std::string& ext, int w, int h, std::vector<int> params = {}) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(30, 90, 200));
  cv::circle(img, {w / 2, h / 2}, std::min(w, h) / 3, cv::Scalar(255, 255, 255), -1);
  std::vector<std::uint8_t> out;
  EXPECT_TRUE(cv::imencode(ext, img, out, params));
  return out;
}
}  // namespace

TEST(ImageHeader, SizesOfImagesOpenCvEncodes) {
  for (const auto& [w, h] :
       std::vector<std::pair<int, int>>{{640, 480}, {1, 1}, {33, 7}, {1920, 1080}}) {
    for (const std::string ext : {".jpg", ".png"}) {
      const Bytes b = encode(ext, w, h);
      std::string why;
      const auto s = encoded_image_size(b, &why);
      ASSERT_TRUE(s) << ext << " " << w << "x" << h << ": " << why;
      EXPECT_EQ(s->width_px, w);
      EXPECT_EQ(s->height_px, h);
      EXPECT_EQ(s->format, ext == ".jpg" ? "jpeg" : "png");
    }
  }
  // Progressive (SOF2) and optimised-Huffman JPEGs.
  for (const std::vector<int>& params :
       {std::vector<int>{cv::IMWRITE_JPEG_PROGRESSIVE, 1}, {cv::IMWRITE_JPEG_OPTIMIZE, 1}}) {
    const auto s = encoded_image_size(encode(".jpg", 320, 240, params));
    ASSERT_TRUE(s);
    EXPECT_EQ(s->width_px, 320);
    EXPECT_EQ(s->height_px, 240);
  }
}

TEST(ImageHeader, RealFilesAgreeWithOpenCvsDecoder) {
  const std::filesystem::path dir = "/usr/share/doc/opencv-doc/examples/data";
  if (!std::filesystem::is_directory(dir))
    GTEST_SKIP() << "opencv-doc not installed (" << dir << ")";
  int checked = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const auto ext = e.path().extension().string();
    if (ext != ".jpg" && ext != ".png") continue;
    const cv::Mat img = cv::imread(e.path().string(), cv::IMREAD_UNCHANGED);
    if (img.empty()) continue;
    std::vector<std::uint8_t> bytes(std::filesystem::file_size(e.path()));
    FILE* f = std::fopen(e.path().c_str(), "rb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(std::fread(bytes.data(), 1, bytes.size(), f), bytes.size());
    std::fclose(f);
    std::string why;
    const auto s = encoded_image_size(bytes, &why);
    ASSERT_TRUE(s) << e.path() << ": " << why;
    EXPECT_EQ(s->width_px, img.cols) << e.path();
    EXPECT_EQ(s->height_px, img.rows) << e.path();
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

TEST(ImageHeader, EveryTruncationIsRefusedOrStillRight) {
  for (const std::string ext : {".jpg", ".png"}) {
    const Bytes b = encode(ext, 64, 48);
    for (std::size_t n = 0; n < b.size(); ++n) {
      const Bytes cut(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
      std::string why;
      const auto s = encoded_image_size(cut, &why);
      if (s) {  // the header was complete: the size is the real one
        EXPECT_EQ(s->width_px, 64) << ext << " cut at " << n;
        EXPECT_EQ(s->height_px, 48) << ext << " cut at " << n;
      } else {
        EXPECT_FALSE(why.empty()) << ext << " cut at " << n;
      }
    }
  }
}

TEST(ImageHeader, DamagedHeadersAreNamed) {
  std::string why;
  EXPECT_FALSE(encoded_image_size(Bytes{}, &why));
  EXPECT_NE(why.find("not a JPEG or PNG (0 bytes)"), std::string::npos) << why;
  // SOI, then an APP0 segment whose length runs past the end.
  EXPECT_FALSE(encoded_image_size(Bytes{0xFF, 0xD8, 0xFF, 0xE0, 0x40, 0x00, 1, 2}, &why));
  EXPECT_NE(why.find("runs past the end"), std::string::npos) << why;
  // SOI, SOS before any frame header.
  EXPECT_FALSE(encoded_image_size(Bytes{0xFF, 0xD8, 0xFF, 0xDA, 0x00, 0x02}, &why));
  EXPECT_NE(why.find("no frame header before marker FFDA"), std::string::npos) << why;
  // A frame header declaring 0 lines.
  EXPECT_FALSE(encoded_image_size(
      Bytes{0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x0B, 8, 0x00, 0x00, 0x02, 0x80, 1, 1, 0x11, 0}, &why));
  EXPECT_NE(why.find("declares a 640 x 0 image"), std::string::npos) << why;
  // A huge declared size is reported as declared: the caller compares it with the calibration.
  const auto huge = encoded_image_size(
      Bytes{0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x0B, 8, 0xFF, 0xFF, 0xFF, 0xFF, 1, 1, 0x11, 0});
  ASSERT_TRUE(huge);
  EXPECT_EQ(huge->width_px, 65535);
  // PNG with another chunk first.
  Bytes png = encode(".png", 8, 8);
  png[12] = 'X';
  EXPECT_FALSE(encoded_image_size(png, &why));
  EXPECT_NE(why.find("IHDR missing"), std::string::npos) << why;
}
