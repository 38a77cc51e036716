#pragma once
// Local mapping (seed 000 §III-A; Zou & Tan's key frames and windowed bundle adjustment): key
// frames when a camera moved, turned or lost links, and a bundle adjustment over the last key
// frames on a worker thread (BaJob) whose result is applied when ready — or inline in
// synchronous mode. Owns the key-frame window, each camera's key-frame reference and the job.
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <optional>
#include <utility>
#include <vector>

#include "camera_state.hpp"
#include "encircle/coslam/bundle_adjustment.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/coslam/map.hpp"

namespace encircle::coslam {

/// A key frame: per camera the pose (if tracking) and the static/uncertain observations.
struct KeyFrame {
  std::uint64_t frame = 0;
  std::vector<std::optional<Eigen::Isometry3d>> T_cw;
  std::vector<std::vector<std::pair<std::uint64_t, Eigen::Vector2d>>> observations;
};

/// What a bundle adjustment's cameras and points are in the pipeline.
struct BaSnapshot {
  std::vector<std::pair<std::uint64_t, int>> camera_of;  // BaCamera → (key frame, camera)
  std::vector<std::uint64_t> point_of;                   // BaPoint → map point id
};

/// A finished bundle adjustment.
struct BaOutcome {
  BaResult result;
  BaSnapshot snapshot;
  bool stale = false;  ///< the map changed under it (mark_stale): do not apply
};

/// One bundle adjustment at a time on a worker thread (std::async), owning its future.
/// Lifecycle: idle → start() → running → take() (ready, or wait) → idle; cancel() stops a
/// running solve at its next iteration and drops it. The destructor cancels and waits for the
/// worker, so no solve outlives the job (the worker reads only its own copy of the problem and
/// this job's cancel flag). Not thread-safe: one owner calls it.
class BaJob {
 public:
  BaJob() = default;
  ~BaJob();
  BaJob(const BaJob&) = delete;
  BaJob& operator=(const BaJob&) = delete;

  /// Starts solving `problem` on a worker thread. Throws std::logic_error when one is running.
  void start(BaProblem problem, const BaOptions& options, BaSnapshot snapshot);
  /// Started and not yet taken (it may have finished).
  bool running() const { return future_.valid(); }
  /// Running and finished: take(false) returns it.
  bool ready() const;
  /// The map changed under the running solve (rescaled): its outcome will say stale.
  void mark_stale();
  /// The finished solve, leaving the job idle; nullopt when none is running or, with wait =
  /// false, it has not finished. wait = true blocks until it has.
  std::optional<BaOutcome> take(bool wait);
  /// Stops a running solve at its next iteration, waits for the worker and drops the result.
  void cancel();

 private:
  std::future<BaResult> future_;
  std::atomic<bool> cancel_{false};
  BaSnapshot snapshot_;
  bool stale_ = false;
};

/// Key frames and the windowed bundle adjustment over them.
class LocalMapping {
 public:
  /// `options` validated by the caller (CoSlamOptions::validate); `synchronous`: every BA is
  /// solved and applied inside update().
  LocalMapping(KeyFrameOptions options, bool synchronous, int num_cameras);

  /// At the start of a frame set: no camera has taken a key frame in it yet.
  void begin_frame();
  /// A key frame at `frame` when there is none yet or, at most every min_interval_frames, a
  /// usable camera moved translation_m, turned rotation_rad, kept fewer than min_linked_ratio
  /// of its links, or moved a little for max_interval_frames; then a BA over the window when
  /// none is running (sets r.ba_started; applied at once when synchronous).
  void update(std::uint64_t frame, std::vector<CameraRuntime>& cams, Map& map, FrameResult& r);
  /// Applies a finished BA (wait: block for a running one) and reports it in `r`.
  void poll(std::vector<CameraRuntime>& cams, Map& map, FrameResult& r, bool wait);
  /// The map and the poses were rescaled by `scale_pose`: key-frame poses follow, and a BA in
  /// flight (solved on the old scale) is stale.
  void rescale(const std::function<Eigen::Isometry3d(const Eigen::Isometry3d&)>& scale_pose);
  /// Point `from` was merged into `to` (unify_points): the key frames' observations of `from`
  /// become `to`'s, except in a key frame and camera that already observe `to` (dropped there).
  void rename_point(std::uint64_t from, std::uint64_t to);
  /// Stops a running BA (shutdown: its result would be dropped anyway).
  void cancel() { job_.cancel(); }

  /// Camera c took a key frame in this frame set.
  bool key_frame_now(int c) const { return key_frame_now_[static_cast<std::size_t>(c)] != 0; }
  const std::deque<KeyFrame>& key_frames() const { return key_frames_; }
  bool ba_running() const { return job_.running(); }

 private:
  struct KeyReference {  // a camera's pose and link count at its last key frame
    Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
    int linked = 0;
    bool valid = false;
  };
  bool need_key_frame(std::uint64_t frame, const std::vector<CameraRuntime>& cams,
                      const Map& map) const;
  void launch(const std::vector<CameraRuntime>& cams, const Map& map);
  bool apply(const BaOutcome& outcome, std::vector<CameraRuntime>& cams, Map& map);

  KeyFrameOptions opt_;
  bool synchronous_ = false;
  int nc_ = 0;
  std::deque<KeyFrame> key_frames_;
  std::uint64_t last_key_frame_ = 0;
  std::vector<KeyReference> key_ref_;
  std::vector<std::uint8_t> key_frame_now_;
  BaJob job_;
};

}  // namespace encircle::coslam
