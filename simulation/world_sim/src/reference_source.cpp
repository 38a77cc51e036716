#include "encircle/world_sim/reference_source.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "encircle/core/check.hpp"

namespace encircle::world_sim {

void ReferenceOptions::validate() const {
  OptionChecker c("world_sim.reference");
  c.ge("frame_period_s", frame_period_s, 0.0).finite("frame_period_s", frame_period_s);
  c.ge("latency_s", latency_s, 0.0).finite("latency_s", latency_s);
  c.ge("pose_position_sigma_m", pose_position_sigma_m, 0.0).finite("pose_position_sigma_m", pose_position_sigma_m);
  c.ge("pose_yaw_sigma_rad", pose_yaw_sigma_rad, 0.0).finite("pose_yaw_sigma_rad", pose_yaw_sigma_rad);
  c.ge("num_points", num_points, 0);
  c.ge("min_views", min_views, 1);
  c.ge("point_sigma_m", point_sigma_m, 0.0).finite("point_sigma_m", point_sigma_m);
  c.ge("outlier_fraction", outlier_fraction, 0.0).lt("outlier_fraction", outlier_fraction, 1.0);
  c.ge("outlier_min_distance_m", outlier_min_distance_m, 0.0)
      .finite("outlier_min_distance_m", outlier_min_distance_m);
  c.in("dropout_probability", dropout_probability, 0.0, 1.0);
  c.ge("fov_margin_px", fov_margin_px, 0.0).finite("fov_margin_px", fov_margin_px);
  c.ge("max_attempts_per_point", max_attempts_per_point, 1);
  // |rate| <= 0.1/s: a drift of 10 % per second already halves the scale in 5 s.
  c.finite("scale_drift_per_s", scale_drift_per_s).in("scale_drift_per_s", scale_drift_per_s, -0.1, 0.1);
  c.finite("scale_drift_origin.x", scale_drift_origin.x())
      .finite("scale_drift_origin.y", scale_drift_origin.y())
      .finite("scale_drift_origin.z", scale_drift_origin.z());
  c.finite("scale_drift_start_s", scale_drift_start_s);
  c.throw_if_any();
}

namespace {
const ReferenceOptions& validated(const ReferenceOptions& o) {
  o.validate();
  return o;
}

// One side face of the target prism: bottom corners a → b (CCW seen from above), outward normal.
struct Face {
  Eigen::Vector3d a, b;
  Eigen::Vector3d normal;
};

std::vector<Face> target_faces(const geometry::Pose2D& pose, const geometry::TargetModel& m) {
  const auto corners = geometry::target_corners(pose, m);  // bottom ring first
  std::vector<Face> faces;
  faces.reserve(static_cast<std::size_t>(m.faces));
  for (int i = 0; i < m.faces; ++i) {
    const Eigen::Vector3d& a = corners[static_cast<std::size_t>(i)];
    const Eigen::Vector3d& b = corners[static_cast<std::size_t>((i + 1) % m.faces)];
    const double mid = pose.yaw_rad + 2.0 * kPi * (i + 0.5) / m.faces;
    faces.push_back({a, b, Eigen::Vector3d(std::cos(mid), std::sin(mid), 0.0)});
  }
  return faces;
}

struct CameraView {
  Eigen::Isometry3d T_camera_world;
  Eigen::Vector3d centre_in_world;
};

// A plane faces a camera when the camera centre is on its outer side (the same for every point of
// the face, so a face-level test); the prism is convex, so a facing face is not self-occluded.
bool faces_camera(const Face& f, const CameraView& v) { return f.normal.dot(v.centre_in_world - f.a) > 0.0; }

Eigen::Vector3d face_point(const Face& f, double u, double height_m) {
  return f.a + u * (f.b - f.a) + Eigen::Vector3d(0.0, 0.0, height_m);
}
}  // namespace

ReferenceSource::ReferenceSource(ReferenceOptions options, std::uint64_t seed)
    : options_(validated(options)), rng_(seed), latency_(seconds_to_duration(options_.latency_s)) {}

double ReferenceSource::scale_at(Time t) const {
  return 1.0 + options_.scale_drift_per_s * std::max(0.0, t.seconds() - options_.scale_drift_start_s);
}

Eigen::Vector3d ReferenceSource::apply_scale(const Eigen::Vector3d& p, double s) const {
  return options_.scale_drift_origin + s * (p - options_.scale_drift_origin);
}

ReferenceSource::Frame ReferenceSource::acquire(const GroundTruth& truth) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Frame frame;
  const double s = scale_at(truth.stamp);

