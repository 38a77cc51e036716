#include "encircle/coslam_eval/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/core/quantile.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"
#include "encircle/world_sim/world.hpp"

namespace encircle::coslam {

void SequenceOptions::validate() const {
  OptionChecker c("coslam.sequence");
  c.in("num_robots", num_robots, 2, 8)
      .gt("duration_s", duration_s, 0.0)
      .gt("fps", fps, 0.0)
      .le("fps", fps, 120.0);
  c.ge("tags_removed_s", tags_removed_s, 0.0)
      .ge("robots_start_s", robots_start_s, 0.0)
      .ge("target_start_s", target_start_s, 0.0);
  c.ge("robot_speed_mps", robot_speed_mps, 0.0)
      .le("robot_speed_mps", robot_speed_mps, 0.5)
      .gt("heading_gain", heading_gain, 0.0)
      .ge("spacing_gain", spacing_gain, 0.0);
  c.finite("look_at_x_m", look_at_x_m)
      .finite("look_at_y_m", look_at_y_m)
      .gt("spacing_m", spacing_m, 0.0)
      .gt("standoff_m", standoff_m, 0.0);
  c.ge("noise_sigma_dn", noise_sigma_dn, 0.0)
      .gt("tag_scale_error", tag_scale_error, -0.5)
      .lt("tag_scale_error", tag_scale_error, 0.5);
  c.throw_if_any();
}

namespace {

// Frame-time figures are order statistics (core/quantile.hpp's kSample rule: the median of an
// even count is the upper middle value); an empty run reports 0.
double quantile_of(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  return quantile_in_place(std::span<double>(v), q, QuantileRule::kSample);
}
double median_of(std::vector<double> v) {
  return quantile_of(std::move(v), 0.5);
}

// Seed 000 eqs. 1–2 on ground truth: blend the tangent (target on the camera side, i.e. the
// robot's left) and the direction to the target by ρ = clamp(1 − d̂/d, 0, 1), clamped to the
// camera's field of view around the tangent.
geometry::Twist2D orbit_command(const geometry::Pose2D& robot, const geometry::Pose2D& target,
                                double d_hat, double speed, double gain, double half_fov) {
  const double dx = target.x_m - robot.x_m, dy = target.y_m - robot.y_m;
  const double d = std::hypot(dx, dy);
  const double theta_t = std::atan2(dy, dx);
  const double theta_o = wrap_angle(theta_t - kPi / 2.0);
  const double rho = std::clamp(1.0 - d_hat / std::max(d, 1e-6), 0.0, 1.0);
  double theta_d = blend_angles(theta_t, theta_o, rho);
  const double off = std::clamp(angle_diff(theta_d, theta_o), -half_fov, half_fov);
  theta_d = wrap_angle(theta_o + off);
  geometry::Twist2D cmd;
  cmd.v_mps = speed;
  cmd.omega_rad_s = std::clamp(gain * angle_diff(theta_d, robot.yaw_rad), -1.0, 1.0);
  return cmd;
}

// Seed 000 Table I with a proportional gain: a neighbour too far ahead → speed up, too far
// behind → slow down, too close ahead → slow down, too close behind → speed up.
double neighbour_speed(const geometry::Pose2D& robot, const geometry::Pose2D& neighbour,
                       double d_hat_n, double speed, double gain) {
  const double dx = neighbour.x_m - robot.x_m, dy = neighbour.y_m - robot.y_m;
  const double ahead = std::cos(robot.yaw_rad) * dx + std::sin(robot.yaw_rad) * dy;
  const double err = std::hypot(dx, dy) - d_hat_n;  // > 0: too far
  const double sign = ahead >= 0.0 ? 1.0 : -1.0;
  return std::clamp(speed * (1.0 + gain * sign * err), 0.0, 2.0 * speed);
}

bool all_views_labelled(const PointOutput& p, const std::vector<cv::Mat>& labels,
                        sim_camera::PixelLabel label) {
  int views = 0;
  for (std::size_t c = 0; c < p.uv_px.size(); ++c) {
    const Eigen::Vector2d& uv = p.uv_px[c];
    if (!uv.allFinite()) continue;
    const cv::Mat& L = labels[c];
    const int u = std::clamp(static_cast<int>(std::lround(uv.x())), 0, L.cols - 1);
    const int v = std::clamp(static_cast<int>(std::lround(uv.y())), 0, L.rows - 1);
    if (static_cast<sim_camera::PixelLabel>(L.at<std::uint8_t>(v, u)) != label) return false;
    ++views;
  }
  return views > 0;
}

}  // namespace

struct SequenceSimulator::Impl {
  SequenceOptions seq;
  world_sim::WorldOptions wo;
  std::unique_ptr<world_sim::World> world;
  sim_camera::SceneOptions so;
  std::unique_ptr<sim_camera::Scene> scene;
  std::vector<std::unique_ptr<sim_camera::Renderer>> renderers;
  int frames = 0;
  int k = 0;
  double half_fov = 0.0;
};

SequenceSimulator::SequenceSimulator(const SequenceOptions& seq) : impl_(std::make_unique<Impl>()) {
  seq.validate();
  Impl& I = *impl_;
  I.seq = seq;
  const int nr = seq.num_robots;
  I.wo.robot_names.clear();
  for (int r = 0; r < nr; ++r) I.wo.robot_names.push_back("r" + std::to_string(r + 1));
  I.wo.placement.look_at = Eigen::Vector2d(seq.look_at_x_m, seq.look_at_y_m);
  I.wo.placement.standoff_m = seq.standoff_m;
  I.wo.placement.spacing_m = seq.spacing_m;
  I.wo.target.start_delay_s = seq.target_start_s;
  I.world = std::make_unique<world_sim::World>(I.wo);
  I.so.target = I.wo.target_model;
  I.so.room = I.wo.room;
  for (auto& m : I.so.markers) m.removed_at = Time::from_seconds(seq.tags_removed_s);
  I.scene = std::make_unique<sim_camera::Scene>(I.so);
  for (int r = 0; r < nr; ++r) {
    sim_camera::RendererOptions ro;
    ro.camera = I.wo.camera;
    ro.colour = false;
    ro.noise_sigma_dn = seq.noise_sigma_dn;
    ro.seed = seq.seed * 1000 + static_cast<std::uint64_t>(r) + 1;
    I.renderers.push_back(std::make_unique<sim_camera::Renderer>(*I.scene, ro));
  }
  I.frames = static_cast<int>(std::floor(seq.duration_s * seq.fps));
  I.half_fov = 0.5 * I.wo.camera.horizontal_fov_rad();
}

SequenceSimulator::~SequenceSimulator() = default;

int SequenceSimulator::num_frames() const {
  return impl_->frames;
}
bool SequenceSimulator::has_next() const {
  return impl_->k < impl_->frames;
}
double SequenceSimulator::target_radius_m() const {
  return impl_->wo.target_model.radius_m;
}
double SequenceSimulator::target_height_m() const {
  return impl_->wo.target_model.height_m;
}

void SequenceSimulator::configure(CoSlamOptions& slam) const {
  const Impl& I = *impl_;
  const int nr = I.seq.num_robots;
  slam.camera_names = I.wo.robot_names;
  slam.calibrations.clear();
  for (int r = 0; r < nr; ++r) slam.calibrations.push_back(I.wo.camera);
  slam.init.markers.clear();
  Eigen::Vector3d tag_centre = Eigen::Vector3d::Zero();
  for (const auto& m : I.so.markers) {
    for (const auto& p : sim_camera::marker_corners_in_world(m))
      tag_centre += p / (4.0 * static_cast<double>(I.so.markers.size()));
  }
  for (const auto& m : I.so.markers) {
    KnownMarker km{m.id, sim_camera::marker_corners_in_world(m)};
    for (auto& p : km.corners_world)
      p = tag_centre + (1.0 + I.seq.tag_scale_error) * (p - tag_centre);
    slam.init.markers.push_back(km);
  }
  slam.marker_detector.dictionary = I.so.aruco_dictionary;
}

SimulatedFrameSet SequenceSimulator::next() {
  Impl& I = *impl_;
  if (I.k >= I.frames) throw std::out_of_range("coslam.SequenceSimulator: no frames left");
  const SequenceOptions& seq = I.seq;
  const int nr = seq.num_robots;
  const double t = I.k / seq.fps;
  const Time now = Time::from_seconds(t);
  if (t >= seq.robots_start_s) {
    const world_sim::GroundTruth gt0 = I.world->truth();
    for (int r = 0; r < nr; ++r) {
      auto cmd = orbit_command(gt0.robots[static_cast<std::size_t>(r)].pose, gt0.target.pose,
                               seq.standoff_m, seq.robot_speed_mps, seq.heading_gain, I.half_fov);
      if (r > 0) {
        cmd.v_mps = neighbour_speed(gt0.robots[static_cast<std::size_t>(r)].pose,
                                    gt0.robots[static_cast<std::size_t>(r - 1)].pose, seq.spacing_m,
                                    seq.robot_speed_mps, seq.spacing_gain);
      }
      I.world->set_command(I.wo.robot_names[static_cast<std::size_t>(r)], cmd.v_mps,
                           cmd.omega_rad_s, I.world->now());
    }
  }
  I.world->step_to(now);
  const world_sim::GroundTruth gt = I.world->truth();
  SimulatedFrameSet out;
  out.t_s = t;
  out.input.stamp = now;
  out.target_xy_m = Eigen::Vector2d(gt.target.pose.x_m, gt.target.pose.y_m);
  out.target_moving = gt.target.moving;
  for (int r = 0; r < nr; ++r) {
    sim_camera::FrameInputs in;
    in.target = gt.target.pose;
    for (int o = 0; o < nr; ++o) {
      if (o != r) in.other_robots.push_back(gt.robots[static_cast<std::size_t>(o)].pose);
    }
    sim_camera::RenderedFrame f = I.renderers[static_cast<std::size_t>(r)]->render(
        gt.robots[static_cast<std::size_t>(r)].T_world_camera, in, now);
    out.input.cameras.push_back(CameraFrameInput{f.image, now});
    out.labels.push_back(f.labels);
    out.T_world_camera_true.push_back(gt.robots[static_cast<std::size_t>(r)].T_world_camera);
  }
  ++I.k;
  return out;
}

EvaluationReport run_evaluation(
    const SequenceOptions& seq, CoSlamOptions slam,
    const std::function<void(const FrameResult&, const FrameEvaluation&)>& on_frame) {
  SequenceSimulator sim(seq);
  const int nr = seq.num_robots;
  sim.configure(slam);
  slam.report_observations = true;
  CoSlam coslam(slam);

  EvaluationReport rep;
  rep.ate_rmse_m.assign(static_cast<std::size_t>(nr), 0.0);
  rep.max_position_error_m.assign(static_cast<std::size_t>(nr), 0.0);
  rep.mean_rotation_error_deg.assign(static_cast<std::size_t>(nr), 0.0);
  rep.final_position_error_m.assign(static_cast<std::size_t>(nr), std::nan(""));
  rep.lost_frames.assign(static_cast<std::size_t>(nr), 0);
  std::vector<double> sum_sq(static_cast<std::size_t>(nr), 0.0),
      sum_rot(static_cast<std::size_t>(nr), 0.0);
  std::vector<int> n_err(static_cast<std::size_t>(nr), 0);
  std::vector<double> totals;
  std::vector<StageTimes> stage;
  long dyn_rep = 0, dyn_tp = 0, dyn_near = 0, tgt = 0, tgt_dyn = 0, tgt_static = 0,
       moving_frames = 0;
  // Travel over 1 s windows.
  const int window = std::max(1, static_cast<int>(std::lround(seq.fps)));
  std::vector<std::vector<Eigen::Vector3d>> est_track(static_cast<std::size_t>(nr)),
      true_track(static_cast<std::size_t>(nr));

  const int frames = sim.num_frames();
  std::vector<cv::Mat> labels;
  while (sim.has_next()) {
    SimulatedFrameSet fs = sim.next();
    const double t = fs.t_s;
    labels = fs.labels;
    const FrameSetInput& set = fs.input;
    const FrameResult res = coslam.process(set);

    FrameEvaluation fe;
    fe.t_s = t;
    fe.initialized = res.initialized;
    fe.processing_ms = res.times.total_ms;
    fe.times = res.times;
    fe.counts = res.counts;
    fe.scale = res.scale;
    fe.target_moving = fs.target_moving;
    fe.target_xy_m = fs.target_xy_m;
    fe.position_error_m.assign(static_cast<std::size_t>(nr), std::nan(""));
    fe.rotation_error_rad.assign(static_cast<std::size_t>(nr), std::nan(""));
    fe.T_world_camera_true = fs.T_world_camera_true;
    if (!res.initialized) rep.init_failure = res.init_failure;
    if (res.initialized && !rep.initialized) {
      rep.initialized = true;
      rep.init_time_s = t;
    }
    if (res.initialized) {
      for (int r = 0; r < nr; ++r) {
        const CameraOutput& co = res.cameras[static_cast<std::size_t>(r)];
        const Eigen::Isometry3d& T_true = fs.T_world_camera_true[static_cast<std::size_t>(r)];
        if (co.state != CameraState::kTracking) {
          ++rep.lost_frames[static_cast<std::size_t>(r)];
          continue;
        }
        const double e = (co.T_world_camera.translation() - T_true.translation()).norm();
        const double a =
            Eigen::AngleAxisd(co.T_world_camera.linear().transpose() * T_true.linear()).angle();
        fe.position_error_m[static_cast<std::size_t>(r)] = e;
        fe.rotation_error_rad[static_cast<std::size_t>(r)] = a;
        sum_sq[static_cast<std::size_t>(r)] += e * e;
        sum_rot[static_cast<std::size_t>(r)] += a;
        ++n_err[static_cast<std::size_t>(r)];
        rep.max_position_error_m[static_cast<std::size_t>(r)] =
            std::max(rep.max_position_error_m[static_cast<std::size_t>(r)], e);
        rep.final_position_error_m[static_cast<std::size_t>(r)] = e;
        est_track[static_cast<std::size_t>(r)].push_back(co.T_world_camera.translation());
        true_track[static_cast<std::size_t>(r)].push_back(T_true.translation());
      }
      const CameraOutput& c0 = res.cameras[0];
      const CameraOutput& c1 = res.cameras[1];
      if (c0.state == CameraState::kTracking && c1.state == CameraState::kTracking) {
        const double dt =
            (fs.T_world_camera_true[0].translation() - fs.T_world_camera_true[1].translation())
                .norm();
        const double de =
            (c0.T_world_camera.translation() - c1.T_world_camera.translation()).norm();
        fe.baseline_ratio = de / dt;
        rep.final_baseline_ratio = fe.baseline_ratio;
        rep.max_baseline_ratio_error =
            std::max(rep.max_baseline_ratio_error, std::abs(fe.baseline_ratio - 1.0));
      }
      if (!res.initialized_now) {
        totals.push_back(res.times.total_ms);
        stage.push_back(res.times);
      }
      // Dynamic points against the renderer's labels, while the target moves.
      fe.dynamic_reported = static_cast<int>(res.dynamic_points.size());
      for (const PointOutput& p : res.dynamic_points) {
        fe.dynamic_on_target += all_views_labelled(p, labels, sim_camera::PixelLabel::kTarget);
        const double radial = (p.p_world.head<2>() - fs.target_xy_m).norm();
        fe.dynamic_near_target += radial <= sim.target_radius_m() + 0.1 && p.p_world.z() >= -0.1 &&
                                  p.p_world.z() <= sim.target_height_m() + 0.1;
      }
      for (const PointOutput& p : res.observed_points) {
        if (!all_views_labelled(p, labels, sim_camera::PixelLabel::kTarget)) continue;
        ++fe.target_points;
        fe.target_point_ids.push_back(p.id);
        if (p.point_class == PointClass::kStatic) ++fe.target_static;
        if (p.point_class == PointClass::kUncertain) ++fe.target_uncertain;
      }
      for (const PointOutput& p : res.dynamic_points)
        fe.target_dynamic += all_views_labelled(p, labels, sim_camera::PixelLabel::kTarget);
      if (fe.target_moving) {
        ++moving_frames;
        dyn_rep += fe.dynamic_reported;
        dyn_tp += fe.dynamic_on_target;
        dyn_near += fe.dynamic_near_target;
        tgt += fe.target_points;
        tgt_dyn += fe.target_dynamic;
        tgt_static += fe.target_static;
      }
    }
    if (on_frame) on_frame(res, fe);
    rep.per_frame.push_back(std::move(fe));
  }
  coslam.finish_bundle_adjustment();

  rep.frames = frames;
  double est_len = 0.0, true_len = 0.0;
  for (int r = 0; r < nr; ++r) {
    const auto i = static_cast<std::size_t>(r);
    if (n_err[i] > 0) {
      rep.ate_rmse_m[i] = std::sqrt(sum_sq[i] / n_err[i]);
      rep.mean_rotation_error_deg[i] = rad_to_deg(sum_rot[i] / n_err[i]);
    }
    for (std::size_t k = static_cast<std::size_t>(window); k < est_track[i].size();
         k += static_cast<std::size_t>(window)) {
      est_len += (est_track[i][k] - est_track[i][k - static_cast<std::size_t>(window)]).norm();
      true_len += (true_track[i][k] - true_track[i][k - static_cast<std::size_t>(window)]).norm();
    }
  }
  rep.travel_ratio = true_len > 0.0 ? est_len / true_len : 0.0;
  rep.dynamic_precision_labels =
      dyn_rep > 0 ? static_cast<double>(dyn_tp) / static_cast<double>(dyn_rep) : 0.0;
  rep.dynamic_precision =
      dyn_rep > 0 ? static_cast<double>(dyn_near) / static_cast<double>(dyn_rep) : 0.0;
  rep.dynamic_recall_labels =
      tgt > 0 ? static_cast<double>(tgt_dyn) / static_cast<double>(tgt) : 0.0;
  rep.target_static_share_labels =
      tgt > 0 ? static_cast<double>(tgt_static) / static_cast<double>(tgt) : 0.0;
  rep.dynamic_points_per_frame =
      moving_frames > 0 ? static_cast<double>(dyn_rep) / static_cast<double>(moving_frames) : 0.0;
  rep.median_ms = median_of(totals);
  rep.p99_ms = quantile_of(totals, 0.99);
  auto med = [&](double StageTimes::*m) {
    std::vector<double> v;
    for (const StageTimes& s : stage) v.push_back(s.*m);
    return median_of(v);
  };
  rep.median_stage.tracking_ms = med(&StageTimes::tracking_ms);
  rep.median_stage.pose_ms = med(&StageTimes::pose_ms);
  rep.median_stage.classification_ms = med(&StageTimes::classification_ms);
  rep.median_stage.mapping_ms = med(&StageTimes::mapping_ms);
  rep.median_stage.key_frame_ms = med(&StageTimes::key_frame_ms);
  rep.median_stage.scale_ms = med(&StageTimes::scale_ms);
  rep.median_stage.total_ms = med(&StageTimes::total_ms);
  return rep;
}

std::string EvaluationReport::summary() const {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(3);
  os << "frames " << frames << ", initialised " << (initialized ? "yes" : "no");
  if (initialized)
    os << " at t = " << init_time_s << " s";
  else
    os << " (" << init_failure << ")";
  os << "\n";
  for (std::size_t r = 0; r < ate_rmse_m.size(); ++r) {
    os << "robot " << r + 1 << ": ATE RMSE " << ate_rmse_m[r] << " m, max "
       << max_position_error_m[r] << " m, final " << final_position_error_m[r]
       << " m, mean rotation error " << mean_rotation_error_deg[r] << " deg, frames not tracking "
       << lost_frames[r] << "\n";
  }
  os << "scale: final baseline ratio " << final_baseline_ratio << ", max |ratio - 1| "
     << max_baseline_ratio_error << ", travel ratio (1 s windows) " << travel_ratio << "\n";
  os << "dynamic points (target moving): precision " << dynamic_precision_labels
     << " (labels; 3D within 0.1 m of the target: " << dynamic_precision << "), recall "
     << dynamic_recall_labels << ", target points left static " << target_static_share_labels
     << ", reported per frame " << dynamic_points_per_frame << "\n";
  os << "time per frame set: median " << median_ms << " ms, p99 " << p99_ms << " ms (tracking "
     << median_stage.tracking_ms << ", pose " << median_stage.pose_ms << ", classify "
     << median_stage.classification_ms << ", mapping " << median_stage.mapping_ms
     << ", key frames/BA " << median_stage.key_frame_ms << ")\n";
  return os.str();
}

void EvaluationReport::write_csv(const std::string& path) const {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("coslam.evaluation: cannot write " + path);
  const std::size_t nr = ate_rmse_m.size();
  f << "t_s,initialized";
  for (std::size_t r = 0; r < nr; ++r) f << ",pos_err_m_" << r + 1 << ",rot_err_rad_" << r + 1;
  f << ",baseline_ratio,scale,dynamic_reported,dynamic_on_target,target_points,target_dynamic,"
       "target_static,"
       "target_uncertain,dynamic_near_target,target_moving,num_static,num_dynamic,num_uncertain,"
       "num_false,total_ms,tracking_ms,pose_ms,"
       "classification_ms,mapping_ms,key_frame_ms\n";
  for (const FrameEvaluation& e : per_frame) {
    f << e.t_s << ',' << e.initialized;
    for (std::size_t r = 0; r < nr; ++r)
      f << ',' << e.position_error_m[r] << ',' << e.rotation_error_rad[r];
    f << ',' << e.baseline_ratio << ',' << e.scale << ',' << e.dynamic_reported << ','
      << e.dynamic_on_target << ',' << e.target_points << ',' << e.target_dynamic << ','
      << e.target_static << ',' << e.target_uncertain << ',' << e.dynamic_near_target << ','
      << e.target_moving << ',' << e.counts.num_static << ',' << e.counts.num_dynamic << ','
      << e.counts.num_uncertain << ',' << e.counts.num_false << ',' << e.processing_ms << ','
      << e.times.tracking_ms << ',' << e.times.pose_ms << ',' << e.times.classification_ms << ','
      << e.times.mapping_ms << ',' << e.times.key_frame_ms << '\n';
  }
  if (!f) throw std::runtime_error("coslam.evaluation: error writing " + path);
}

}  // namespace encircle::coslam
