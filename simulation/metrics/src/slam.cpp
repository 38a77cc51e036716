#include "encircle/metrics/slam.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::metrics {
namespace {

constexpr std::size_t kMapsKept = 4;  // static maps kept for samples that arrive late

const SlamEvalOptions& validated(const SlamEvalOptions& o) {
  o.validate();
  return o;
}

bool finite_pose(const geometry::Pose2D& p) {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad);
}

geometry::Pose2D lerp(const geometry::Pose2D& a, const geometry::Pose2D& b, double f) {
  return {a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m),
          blend_angles(b.yaw_rad, a.yaw_rad, f)};
}

double planar_distance(const geometry::Pose2D& a, const geometry::Pose2D& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

}  // namespace

void SlamEvalOptions::validate() const {
  OptionChecker c("metrics.slam");
  c.gt("target_margin_m", target_margin_m, 0.0)
      .finite("target_margin_m", target_margin_m)
      .ge("floor_margin_m", floor_margin_m, 0.0)
      .finite("floor_margin_m", floor_margin_m)
      .ge("moving_speed_mps", moving_speed_mps, 0.0)
      .finite("moving_speed_mps", moving_speed_mps)
      .ge("moving_grace_s", moving_grace_s, 0.0)
      .finite("moving_grace_s", moving_grace_s)
      .gt("truth_history_s", truth_history_s, 0.0)
      .gt("max_truth_gap_s", max_truth_gap_s, 0.0)
      .finite("max_truth_gap_s", max_truth_gap_s)
      .gt("pair_tolerance_s", pair_tolerance_s, 0.0)
      .finite("pair_tolerance_s", pair_tolerance_s)
      .gt("min_pair_distance_m", min_pair_distance_m, 0.0)
      .finite("min_pair_distance_m", min_pair_distance_m)
      .ge("plot_hold_s", plot_hold_s, 0.0)
      .finite("plot_hold_s", plot_hold_s);
  c.throw_if_any();
}

double distance_to_target_m(const Eigen::Vector3d& p, const geometry::Pose2D& target,
                            const geometry::TargetModel& model) {
  const double radial = std::hypot(p.x() - target.x_m, p.y() - target.y_m);
  const double out_r = std::max(0.0, radial - model.radius_m);
  const double out_z = std::max({0.0, p.z() - model.height_m, -p.z()});
  return std::hypot(out_r, out_z);
}

const geometry::Pose2D* TruthState::robot(const std::string& name) const {
  for (const auto& [n, pose] : robots) {
    if (n == name) return &pose;
  }
  return nullptr;
}

// ---- TruthHistory ------------------------------------------------------------------------

TruthHistory::TruthHistory(Duration keep, Duration max_gap) : keep_(keep), max_gap_(max_gap) {}

bool TruthHistory::add(const Snapshot& s) {
  if (!samples_.empty() && s.stamp <= samples_.back().stamp) return false;
  TruthState t;
  t.stamp = s.stamp;
  for (const auto& r : s.robots) t.robots.emplace_back(r.name, r.base_truth);
  t.target = s.target_truth;
  if (!samples_.empty()) {
    const TruthState& prev = samples_.back();
    const double dt = to_seconds(t.stamp - prev.stamp);
    t.target_speed_mps = planar_distance(t.target, prev.target) / dt;
    // The first sample's speed is its interval's, once known.
    if (samples_.size() == 1) samples_.front().target_speed_mps = t.target_speed_mps;
  }
  samples_.push_back(std::move(t));
  while (samples_.size() > 2 && samples_.back().stamp - samples_.front().stamp > keep_) {
    samples_.pop_front();
  }
  return true;
}

Time TruthHistory::oldest() const {
  if (samples_.empty()) throw std::logic_error("metrics truth history: oldest() when empty");
  return samples_.front().stamp;
}

Time TruthHistory::latest() const {
  if (samples_.empty()) throw std::logic_error("metrics truth history: latest() when empty");
  return samples_.back().stamp;
}

std::optional<TruthState> TruthHistory::at(Time t) const {
  if (samples_.empty() || t < samples_.front().stamp || t > samples_.back().stamp) {
    return std::nullopt;
  }
  // First sample with stamp >= t.
  const auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                                   [](const TruthState& s, Time v) { return s.stamp < v; });
  if (it->stamp == t) return *it;
  const TruthState& b = *it;
  const TruthState& a = *(it - 1);
  if (b.stamp - a.stamp > max_gap_) return std::nullopt;
  const double f = to_seconds(t - a.stamp) / to_seconds(b.stamp - a.stamp);
  TruthState out;
  out.stamp = t;
  out.target = lerp(a.target, b.target, f);
  out.target_speed_mps = b.target_speed_mps;  // the speed over [a, b]
  for (const auto& [name, pose_b] : b.robots) {
    if (const geometry::Pose2D* pose_a = a.robot(name)) {
      out.robots.emplace_back(name, lerp(*pose_a, pose_b, f));
    }
  }
  return out;
}

