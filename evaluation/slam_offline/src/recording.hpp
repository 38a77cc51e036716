#pragma once
/// @file
/// The recording as slam_offline reads it (private): topics found, ground truth, calibrations and
/// label frames read in a first pass, then frame sets streamed in a second (from
/// rt/slam/frame_set, or from per-camera images grouped by nearest stamps).
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "encircle/bag/bag_reader.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/slam_offline/slam_offline.hpp"

namespace encircle::slam_offline::detail {

/// One rt/sim/ground_truth sample.
struct GroundTruthSample {
  Time stamp;
  std::vector<std::string> robots;
  std::vector<geometry::Pose2D> base;
  std::vector<Eigen::Isometry3d> T_world_camera;
  geometry::Pose2D target;
  double target_height_m = 0.0;
  double target_radius_m = 0.0;
};

/// One camera's encoded frame in a set.
struct RawFrame {
  bool present = false;
  Time stamp;
  std::vector<std::uint8_t> data;  ///< encoded image (JPEG, PNG, ...)
};

/// A set of encoded frames, one entry per configured camera.
struct RawFrameSet {
  Time stamp;
  std::vector<RawFrame> frames;
};

/// Opens and reads a recording. Throws OfflineError naming the file for a missing or non-MCAP
/// file and for a recording without frames of the requested cameras.
class Recording {
 public:
  Recording(const OfflineSlamOptions& options);
  ~Recording();
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

  const std::vector<std::string>& cameras() const { return cameras_; }
  bool from_frame_sets() const { return frame_sets_; }
  /// Frame sets (or reference-camera images) in the recording's index; 0 when unknown.
  std::uint64_t frames_total() const { return frames_total_; }
  const std::vector<GroundTruthSample>& ground_truth() const { return truth_; }
  /// The first CameraInfo of camera i, if recorded.
  const std::optional<geometry::CameraModel>& calibration(std::size_t i) const {
    return calibrations_.at(i);
  }
  /// The labels PNG recorded for (camera, stamp), or nullptr.
  const std::vector<std::uint8_t>* labels_png(const std::string& camera, Time stamp) const;
  bool has_frame_truth() const { return !labels_.empty(); }
  /// The next frame set in log order, nullopt at the end of what is readable.
  std::optional<RawFrameSet> next();
  /// Every damage the reader reported so far ("offset N: what"), without repeats.
  std::vector<std::string> damage() const;
  /// Problems that are not errors (undecodable samples, wrong types, unknown cameras).
  std::vector<std::string>& warnings() { return warnings_; }
  const std::string& name() const { return name_; }

 private:
  void find_topics(const OfflineSlamOptions& o);
  void first_pass(const OfflineSlamOptions& o);
  std::optional<RawFrameSet> next_frame_set();
  std::optional<RawFrameSet> next_synchronised();
  void warn_once(const std::string& key, const std::string& what);

  std::string name_;  ///< the path as given, for messages
  std::unique_ptr<bag::BagReader> reader_;
  std::optional<bag::MessageCursor> cursor_;
  bool frame_sets_ = false;
  std::string frame_set_topic_;
  std::vector<std::string> cameras_;
  std::vector<std::string> image_topics_;  ///< per camera, per-camera mode
  std::uint64_t frames_total_ = 0;
  Duration sync_tolerance_{0};
  std::vector<GroundTruthSample> truth_;
  std::vector<std::optional<geometry::CameraModel>> calibrations_;
  std::map<std::pair<std::string, std::int64_t>, std::vector<std::uint8_t>> labels_;
  std::vector<std::deque<RawFrame>> queues_;  ///< per camera, per-camera mode
  bool stream_ended_ = false;
  std::vector<std::string> warnings_;
  std::map<std::string, bool> warned_;
};

}  // namespace encircle::slam_offline::detail