  // Robot poses: noise in the true metric frame, then the drifting scale (seed 000 §IV-C).
  for (const auto& r : truth.robots) {
    geometry::Pose2D noisy{r.pose.x_m + options_.pose_position_sigma_m * gauss(rng_),
                           r.pose.y_m + options_.pose_position_sigma_m * gauss(rng_),
                           wrap_angle(r.pose.yaw_rad + options_.pose_yaw_sigma_rad * gauss(rng_))};
    Eigen::Isometry3d T_world_camera = geometry::camera_pose_in_world(noisy, truth.mount);
    T_world_camera.translation() = apply_scale(T_world_camera.translation(), s);
    const Eigen::Vector3d base = apply_scale(Eigen::Vector3d(noisy.x_m, noisy.y_m, 0.0), s);
    noisy.x_m = base.x();
    noisy.y_m = base.y();
    frame.poses.push_back({r.name, truth.stamp, noisy, T_world_camera});
  }

  DynamicPointBatch& batch = frame.batch;
  batch.stamp = truth.stamp;
  batch.scale = s;
  batch.point_sigma_m = options_.point_sigma_m;

  std::vector<CameraView> views;
  views.reserve(truth.robots.size());
  for (const auto& r : truth.robots) views.push_back({r.T_world_camera.inverse(), r.T_world_camera.translation()});
  const std::vector<Face> faces = target_faces(truth.target.pose, truth.target_model);
  const double height = truth.target_model.height_m;
  auto count_views = [&](const Face& f, const Eigen::Vector3d& p) {
    int n = 0;
    for (const auto& v : views) {
      if (faces_camera(f, v) &&
          truth.camera.sees_ideal(v.T_camera_world * p, options_.fov_margin_px))
        ++n;
    }
    return n;
  };

  // Which cameras see some of the target, and is any of it seen by min_views cameras: probed on a
  // 5 × 5 grid on every face (deterministic, no random draws).
  constexpr std::array<double, 5> kGrid{0.05, 0.275, 0.5, 0.725, 0.95};
  std::vector<bool> camera_sees(views.size(), false);
  std::vector<std::size_t> candidate_faces;  // faces that min_views cameras face
  bool overlap = false;
  for (std::size_t fi = 0; fi < faces.size(); ++fi) {
    const Face& f = faces[fi];
    int facing = 0;
    for (const auto& v : views) facing += faces_camera(f, v) ? 1 : 0;
    if (facing >= options_.min_views) candidate_faces.push_back(fi);
    for (double u : kGrid) {
      for (double h : kGrid) {
        const Eigen::Vector3d p = face_point(f, u, h * height);
        int n = 0;
        for (std::size_t c = 0; c < views.size(); ++c) {
          if (faces_camera(f, views[c]) &&
              truth.camera.sees_ideal(views[c].T_camera_world * p, options_.fov_margin_px)) {
            camera_sees[c] = true;
            ++n;
          }
        }
        overlap = overlap || n >= options_.min_views;
      }
    }
  }
  batch.num_cameras_seeing_target = static_cast<int>(std::count(camera_sees.begin(), camera_sees.end(), true));

