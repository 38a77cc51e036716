// Key frames and the windowed bundle adjustment (local_mapping.hpp).
#include "local_mapping.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <unordered_map>

namespace encircle::coslam {

// ---- BaJob ----------------------------------------------------------------------------------

BaJob::~BaJob() {
  cancel();
}

void BaJob::start(BaProblem problem, const BaOptions& options, BaSnapshot snapshot) {
  if (running()) throw std::logic_error("coslam BaJob::start: a bundle adjustment is running");
  cancel_.store(false);
  stale_ = false;
  snapshot_ = std::move(snapshot);
  future_ = std::async(std::launch::async, [p = std::move(problem), options, this]() {
    return solve_bundle_adjustment(p, options, &cancel_);
  });
}

bool BaJob::ready() const {
  return running() && future_.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

void BaJob::mark_stale() {
  if (running()) stale_ = true;
}

std::optional<BaOutcome> BaJob::take(bool wait) {
  if (!running() || (!wait && !ready())) return std::nullopt;
  BaOutcome out{future_.get(), std::move(snapshot_), stale_};
  snapshot_ = BaSnapshot{};
  stale_ = false;
  return out;
}

void BaJob::cancel() {
  if (!running()) return;
  cancel_.store(true);
  future_.wait();
  try {
    future_.get();  // leaves the job idle; a solve that threw is dropped like any other
  } catch (...) {
  }
  snapshot_ = BaSnapshot{};
  stale_ = false;
}

// ---- LocalMapping ---------------------------------------------------------------------------

LocalMapping::LocalMapping(KeyFrameOptions options, bool synchronous, int num_cameras)
    : opt_(std::move(options)),
      synchronous_(synchronous),
      nc_(num_cameras),
      key_ref_(static_cast<std::size_t>(num_cameras)),
      key_frame_now_(static_cast<std::size_t>(num_cameras), 0) {}

void LocalMapping::begin_frame() {
  std::fill(key_frame_now_.begin(), key_frame_now_.end(), 0);
}

bool LocalMapping::need_key_frame(std::uint64_t frame, const std::vector<CameraRuntime>& cams,
                                  const Map& map) const {
  if (key_frames_.empty()) return true;
  if (frame < last_key_frame_ + static_cast<std::uint64_t>(opt_.min_interval_frames)) return false;
  // A camera that barely moved is not given a key frame for time alone: this share of
  // translation_m (3 cm by default) after max_interval_frames.
  constexpr double kMinMotionForTimedKeyFrame = 0.2;
  for (int c = 0; c < nc_; ++c) {
    const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    if (!cr.usable()) continue;
    const KeyReference& key = key_ref_[static_cast<std::size_t>(c)];
    if (!key.valid) return true;
    const Eigen::Isometry3d d = cr.T_cw * key.T_cw.inverse();
    const double moved =
        (cr.T_cw.inverse().translation() - key.T_cw.inverse().translation()).norm();
    const double turned = Eigen::AngleAxisd(d.linear()).angle();
    int linked = 0;
    for (std::uint64_t id : cr.order) linked += map.point_of_track(c, id) != nullptr;
    if (moved >= opt_.translation_m || turned >= opt_.rotation_rad ||
        linked < opt_.min_linked_ratio * key.linked ||
        (frame >= last_key_frame_ + static_cast<std::uint64_t>(opt_.max_interval_frames) &&
         moved > kMinMotionForTimedKeyFrame * opt_.translation_m))
      return true;
  }
  return false;
}

void LocalMapping::update(std::uint64_t frame, std::vector<CameraRuntime>& cams, Map& map,
                          FrameResult& r) {
  if (!opt_.bundle_adjust && !key_frames_.empty()) return;
  if (!need_key_frame(frame, cams, map)) return;
  KeyFrame kf;
  kf.frame = frame;
  kf.T_cw.resize(static_cast<std::size_t>(nc_));
  kf.observations.resize(static_cast<std::size_t>(nc_));
  for (int c = 0; c < nc_; ++c) {
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    if (!cr.usable()) continue;
    kf.T_cw[static_cast<std::size_t>(c)] = cr.T_cw;
    int linked = 0;
    for (std::uint64_t id : cr.order) {
      const MapPoint* p = map.point_of_track(c, id);
      if (p == nullptr) continue;
      ++linked;
      if (p->point_class == PointClass::kStatic || p->point_class == PointClass::kUncertain) {
        kf.observations[static_cast<std::size_t>(c)].emplace_back(p->id, cr.tracks[id].uv_px);
      }
    }
    key_ref_[static_cast<std::size_t>(c)] = KeyReference{cr.T_cw, linked, true};
    key_frame_now_[static_cast<std::size_t>(c)] = 1;
  }
  key_frames_.push_back(std::move(kf));
  while (static_cast<int>(key_frames_.size()) > opt_.window) key_frames_.pop_front();
  last_key_frame_ = frame;
  if (opt_.bundle_adjust && !job_.running() &&
      static_cast<int>(key_frames_.size()) > opt_.fixed_key_frames) {
    launch(cams, map);
    r.ba_started = job_.running();
    if (synchronous_) poll(cams, map, r, true);
  }
}

void LocalMapping::launch(const std::vector<CameraRuntime>& cams, const Map& map) {
  BaProblem prob;
  BaSnapshot snap;
  std::unordered_map<std::uint64_t, int> point_index;
  for (std::size_t k = 0; k < key_frames_.size(); ++k) {
    const KeyFrame& kf = key_frames_[k];
    for (int c = 0; c < nc_; ++c) {
      if (!kf.T_cw[static_cast<std::size_t>(c)]) continue;
      const int ci = static_cast<int>(prob.cameras.size());
      prob.cameras.push_back(BaCamera{*kf.T_cw[static_cast<std::size_t>(c)],
                                      cams[static_cast<std::size_t>(c)].ideal,
                                      static_cast<int>(k) < opt_.fixed_key_frames});
      snap.camera_of.emplace_back(kf.frame, c);
      for (const auto& [pid, uv] : kf.observations[static_cast<std::size_t>(c)]) {
        const MapPoint* p = map.find(pid);
        if (p == nullptr ||
            (p->point_class != PointClass::kStatic && p->point_class != PointClass::kUncertain))
          continue;
        auto [it, inserted] = point_index.try_emplace(pid, static_cast<int>(prob.points.size()));
        if (inserted) {
          prob.points.push_back(BaPoint{p->p_world, false});
          snap.point_of.push_back(pid);
        }
        prob.observations.push_back(BaObservation{ci, it->second, uv});
      }
    }
  }
  if (prob.observations.empty()) return;
  job_.start(std::move(prob), opt_.ba, std::move(snap));
}

bool LocalMapping::apply(const BaOutcome& outcome, std::vector<CameraRuntime>& cams, Map& map) {
  const BaResult& res = outcome.result;
  const BaSnapshot& snap = outcome.snapshot;
  if (!res.usable || outcome.stale) return false;
  // Newest corrected key frame per camera: the current pose moves with it.
  std::vector<std::optional<Eigen::Isometry3d>> delta(static_cast<std::size_t>(nc_));
  std::vector<std::uint64_t> newest(static_cast<std::size_t>(nc_), 0);
  for (std::size_t i = 0; i < snap.camera_of.size(); ++i) {
    const auto [kf_frame, c] = snap.camera_of[i];
    for (KeyFrame& kf : key_frames_) {
      if (kf.frame != kf_frame || !kf.T_cw[static_cast<std::size_t>(c)]) continue;
      const Eigen::Isometry3d old = *kf.T_cw[static_cast<std::size_t>(c)];
      kf.T_cw[static_cast<std::size_t>(c)] = res.T_camera_world[i];
      if (kf_frame >= newest[static_cast<std::size_t>(c)]) {
        newest[static_cast<std::size_t>(c)] = kf_frame;
        delta[static_cast<std::size_t>(c)] = old.inverse() * res.T_camera_world[i];
      }
    }
  }
  for (int c = 0; c < nc_; ++c) {
    if (!delta[static_cast<std::size_t>(c)]) continue;
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    KeyReference& key = key_ref_[static_cast<std::size_t>(c)];
    cr.T_cw = orthonormalized(cr.T_cw * *delta[static_cast<std::size_t>(c)]);
    cr.T_cw_prev = orthonormalized(cr.T_cw_prev * *delta[static_cast<std::size_t>(c)]);
    key.T_cw = orthonormalized(key.T_cw * *delta[static_cast<std::size_t>(c)]);
  }
  for (std::size_t i = 0; i < snap.point_of.size(); ++i) {
    if (!res.point_optimised[i]) continue;
    MapPoint* p = map.find(snap.point_of[i]);
    if (p == nullptr ||
        (p->point_class != PointClass::kStatic && p->point_class != PointClass::kUncertain))
      continue;
    p->p_world = res.p_world[i];
  }
  return true;
}

void LocalMapping::poll(std::vector<CameraRuntime>& cams, Map& map, FrameResult& r, bool wait) {
  std::optional<BaOutcome> out = job_.take(wait);
  if (!out) return;
  r.ba_applied = apply(*out, cams, map);
  r.ba_rms_px = out->result.final_rms_px;
  r.ba_solve_ms = out->result.solve_ms;
  r.ba_cameras = static_cast<int>(out->snapshot.camera_of.size());
  r.ba_points = static_cast<int>(out->snapshot.point_of.size());
}

void LocalMapping::rename_point(std::uint64_t from, std::uint64_t to) {
  for (KeyFrame& kf : key_frames_) {
    for (auto& obs : kf.observations) {
      const auto has_to =
          std::any_of(obs.begin(), obs.end(), [&](const auto& o) { return o.first == to; });
      if (has_to) {
        std::erase_if(obs, [&](const auto& o) { return o.first == from; });
      } else {
        for (auto& o : obs) {
          if (o.first == from) o.first = to;
        }
      }
    }
  }
}

void LocalMapping::rescale(
    const std::function<Eigen::Isometry3d(const Eigen::Isometry3d&)>& scale_pose) {
  for (KeyReference& key : key_ref_) key.T_cw = scale_pose(key.T_cw);
  for (KeyFrame& kf : key_frames_) {
    for (auto& T : kf.T_cw) {
      if (T) T = scale_pose(*T);
    }
  }
  job_.mark_stale();
}

}  // namespace encircle::coslam
