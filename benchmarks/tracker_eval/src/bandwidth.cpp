#include "encircle/tracker_eval/bandwidth.hpp"

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"

namespace encircle::tracker_eval {

std::size_t feature_tracks_bytes(const feature_tracker::TrackerFrame& f, const std::string& camera,
                                 const std::string& frame_id, std::uint32_t seq) {
  // Field for field what FeatureTrackerComponent::on_image() publishes.
  dds::Sample<msg::FeatureTracks> s;
  dds::fill_header(s->header, f.stamp, seq, frame_id);
  dds::set_string(s->camera, camera);
  s->width = static_cast<std::uint32_t>(f.width_px);
  s->height = static_cast<std::uint32_t>(f.height_px);
  s->image_seq = static_cast<std::uint32_t>(f.frame_index);
  auto* out = dds::resize_sequence(s->features, static_cast<std::uint32_t>(f.tracks.size()));
  for (std::size_t i = 0; i < f.tracks.size(); ++i) {
    out[i].id = f.tracks[i].id;
    out[i].x = f.tracks[i].x_px;
    out[i].y = f.tracks[i].y_px;
    out[i].age = f.tracks[i].age_frames;
    out[i].status = static_cast<std::uint8_t>(f.tracks[i].status);
  }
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
