#include "encircle/world_sim/target_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "encircle/core/check.hpp"

namespace encircle::world_sim {

void TargetPathOptions::validate() const {
  OptionChecker c("world_sim.target");
  c.gt("speed_mps", speed_mps, 0.0).finite("speed_mps", speed_mps);
  c.ge("start_delay_s", start_delay_s, 0.0).finite("start_delay_s", start_delay_s);
  c.finite("start.x_m", start.x_m).finite("start.y_m", start.y_m).finite("start.yaw_rad", start.yaw_rad);
  c.ge("laps", laps, 1);
  c.gt("rectangle_length_m", rectangle_length_m, 0.0).finite("rectangle_length_m", rectangle_length_m);
  c.gt("rectangle_width_m", rectangle_width_m, 0.0).finite("rectangle_width_m", rectangle_width_m);
  c.finite("figure_eight_centre.x", figure_eight_centre.x())
      .finite("figure_eight_centre.y", figure_eight_centre.y());
  c.gt("figure_eight_length_m", figure_eight_length_m, 0.0)
      .finite("figure_eight_length_m", figure_eight_length_m);
  c.gt("figure_eight_width_m", figure_eight_width_m, 0.0).finite("figure_eight_width_m", figure_eight_width_m);
  c.ge("figure_eight_samples", figure_eight_samples, 16);
  c.gt("random_walk_length_m", random_walk_length_m, 0.0).finite("random_walk_length_m", random_walk_length_m);
  c.gt("random_walk_step_m", random_walk_step_m, 0.0).finite("random_walk_step_m", random_walk_step_m);
  c.ge("random_walk_turn_sigma_rad", random_walk_turn_sigma_rad, 0.0)
      .finite("random_walk_turn_sigma_rad", random_walk_turn_sigma_rad);
  c.ge("random_walk_wall_margin_m", random_walk_wall_margin_m, 0.0)
      .finite("random_walk_wall_margin_m", random_walk_wall_margin_m);
  c.throw_if_any();
}

namespace {

std::vector<Eigen::Vector2d> rectangle_lap(const TargetPathOptions& o) {
  const double c = std::cos(o.start.yaw_rad), s = std::sin(o.start.yaw_rad);
  const Eigen::Vector2d p0(o.start.x_m, o.start.y_m);
  const Eigen::Vector2d along(c, s);
  const Eigen::Vector2d side = (o.rectangle_counter_clockwise ? 1.0 : -1.0) * Eigen::Vector2d(-s, c);
  const Eigen::Vector2d a = o.rectangle_length_m * along, b = o.rectangle_width_m * side;
  return {p0, p0 + a, p0 + a + b, p0 + b, p0};
}

std::vector<Eigen::Vector2d> figure_eight_lap(const TargetPathOptions& o) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(static_cast<std::size_t>(o.figure_eight_samples) + 1);
  for (int j = 0; j <= o.figure_eight_samples; ++j) {
    const double phi = 2.0 * kPi * j / o.figure_eight_samples;
    out.emplace_back(o.figure_eight_centre.x() + 0.5 * o.figure_eight_length_m * std::sin(phi),
                     o.figure_eight_centre.y() + 0.5 * o.figure_eight_width_m * std::sin(2.0 * phi));
  }
  return out;
}

// Heading random walk that bounces off the region's edges like a billiard ball.
std::vector<Eigen::Vector2d> random_walk(const TargetPathOptions& o, const geometry::Room& room) {
  const double m = o.random_walk_wall_margin_m;
  const double x_lo = room.x_min_m + m, x_hi = room.x_max_m - m;
  const double y_lo = room.y_min_m + m, y_hi = room.y_max_m - m;
  OptionChecker c("world_sim.target");
  c.require(x_lo < x_hi && y_lo < y_hi, "random_walk_wall_margin_m",
            "= " + std::to_string(m) + " leaves no room for the walk inside the room");
  c.require(o.start.x_m >= x_lo && o.start.x_m <= x_hi && o.start.y_m >= y_lo && o.start.y_m <= y_hi,
            "start", "must be at least random_walk_wall_margin_m from every wall for a random walk");
  c.throw_if_any();
  const double ds = std::min(o.random_walk_step_m, 0.25 * std::min(x_hi - x_lo, y_hi - y_lo));
  auto inside = [&](const Eigen::Vector2d& p) {
    return p.x() >= x_lo && p.x() <= x_hi && p.y() >= y_lo && p.y() <= y_hi;
  };
  std::mt19937_64 rng(o.random_walk_seed);
  std::normal_distribution<double> turn(0.0, 1.0);
  std::vector<Eigen::Vector2d> out{{o.start.x_m, o.start.y_m}};
  double heading = o.start.yaw_rad;
  double travelled = 0.0;
  while (travelled < o.random_walk_length_m) {
    const double step = std::min(ds, o.random_walk_length_m - travelled);
    heading += o.random_walk_turn_sigma_rad * turn(rng);
    const Eigen::Vector2d& p = out.back();
    Eigen::Vector2d q = p + step * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    if (q.x() < x_lo || q.x() > x_hi) heading = kPi - heading;
    if (q.y() < y_lo || q.y() > y_hi) heading = -heading;
    q = p + step * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    if (!inside(q)) {  // a corner: head for the region's centre
      const Eigen::Vector2d centre(0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi));
      heading = std::atan2(centre.y() - p.y(), centre.x() - p.x());
      q = p + step * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    }
    heading = wrap_angle(heading);
    out.push_back(q);
    travelled += step;
  }
  return out;
}

}  // namespace

