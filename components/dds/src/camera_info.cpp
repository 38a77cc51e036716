#include "encircle/dds/camera_info.hpp"

#include <algorithm>
#include <cstdint>

#include "encircle/core/check.hpp"
#include "encircle/dds/convert.hpp"

namespace encircle::dds {
namespace {

template <std::size_t N>
bool all_zero(const double (&a)[N]) {
  return std::all_of(a, a + N, [](double v) { return v == 0.0; });
}

// Image sizes above this are refused before the cast to int (the YAML reader's limit too).
constexpr std::uint32_t kMaxImageSidePx = 1'000'000;

}  // namespace

void to_camera_info(const geometry::CameraModel& model, ros_msg::CameraInfo& out) {
  out.width = static_cast<std::uint32_t>(model.width_px);
  out.height = static_cast<std::uint32_t>(model.height_px);
  set_string(out.distortion_model, geometry::to_string(model.distortion_model));
  assign_sequence(out.d, model.distortion());
  std::copy(model.k.begin(), model.k.end(), out.k);
  std::copy(model.r.begin(), model.r.end(), out.r);
  std::copy(model.p.begin(), model.p.end(), out.p);
  out.binning_x = out.binning_y = 1;
  out.roi = {};
}

geometry::CameraModel camera_model_from(const ros_msg::CameraInfo& info, const std::string& scope) {
  OptionChecker size(scope);
  size.le("width", info.width, kMaxImageSidePx).le("height", info.height, kMaxImageSidePx);
  size.throw_if_any();
  geometry::CameraModel m;
  m.width_px = static_cast<int>(info.width);
  m.height_px = static_cast<int>(info.height);
  const std::string_view model_name = view(info.distortion_model);
  const auto d = as_span(info.d);
  const auto model = model_name.empty() && d.empty()
                         ? std::optional(geometry::DistortionModel::kPlumbBob)
                         : geometry::distortion_model_from_string(model_name);
  if (!model) {
    throw InvalidArgument(scope + ".distortion_model = '" + std::string(model_name) +
                          "': must be one of plumb_bob, rational_polynomial, equidistant");
  }
  m.set_distortion(*model, d, scope);
  std::copy(info.k, info.k + 9, m.k.begin());
  if (all_zero(info.r)) {
    m.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  } else {
    std::copy(info.r, info.r + 9, m.r.begin());
  }
  if (all_zero(info.p)) {
    m.p = {m.k[0], m.k[1], m.k[2], 0, m.k[3], m.k[4], m.k[5], 0, m.k[6], m.k[7], m.k[8], 0};
  } else {
    std::copy(info.p, info.p + 12, m.p.begin());
  }
  m.validate(scope);
  return m;
}

}  // namespace encircle::dds