// ---- SlamEvaluator -----------------------------------------------------------------------

SlamEvaluator::SlamEvaluator(SlamEvalOptions options, geometry::TargetModel target)
    : options_(validated(options)),
      target_(target),
      truth_(seconds_to_duration(std::min(options.truth_history_s, 1e9)),
             seconds_to_duration(options.max_truth_gap_s)) {}

void SlamEvaluator::add_truth(const Snapshot& s) {
  if (!truth_.add(s)) return;
  if (pair_.empty()) {
    for (std::size_t i = 0; i < s.robots.size() && i < 2; ++i) pair_.push_back(s.robots[i].name);
  }
  drain();
}

void SlamEvaluator::drain() {
  // Waiting samples in stamp order: poses and points are independent, so each queue is drained
  // on its own (sorted on insertion).
  while (!pending_poses_.empty() && !truth_.empty() &&
         pending_poses_.front().stamp <= truth_.latest()) {
    const PendingPose p = std::move(pending_poses_.front());
    pending_poses_.pop_front();
    if (auto t = truth_.at(p.stamp)) {
      evaluate_pose(p, *t);
    } else {
      ++unmatched_;
    }
  }
  while (!pending_points_.empty() && !truth_.empty() &&
         pending_points_.front().stamp <= truth_.latest()) {
    const PendingPoints p = std::move(pending_points_.front());
    pending_points_.pop_front();
    if (auto t = truth_.at(p.stamp)) {
      evaluate_points(p, *t);
    } else {
      ++unmatched_;
    }
  }
}

void SlamEvaluator::add_pose(const std::string& robot, Time stamp,
                             const geometry::Pose2D& estimate) {
  if (!finite_pose(estimate)) return;
  PendingPose p{robot, stamp, estimate};
  const auto pos = std::upper_bound(pending_poses_.begin(), pending_poses_.end(), stamp,
                                    [](Time v, const PendingPose& q) { return v < q.stamp; });
  pending_poses_.insert(pos, std::move(p));
  drain();
}

void SlamEvaluator::add_dynamic_points(Time stamp, std::vector<Eigen::Vector3d> points) {
  active_ = true;
  std::erase_if(points, [](const Eigen::Vector3d& p) { return !p.allFinite(); });
  PendingPoints p{stamp, std::move(points)};
  const auto pos = std::upper_bound(pending_points_.begin(), pending_points_.end(), stamp,
                                    [](Time v, const PendingPoints& q) { return v < q.stamp; });
  pending_points_.insert(pos, std::move(p));
  drain();
}

void SlamEvaluator::add_static_map(Time stamp, std::vector<Eigen::Vector3d> points) {
  active_ = true;
  map_received_ = true;
  std::erase_if(points, [](const Eigen::Vector3d& p) { return !p.allFinite(); });
  StaticMap m;
  m.stamp = stamp;
  m.points = std::move(points);
  const auto pos = std::upper_bound(maps_.begin(), maps_.end(), stamp,
                                    [](Time v, const StaticMap& q) { return v < q.stamp; });
  maps_.insert(pos, std::move(m));
  while (maps_.size() > kMapsKept) maps_.pop_front();
}

bool SlamEvaluator::in_surface_band(const Eigen::Vector3d& p,
                                    const geometry::Pose2D& target) const {
  return p.z() >= options_.floor_margin_m &&
         distance_to_target_m(p, target, target_) <= options_.target_margin_m;
}