  // Drawn every frame, so the random stream does not depend on what the cameras see.
  const bool dropped = unit(rng_) < options_.dropout_probability;
  if (!overlap) {
    batch.status = BatchStatus::kTooFewViews;  // CoSLAM needs ≥ 2 views of a dynamic point
    ++diagnostics_.frames_too_few_views;
    return frame;
  }
  if (dropped) {
    batch.status = BatchStatus::kDropout;
    ++diagnostics_.frames_dropped;
    return frame;
  }

  std::binomial_distribution<int> outlier_count(options_.num_points, options_.outlier_fraction);
  const int n_out = options_.num_points > 0 ? outlier_count(rng_) : 0;
  const int n_in = options_.num_points - n_out;
  std::uniform_int_distribution<std::size_t> pick_face(0, candidate_faces.size() - 1);
  auto add_noise = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d n(gauss(rng_), gauss(rng_), gauss(rng_));
    return apply_scale(p + options_.point_sigma_m * n, s);
  };
  for (int i = 0; i < n_in; ++i) {
    bool done = false;
    for (int attempt = 0; attempt < options_.max_attempts_per_point && !done; ++attempt) {
      const Face& f = faces[candidate_faces[pick_face(rng_)]];
      const Eigen::Vector3d p = face_point(f, unit(rng_), unit(rng_) * height);
      const int n = count_views(f, p);
      if (n < options_.min_views) continue;
      DynamicPoint dp;
      dp.p_true_in_world = p;
      dp.p_in_world = add_noise(p);
      dp.num_views = n;
      batch.points.push_back(dp);
      done = true;
    }
    if (!done) ++diagnostics_.point_attempts_failed;
  }
  // Outliers: uniform in the room (floor to wall top), away from the target.
  const geometry::Room& room = truth.room;
  const Eigen::Vector2d axis(truth.target.pose.x_m, truth.target.pose.y_m);
  for (int i = 0; i < n_out; ++i) {
    for (int attempt = 0; attempt < 100; ++attempt) {
      const Eigen::Vector3d p(room.x_min_m + unit(rng_) * (room.x_max_m - room.x_min_m),
                              room.y_min_m + unit(rng_) * (room.y_max_m - room.y_min_m),
                              unit(rng_) * room.wall_height_m);
      if ((p.head<2>() - axis).norm() < options_.outlier_min_distance_m) continue;
      DynamicPoint dp;
      dp.p_true_in_world = p;
      dp.p_in_world = add_noise(p);
      dp.num_views = options_.min_views;
      dp.is_outlier = true;
      batch.points.push_back(dp);
      ++diagnostics_.outliers_emitted;
      break;
    }
  }
  std::shuffle(batch.points.begin(), batch.points.end(), rng_);  // outliers are not all at the end
  for (auto& p : batch.points) p.id = next_point_id_++;
  diagnostics_.points_emitted += batch.points.size();
  return frame;
}

ReferenceOutput ReferenceSource::sample(const GroundTruth& truth, Time now) {
  if (last_acquired_ && truth.stamp <= *last_acquired_) {
    ++diagnostics_.truth_not_newer;
  } else if (!next_due_ || truth.stamp >= *next_due_) {
    pending_.push_back(acquire(truth));
    ++diagnostics_.frames_acquired;
    last_acquired_ = truth.stamp;
    const Duration period = seconds_to_duration(options_.frame_period_s);
    // A fixed schedule (no drift of the mean rate); after a gap, restart it from this frame.
    next_due_ = next_due_ ? *next_due_ + period : truth.stamp + period;
    if (*next_due_ <= truth.stamp) next_due_ = truth.stamp + period;
  }
  ReferenceOutput out;
  while (!pending_.empty() && pending_.front().batch.stamp + latency_ <= now) {
    Frame& f = pending_.front();
    out.poses.insert(out.poses.end(), std::make_move_iterator(f.poses.begin()), std::make_move_iterator(f.poses.end()));
    out.point_batches.push_back(std::move(f.batch));
    pending_.pop_front();
  }
  diagnostics_.pending_frames = pending_.size();
  return out;
}

}  // namespace encircle::world_sim
