#include "encircle/io/image_decode.hpp"

#include <opencv2/imgcodecs.hpp>

#include "encircle/io/image_header.hpp"

namespace encircle::io {

const char* to_string(ImageRefusal r) {
  switch (r) {
    case ImageRefusal::none:
      return "none";
    case ImageRefusal::not_an_image:
      return "not_an_image";
    case ImageRefusal::size_mismatch:
      return "size_mismatch";
    case ImageRefusal::too_large:
      return "too_large";
    case ImageRefusal::undecodable:
      return "undecodable";
  }
  return "?";
}

namespace {
std::string size_text(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

DecodedImage refused(ImageRefusal r, std::string why) {
  DecodedImage d;
  d.refusal = r;
  d.why = std::move(why);
  return d;
}
}  // namespace

DecodedImage decode_compressed_image(std::span<const std::uint8_t> bytes,
                                     const ImageExpectation& expect, ImageColour colour) {
  const std::string n = std::to_string(bytes.size()) + " bytes";
  std::string why;
  const auto declared = encoded_image_size(bytes, &why);
  if (!declared) return refused(ImageRefusal::not_an_image, n + ": " + why);
  const std::string decl =
      "the " + declared->format + " declares " + size_text(declared->width_px, declared->height_px);
  const bool exact = expect.width_px > 0 && expect.height_px > 0;
  if (exact && (declared->width_px != expect.width_px || declared->height_px != expect.height_px))
    return refused(ImageRefusal::size_mismatch, n + ": " + decl + ", its camera_info says " +
                                                    size_text(expect.width_px, expect.height_px));
  if (!exact &&
      (declared->width_px > expect.max_side_px || declared->height_px > expect.max_side_px))
    return refused(ImageRefusal::too_large, n + ": " + decl + ", more than " +
                                                std::to_string(expect.max_side_px) + " px a side");
  // imdecode takes a Mat header over the bytes; it only reads them.
  const cv::Mat wrapped(1, static_cast<int>(bytes.size()), CV_8UC1,
                        const_cast<std::uint8_t*>(bytes.data()));
  DecodedImage d;
  try {
    d.image = cv::imdecode(wrapped,
                           colour == ImageColour::grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {  // OpenCV 4.6 catches its decoders' errors; in case not
    return refused(ImageRefusal::undecodable, n + ": " + decl + ", the decoder threw: " + e.what());
  }
  if (d.image.empty())
    return refused(ImageRefusal::undecodable, n + ": " + decl + ", the decoder refused them");
  if (d.image.cols != declared->width_px || d.image.rows != declared->height_px)
    return refused(ImageRefusal::undecodable, n + ": " + decl + ", its pixels decode to " +
                                                  size_text(d.image.cols, d.image.rows));
  return d;
}

}  // namespace encircle::io
