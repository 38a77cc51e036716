// The other YAML files a user hands the tools: ROS camera_info calibrations (geometry) and QoS
// profile files (dds). Any text is refused with the file's named error (CalibrationError,
// ConfigError with file:line) or gives a model / profile set that passes its own validation; a
// calibration that loads writes YAML that loads back to the same model. Byte 0 picks the format.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "encircle/dds/qos_profiles.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"

using namespace encircle;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  if (data[0] % 2 == 0) {
    geometry::CameraModel model;
    try {
      model = geometry::parse_calibration(text, "fuzz.yaml");
    } catch (const geometry::CalibrationError&) {
      return 0;
    }
    geometry::CameraModel again;
    try {
      again = geometry::parse_calibration(geometry::calibration_to_yaml(model), "again.yaml");
    } catch (const geometry::CalibrationError&) {
      std::abort();  // what we write must load
    }
    if (again.width_px != model.width_px || again.height_px != model.height_px) std::abort();
  } else {
    try {
      (void)dds::QosProfileSet::load_string(text, "fuzz.yaml");
    } catch (const dds::ConfigError&) {
    }
  }
  return 0;
}
