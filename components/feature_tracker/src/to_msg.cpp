#include "encircle/feature_tracker/to_msg.hpp"

#include "encircle/dds/convert.hpp"

namespace encircle::feature_tracker {

void to_msg(const TrackerFrame& f, std::string_view camera, std::string_view frame_id,
            std::uint32_t seq, msg::FeatureTracks& out) {
  dds::fill_header(out.header, f.stamp, seq, frame_id);
  dds::set_string(out.camera, camera);
  out.width = static_cast<std::uint32_t>(f.width_px);
  out.height = static_cast<std::uint32_t>(f.height_px);
  out.image_seq = static_cast<std::uint32_t>(f.frame_index);
  auto* t = dds::resize_sequence(out.features, static_cast<std::uint32_t>(f.tracks.size()));
  for (std::size_t i = 0; i < f.tracks.size(); ++i) {
    t[i].id = f.tracks[i].id;
    t[i].x = f.tracks[i].x_px;
    t[i].y = f.tracks[i].y_px;
    t[i].age = f.tracks[i].age_frames;
    t[i].status = static_cast<std::uint8_t>(f.tracks[i].status);
  }
}

}  // namespace encircle::feature_tracker