TargetPath::TargetPath(const TargetPathOptions& options, const geometry::Room& room)
    : options_(options) {
  options_.validate();
  std::vector<Eigen::Vector2d> lap;
  switch (options_.kind) {
    case TargetPathKind::kRectangle: lap = rectangle_lap(options_); break;
    case TargetPathKind::kFigureEight: lap = figure_eight_lap(options_); break;
    case TargetPathKind::kRandomWalk: lap = random_walk(options_, room); break;
    case TargetPathKind::kStationary: lap = {{options_.start.x_m, options_.start.y_m}}; break;
  }
  const bool closed = options_.kind == TargetPathKind::kRectangle || options_.kind == TargetPathKind::kFigureEight;
  vertices_ = lap;
  for (int l = 1; closed && l < options_.laps; ++l) vertices_.insert(vertices_.end(), lap.begin() + 1, lap.end());
  for (const auto& v : vertices_) {
    if (!room.contains(v.x(), v.y())) {
      throw InvalidArgument("world_sim.target: the path leaves the room at (" + std::to_string(v.x()) + ", " +
                            std::to_string(v.y()) + ")");
    }
  }
  cumulative_m_.assign(1, 0.0);
  for (std::size_t i = 1; i < vertices_.size(); ++i) {
    cumulative_m_.push_back(cumulative_m_.back() + (vertices_[i] - vertices_[i - 1]).norm());
  }
}

double TargetPath::completion_time_s() const {
  if (options_.kind == TargetPathKind::kStationary) return std::numeric_limits<double>::infinity();
  return options_.start_delay_s + length_m() / options_.speed_mps;
}

namespace {
double segment_heading(const std::vector<Eigen::Vector2d>& v, std::size_t k, double fallback) {
  if (k + 1 >= v.size()) return fallback;
  const Eigen::Vector2d d = v[k + 1] - v[k];
  return d.squaredNorm() > 0.0 ? std::atan2(d.y(), d.x()) : fallback;
}
}  // namespace

geometry::Pose2D TargetPath::start_pose() const {
  return {vertices_[0].x(), vertices_[0].y(), segment_heading(vertices_, 0, options_.start.yaw_rad)};
}

TargetState TargetPath::at(double elapsed_s) const {
  TargetState st;
  const double total = length_m();
  if (options_.kind == TargetPathKind::kStationary || total <= 0.0) {
    st.pose = start_pose();
    return st;
  }
  const double s = options_.speed_mps * std::max(0.0, elapsed_s - options_.start_delay_s);
  if (s >= total) {
    const std::size_t last = vertices_.size() - 1;
    st.pose = {vertices_[last].x(), vertices_[last].y(), segment_heading(vertices_, last - 1, options_.start.yaw_rad)};
    st.progress = 1.0;
    st.completed = true;
    return st;
  }
  // Segment k with cumulative_m_[k] <= s < cumulative_m_[k + 1].
  const auto it = std::upper_bound(cumulative_m_.begin(), cumulative_m_.end(), s);
  const std::size_t k = static_cast<std::size_t>(it - cumulative_m_.begin()) - 1;
  const Eigen::Vector2d d = vertices_[k + 1] - vertices_[k];
  const double len = cumulative_m_[k + 1] - cumulative_m_[k];
  const Eigen::Vector2d dir = d / len;
  const Eigen::Vector2d p = vertices_[k] + (s - cumulative_m_[k]) * dir;
  st.pose = {p.x(), p.y(), std::atan2(dir.y(), dir.x())};
  st.moving = elapsed_s >= options_.start_delay_s;
  st.velocity_mps = st.moving ? Eigen::Vector2d(options_.speed_mps * dir) : Eigen::Vector2d::Zero();
  st.progress = s / total;
  return st;
}

}  // namespace encircle::world_sim