void SlamEvaluator::evaluate_pose(const PendingPose& p, const TruthState& truth) {
  const geometry::Pose2D* true_base = truth.robot(p.robot);
  if (true_base == nullptr) {
    ++unmatched_;
    return;
  }
  SlamPoseRecord r;
  r.robot = p.robot;
  r.stamp = p.stamp;
  r.estimate = p.estimate;
  r.truth = *true_base;
  r.position_error_m = planar_distance(p.estimate, *true_base);
  r.yaw_error_rad = angle_diff(p.estimate.yaw_rad, true_base->yaw_rad);
  poses_.push_back(r);
  const std::size_t index = poses_.size() - 1;
  last_pose_[p.robot] = index;

  // Scale: pair this pose with the other robot's latest unpaired pose close in time.
  if (pair_.size() < 2 || (p.robot != pair_[0] && p.robot != pair_[1])) return;
  const std::string& other = p.robot == pair_[0] ? pair_[1] : pair_[0];
  const auto it = last_pose_.find(other);
  if (it == last_pose_.end()) return;
  const auto used = last_paired_.find(other);
  if (used != last_paired_.end() && used->second == it->second) return;
  const SlamPoseRecord& o = poses_[it->second];
  const double dt = std::abs(to_seconds(r.stamp - o.stamp));
  if (dt > options_.pair_tolerance_s) return;
  const double true_d = planar_distance(r.truth, o.truth);
  if (true_d < options_.min_pair_distance_m) return;
  SlamScaleRecord s;
  s.stamp = std::max(r.stamp, o.stamp);
  s.estimated_distance_m = planar_distance(r.estimate, o.estimate);
  s.true_distance_m = true_d;
  s.ratio = s.estimated_distance_m / true_d;
  scale_.push_back(s);
  last_paired_[p.robot] = index;
  last_paired_[other] = it->second;
}

void SlamEvaluator::evaluate_points(const PendingPoints& p, const TruthState& truth) {
  SlamPointsRecord r;
  r.stamp = p.stamp;
  r.target_moving =
      std::isfinite(truth.target_speed_mps) && truth.target_speed_mps > options_.moving_speed_mps;
  r.reported = static_cast<int>(p.points.size());
  for (const auto& q : p.points) {
    if (distance_to_target_m(q, truth.target, target_) <= options_.target_margin_m) ++r.near_target;
    if (in_surface_band(q, truth.target)) ++r.dynamic_on_surface;
  }
  // The newest static map published at or before the sample.
  StaticMap* map = nullptr;
  for (auto& m : maps_) {
    if (m.stamp <= p.stamp) map = &m;
  }
  if (map != nullptr) {
    evaluate_map(*map);
    r.static_map_points = map->points.size();
    if (map->usable) {
      r.have_static_map = true;
      r.static_on_surface = map->on_surface;
    }
  }
  points_.push_back(r);
}

void SlamEvaluator::evaluate_map(StaticMap& map) const {
  if (map.evaluated) return;
  map.evaluated = true;
  const auto moving = [&](const std::optional<TruthState>& t) {
    return t && std::isfinite(t->target_speed_mps) &&
           t->target_speed_mps > options_.moving_speed_mps;
  };
  const auto now = truth_.at(map.stamp);
  map.usable =
      moving(now) && moving(truth_.at(map.stamp - seconds_to_duration(options_.moving_grace_s)));
  if (!map.usable) return;
  for (const auto& q : map.points) {
    if (in_surface_band(q, now->target)) ++map.on_surface;
  }
}

// ---- summary -----------------------------------------------------------------------------

namespace {

// The rigid motion of the plane (R, t) minimising Σ|R·e_i + t − g_i|² over the robots' pose
// samples (estimate e_i, truth g_i), in closed form (Horn 1987, in 2-D: the rotation angle is
// atan2 of the centred cross terms; t maps the estimates' centroid onto the truths'), and the RMS
// of what remains. Written out rather than taken from a library: six sums and one atan2.
void align_trajectories(const SlamEvaluator& e, const std::vector<std::string>& robots,
                        SlamSummary& s) {
  const auto used = [&](const SlamPoseRecord& p) {
    return std::find(robots.begin(), robots.end(), p.robot) != robots.end();
  };
  double ex = 0, ey = 0, gx = 0, gy = 0;
  std::size_t n = 0;
  for (const auto& p : e.poses()) {
    if (!used(p)) continue;
    ex += p.estimate.x_m, ey += p.estimate.y_m, gx += p.truth.x_m, gy += p.truth.y_m;
    ++n;
  }
  if (n == 0) return;
  const double k = static_cast<double>(n);
  ex /= k, ey /= k, gx /= k, gy /= k;
  double dot = 0, cross = 0;
  for (const auto& p : e.poses()) {
    if (!used(p)) continue;
    const double ax = p.estimate.x_m - ex, ay = p.estimate.y_m - ey;
    const double bx = p.truth.x_m - gx, by = p.truth.y_m - gy;
    dot += ax * bx + ay * by;
    cross += ax * by - ay * bx;
  }
  const double yaw = std::atan2(cross, dot);
  const double c = std::cos(yaw), si = std::sin(yaw);
  double sq = 0;
  for (const auto& p : e.poses()) {
    if (!used(p)) continue;
    const double ax = p.estimate.x_m - ex, ay = p.estimate.y_m - ey;
    const double dx = c * ax - si * ay + gx - p.truth.x_m;
    const double dy = si * ax + c * ay + gy - p.truth.y_m;
    sq += dx * dx + dy * dy;
  }
  s.ate_aligned_m = std::sqrt(sq / k);
  s.alignment_offset_m = std::hypot(gx - ex, gy - ey);
  s.alignment_yaw_rad = yaw;
}

}  // namespace

