#include "encircle/tracker_eval/bandwidth.hpp"

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/feature_tracker/to_msg.hpp"

namespace encircle::tracker_eval {

std::size_t feature_tracks_bytes(const feature_tracker::TrackerFrame& f, const std::string& camera,
                                 const std::string& frame_id, std::uint32_t seq) {
  // Exactly what the feature_tracker component publishes (the same conversion).
  dds::Sample<msg::FeatureTracks> s;
  feature_tracker::to_msg(f, camera, frame_id, seq, *s);
  return dds::serialize(dds::TypeSupport<msg::FeatureTracks>::descriptor(), &*s).size();
}

std::size_t compressed_image_bytes(std::span<const std::uint8_t> jpeg, Time stamp,
                                   const std::string& frame_id) {
  // As the sim_camera component publishes it (borrowed data, format "jpeg").
  dds::Sample<ros_msg::CompressedImage> img;
  dds::fill_header(img->header, stamp, frame_id);
  dds::set_string(img->format, "jpeg");
  dds::borrow_sequence(img->data, jpeg);
  return dds::serialize(dds::TypeSupport<ros_msg::CompressedImage>::descriptor(), &*img).size();
}

}  // namespace encircle::tracker_eval