SlamSummary summarize_slam(const SlamEvaluator& e, const std::vector<std::string>& robots,
                           double settle_time_s) {
  SlamSummary s;
  s.evaluated = e.active();
  if (!s.evaluated) return s;
  s.unmatched_samples = static_cast<double>(e.unmatched() + e.pending());
  s.target_margin_m = e.options().target_margin_m;
  s.floor_margin_m = e.options().floor_margin_m;
  double sum_sq = 0.0, sum_yaw = 0.0;
  std::size_t n = 0;
  for (const auto& name : robots) {
    SlamRobotSummary r;
    r.name = name;
    double r_sq = 0.0, r_yaw = 0.0;
    std::size_t k = 0;
    for (const auto& p : e.poses()) {
      if (p.robot != name) continue;
      r_sq += p.position_error_m * p.position_error_m;
      r_yaw += std::abs(p.yaw_error_rad);
      ++k;
      if (!(r.max_position_error_m >= p.position_error_m))
        r.max_position_error_m = p.position_error_m;
    }
    r.poses = static_cast<double>(k);
    if (k > 0) {
      r.ate_m = std::sqrt(r_sq / static_cast<double>(k));
      r.mean_abs_yaw_error_rad = r_yaw / static_cast<double>(k);
      if (!(s.max_position_error_m >= r.max_position_error_m)) {
        s.max_position_error_m = r.max_position_error_m;
      }
    }
    sum_sq += r_sq;
    sum_yaw += r_yaw;
    n += k;
    s.per_robot.push_back(std::move(r));
  }
  s.poses_evaluated = static_cast<double>(n);
  if (n > 0) {
    s.ate_m = std::sqrt(sum_sq / static_cast<double>(n));
    s.mean_abs_yaw_error_rad = sum_yaw / static_cast<double>(n);
    align_trajectories(e, robots, s);
  }

  double scale_sum = 0.0;
  for (const auto& sc : e.scale()) {
    if (sc.stamp.seconds() < settle_time_s) continue;
    const double err = std::abs(sc.ratio - 1.0);
    if (!(s.scale_error_max >= err)) s.scale_error_max = err;
    scale_sum += err;
    s.scale_samples += 1.0;
  }
  if (s.scale_samples > 0.0) s.scale_error_mean = scale_sum / s.scale_samples;
  if (!e.scale().empty()) {
    // The record with the latest stamp (records are in evaluation order).
    const auto last = std::max_element(
        e.scale().begin(), e.scale().end(),
        [](const SlamScaleRecord& a, const SlamScaleRecord& b) { return a.stamp < b.stamp; });
    s.scale_ratio_final = last->ratio;
  }

  long reported = 0, near = 0, dyn = 0, stat = 0, frames = 0;
  bool any_map = false;
  for (const auto& p : e.points()) {
    if (!p.target_moving) continue;
    ++frames;
    reported += p.reported;
    near += p.near_target;
    if (p.have_static_map) {
      any_map = true;
      dyn += p.dynamic_on_surface;
      stat += p.static_on_surface;
    }
  }
  s.point_frames = static_cast<double>(frames);
  if (frames > 0) s.dynamic_points_per_frame = static_cast<double>(reported) / frames;
  if (reported > 0) s.dynamic_precision = static_cast<double>(near) / static_cast<double>(reported);
  if (any_map && dyn + stat > 0) {
    s.dynamic_recall = static_cast<double>(dyn) / static_cast<double>(dyn + stat);
    s.target_static_share = static_cast<double>(stat) / static_cast<double>(dyn + stat);
  }
  return s;
}

const std::vector<std::string>& slam_global_columns() {
  static const std::vector<std::string> kColumns = {
      "slam_scale_ratio",        "slam_dynamic_reported",  "slam_dynamic_near_target",
      "slam_dynamic_on_surface", "slam_static_on_surface", "slam_dynamic_precision",
      "slam_target_moving"};
  return kColumns;
}

const std::vector<std::string>& slam_robot_column_stems() {
  static const std::vector<std::string> kStems = {"slam_position_error_m", "slam_yaw_error_rad"};
  return kStems;
}

}  // namespace encircle::metrics
