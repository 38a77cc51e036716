#include "encircle/nbv/nbv.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <optional>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::nbv {

namespace {

Eigen::Matrix3d symmetric(const Eigen::Matrix3d& m) {
  return 0.5 * (m + m.transpose());
}
Eigen::Matrix3d inverse_spd(const Eigen::Matrix3d& m) {
  return symmetric(m.ldlt().solve(Eigen::Matrix3d::Identity()));
}
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}
/// The rig's vertical (world up) in a level rig's frame: −y.
const Eigen::Vector3d kUpInRig(0.0, -1.0, 0.0);

}  // namespace

Eigen::Vector3d tangent_direction(const std::vector<PlannedTarget>& targets,
                                  const Eigen::Vector3d& c, const Eigen::Vector3d& d_world,
                                  const NbvOptions& o) {
  constexpr double kActive = 1e-3;  // m: a constraint this close counts as active
  Eigen::Vector3d d = d_world;
  // Remove the component along an outward normal n of an active constraint when d points out
  // of the feasible side (d·n < 0 with n pointing into the feasible set).
  const auto slide = [&](const Eigen::Vector3d& n_in) {
    const double nn = n_in.squaredNorm();
    if (nn < 1e-18) return;
    const double along = d.dot(n_in);
    if (along < 0.0) d -= along / nn * n_in;
  };
  for (const auto& t : targets) {
    Eigen::Vector3d away = c - t.x_world;
    if (o.mobility == Mobility::kPlanar) away.z() = 0.0;
    const double dist = (c - t.x_world).norm();
    if (dist <= o.min_range_m + kActive) slide(away);
    if (dist >= o.max_range_m - kActive) slide(-away);
  }
  const double keep = o.body_radius_m + o.wall_margin_m;
  if (c.x() <= o.room_min_m.x() + keep + kActive) slide(Eigen::Vector3d::UnitX());
  if (c.x() >= o.room_max_m.x() - keep - kActive) slide(-Eigen::Vector3d::UnitX());
  if (c.y() <= o.room_min_m.y() + keep + kActive) slide(Eigen::Vector3d::UnitY());
  if (c.y() >= o.room_max_m.y() - keep - kActive) slide(-Eigen::Vector3d::UnitY());
  for (const auto& ob : o.obstacles) {
    const Eigen::Vector3d away(c.x() - ob.x_m, c.y() - ob.y_m, 0.0);
    if (away.norm() <= ob.radius_m + keep + kActive) slide(away);
  }
  if (o.mobility == Mobility::kHolonomic3D) {
    if (c.z() <= o.min_height_m + kActive) slide(Eigen::Vector3d::UnitZ());
    if (c.z() >= o.max_height_m - kActive) slide(-Eigen::Vector3d::UnitZ());
  }
  return d;
}

void NbvOptions::validate() const {
  OptionChecker c("nbv");
  c.gt("step_m", step_m, 0.0);
  c.gt("max_yaw_step_rad", max_yaw_step_rad, 0.0);
  c.gt("yaw_length_m", yaw_length_m, 0.0);
  c.in("line_search_steps", line_search_steps, 1, 30);
  c.gt("min_range_m", min_range_m, 0.0);
  c.require(max_range_m > min_range_m, "max_range_m", "must be > min_range_m");
  c.require(max_height_m > min_height_m, "max_height_m", "must be > min_height_m");
  c.ge("body_radius_m", body_radius_m, 0.0);
  c.ge("wall_margin_m", wall_margin_m, 0.0);
  c.ge("min_step_m", min_step_m, 0.0);
  c.require(min_step_m < step_m, "min_step_m", "must be < step_m");
  const double keep = 2.0 * (body_radius_m + wall_margin_m);
  c.require(room_max_m.x() - room_min_m.x() > keep && room_max_m.y() - room_min_m.y() > keep,
            "room_max_m", "the room must be wider than the footprint and margins on both axes");
  for (const auto& ob : obstacles) {
    c.require(std::isfinite(ob.x_m) && std::isfinite(ob.y_m) && ob.radius_m >= 0.0, "obstacles",
              "each obstacle needs a finite centre and a radius >= 0");
  }
  c.throw_if_any();
}

Eigen::Isometry3d level_rig_pose(const Eigen::Vector3d& c_world, double yaw_rad) {
  const double cy = std::cos(yaw_rad), sy = std::sin(yaw_rad);
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(sy, -cy, 0.0);    // image right
  R.col(1) = Eigen::Vector3d(0.0, 0.0, -1.0);  // image down
  R.col(2) = Eigen::Vector3d(cy, sy, 0.0);     // optical axis
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = c_world;
  return T;
}

double look_yaw(const Eigen::Isometry3d& T_world_rig) {
  const Eigen::Vector3d z = T_world_rig.linear().col(2);
  return std::atan2(z.y(), z.x());
}

namespace {

bool considers(const PlannedTarget& t, const ViewCovariance& v) {
  return !t.calibration_correlation_world.isZero() || !v.calibration.isZero();
}

/// The fused covariance (rig frame) after a view with covariance v of target t, whose prior is
/// Pc (rig frame) and calibration correlation Cc (rig frame): the information sum, or the
/// Schmidt update when there is a calibration sensitivity (file brief of nbv.hpp).
Eigen::Matrix3d fused_rig(const Eigen::Matrix3d& Pc, const ConsiderSensitivity& Cc,
                          const ViewCovariance& v, bool consider) {
  if (!consider) return inverse_spd(inverse_spd(Pc) + inverse_spd(v.sigma));
  const ConsiderSensitivity& L = v.calibration;
  const Eigen::Matrix3d B = Pc - Cc * L.transpose();
  const Eigen::Matrix3d S = symmetric(B - L * Cc.transpose() + v.sigma);
  return symmetric(Pc - B * S.ldlt().solve(B.transpose()));
}

/// tr P⁺ of target t seen at q (rig frame) with its prior already in the rig frame.
std::optional<double> fused_trace_at(const PlannedTarget& t, const Eigen::Matrix3d& Pc,
                                     const ConsiderSensitivity& Cc, const Eigen::Vector3d& q,
                                     const RigModel& model) {
  const auto vc = model.covariance(t, q);
  if (!vc) return std::nullopt;
  const double tr = fused_rig(Pc, Cc, *vc, considers(t, *vc)).trace();
  if (!std::isfinite(tr)) return std::nullopt;
  return tr;
}

/// T turned by φ about the vertical through its centre (the rig's −y for a level rig).
Eigen::Isometry3d turned(const Eigen::Isometry3d& T, double phi) {
  Eigen::Isometry3d out = T;
  out.linear() = T.linear() * Eigen::AngleAxisd(phi, kUpInRig).toRotationMatrix();
  return out;
}

}  // namespace

std::optional<double> fused_trace(const PlannedTarget& t, const Eigen::Isometry3d& T,
                                  const RigModel& model) {
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d q = R.transpose() * (t.x_world - T.translation());
  return fused_trace_at(t, R.transpose() * t.P_world * R,
                        R.transpose() * t.calibration_correlation_world, q, model);
}

std::optional<double> objective(const std::vector<PlannedTarget>& targets,
                                const Eigen::Isometry3d& T, const RigModel& model) {
  double u = 0.0;
  for (const auto& t : targets) {
    const auto tr = fused_trace(t, T, model);
    if (!tr) return std::nullopt;
    u += *tr;
  }
  return u;
}

std::optional<ObjectiveGradient> objective_gradient(const std::vector<PlannedTarget>& targets,
                                                    const Eigen::Isometry3d& T,
                                                    const RigModel& model) {
  ObjectiveGradient g;
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Matrix3d A = skew(kUpInRig);
  for (const auto& t : targets) {
    const Eigen::Vector3d q = R.transpose() * (t.x_world - T.translation());
    const auto vc = model.covariance(t, q);
    if (!vc) return std::nullopt;
    const Eigen::Matrix3d Pc = R.transpose() * t.P_world * R;  // prior in the rig frame
    if (considers(t, *vc)) {
      // The Schmidt update's trace, differentiated numerically (file brief).
      const ConsiderSensitivity Cc = R.transpose() * t.calibration_correlation_world;
      constexpr double kH = 1e-4;  // m, and rad for the yaw
      const double u = fused_rig(Pc, Cc, *vc, true).trace();
      Eigen::Vector3d gq;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d dq = kH * Eigen::Vector3d::Unit(k);
        const auto up = fused_trace_at(t, Pc, Cc, q + dq, model);
        const auto dn = fused_trace_at(t, Pc, Cc, q - dq, model);
        if (!up || !dn) return std::nullopt;
        gq(k) = (*up - *dn) / (2.0 * kH);
      }
      const auto yp = fused_trace(t, turned(T, kH), model);
      const auto yn = fused_trace(t, turned(T, -kH), model);
      if (!yp || !yn || !gq.allFinite() || !std::isfinite(u)) return std::nullopt;
      g.value_m2 += u;
      g.d_relative.push_back(gq);
      g.d_translation -= gq;
      g.d_yaw += (*yp - *yn) / (2.0 * kH);
      continue;
    }
    const Eigen::Matrix3d& S = vc->sigma;
    const Eigen::Matrix3d S_inv = inverse_spd(S);
    const Eigen::Matrix3d P_plus = inverse_spd(inverse_spd(Pc) + S_inv);
    const Eigen::Matrix3d M = S_inv * P_plus * P_plus * S_inv;
    // Stage 1: g_k = tr(Σ⁻¹ P⁺ P⁺ Σ⁻¹ ∂Σ/∂q_k).
    Eigen::Vector3d gq;
    for (int k = 0; k < 3; ++k) gq(k) = (M * vc->d_sigma_dq[static_cast<std::size_t>(k)]).trace();
    if (!gq.allFinite() || !std::isfinite(P_plus.trace())) return std::nullopt;
    g.value_m2 += P_plus.trace();
    g.d_relative.push_back(gq);
    g.d_translation -= gq;
    const Eigen::Vector3d dq_dphi = -kUpInRig.cross(q);
    g.d_yaw += gq.dot(dq_dphi) + (M * (A * S - S * A)).trace();
  }
  return g;
}

double centring_yaw(const std::vector<PlannedTarget>& targets, const Eigen::Vector3d& c) {
  if (targets.empty()) return 0.0;
  const auto bearing = [&](const PlannedTarget& t) {
    return std::atan2(t.x_world.y() - c.y(), t.x_world.x() - c.x());
  };
  const double b0 = bearing(targets.front());
  double lo = 0.0, hi = 0.0;
  for (const auto& t : targets) {
    const double d = angle_diff(bearing(t), b0);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return wrap_angle(b0 + 0.5 * (lo + hi));
}

std::string constraint_violation(const std::vector<PlannedTarget>& targets,
                                 const Eigen::Isometry3d& T, const RigModel& model,
                                 const NbvOptions& o) {
  constexpr double kTol = 1e-9;
  const Eigen::Vector3d c = T.translation();
  if (!c.allFinite() || !T.linear().allFinite()) return "pose not finite";
  const double keep = o.body_radius_m + o.wall_margin_m;
  if (c.x() < o.room_min_m.x() + keep - kTol || c.x() > o.room_max_m.x() - keep + kTol ||
      c.y() < o.room_min_m.y() + keep - kTol || c.y() > o.room_max_m.y() - keep + kTol) {
    return "too close to a wall";
  }
  for (std::size_t i = 0; i < o.obstacles.size(); ++i) {
    const auto& ob = o.obstacles[i];
    if (std::hypot(c.x() - ob.x_m, c.y() - ob.y_m) < ob.radius_m + keep - kTol) {
      return "too close to obstacle " + std::to_string(i);
    }
  }
  if (o.mobility == Mobility::kHolonomic3D &&
      (c.z() < o.min_height_m - kTol || c.z() > o.max_height_m + kTol)) {
    return "height outside [min_height_m, max_height_m]";
  }
  const Eigen::Matrix3d R = T.linear();
  for (const auto& t : targets) {
    const double d = (t.x_world - c).norm();
    if (d < o.min_range_m - kTol) return "target " + t.id + " closer than min_range_m";
    if (d > o.max_range_m + kTol) return "target " + t.id + " beyond max_range_m";
    const Eigen::Vector3d q = R.transpose() * (t.x_world - c);
    if (!model.in_view(q)) return "target " + t.id + " out of view";
    if (!model.covariance(t, q)) return "target " + t.id + " not triangulable";
  }
  return {};
}

Eigen::Isometry3d project_to_constraints(const std::vector<PlannedTarget>& targets,
                                         const Eigen::Vector3d& c_in, double yaw,
                                         const RigModel& model, const NbvOptions& o) {
  Eigen::Vector3d p = c_in;
  const double keep = o.body_radius_m + o.wall_margin_m;
  for (int pass = 0; pass < 4; ++pass) {
    if (o.mobility == Mobility::kHolonomic3D)
      p.z() = std::clamp(p.z(), o.min_height_m, o.max_height_m);
    for (const auto& t : targets) {
      const Eigen::Vector3d v = p - t.x_world;
      Eigen::Vector2d h = v.head<2>();
      double hn = h.norm();
      if (hn < 1e-9) h = Eigen::Vector2d(1.0, 0.0), hn = 1.0;
      const double dz2 = v.z() * v.z();
      const double d = v.norm();
      if (d < o.min_range_m) {
        // Push out horizontally (the height stays: ground bases cannot change it).
        const double need = std::sqrt(std::max(0.0, o.min_range_m * o.min_range_m - dz2)) + 1e-9;
        p.head<2>() = t.x_world.head<2>() + h / hn * need;
      } else if (d > o.max_range_m) {
        const double need = std::sqrt(std::max(0.0, o.max_range_m * o.max_range_m - dz2)) - 1e-9;
        p.head<2>() = t.x_world.head<2>() + h / hn * std::max(0.0, need);
      }
    }
    for (const auto& ob : o.obstacles) {
      Eigen::Vector2d d(p.x() - ob.x_m, p.y() - ob.y_m);
      const double need = ob.radius_m + keep + 1e-9;
      const double n = d.norm();
      if (n < need) {
        if (n < 1e-9) d = Eigen::Vector2d(1.0, 0.0);
        p.head<2>() = Eigen::Vector2d(ob.x_m, ob.y_m) + d.normalized() * need;
      }
    }
    p.x() = std::clamp(p.x(), o.room_min_m.x() + keep, o.room_max_m.x() - keep);
    p.y() = std::clamp(p.y(), o.room_min_m.y() + keep, o.room_max_m.y() - keep);
  }
  // Field of view: keep the yaw if every target is seen; otherwise the feasible yaw closest to
  // it on the way to the centring yaw (bisection), or the centring yaw itself.
  const auto all_seen = [&](double y) {
    const Eigen::Isometry3d T = level_rig_pose(p, y);
    for (const auto& t : targets) {
      if (!model.in_view(T.linear().transpose() * (t.x_world - p))) return false;
    }
    return true;
  };
  if (all_seen(yaw)) return level_rig_pose(p, yaw);
  const double centre = centring_yaw(targets, p);
  if (!all_seen(centre)) return level_rig_pose(p, centre);
  const double span = angle_diff(yaw, centre);  // from centre toward the requested yaw
  double good = 0.0, bad = 1.0;
  for (int i = 0; i < 20; ++i) {
    const double mid = 0.5 * (good + bad);
    (all_seen(centre + mid * span) ? good : bad) = mid;
  }
  return level_rig_pose(p, wrap_angle(centre + good * span));
}

NbvStep next_best_view(const std::vector<PlannedTarget>& targets, const Eigen::Isometry3d& T_in,
                       const RigModel& model, const NbvOptions& o) {
  o.validate();
  if (targets.empty()) throw InvalidArgument("nbv: no targets to plan for");
  // Plan from the level rig at the current position and look direction.
  const Eigen::Vector3d c = T_in.translation();
  const double yaw = look_yaw(T_in);
  const Eigen::Isometry3d T = level_rig_pose(c, yaw);
  const auto g = objective_gradient(targets, T, model);
  if (!g) throw InvalidArgument("nbv: a target cannot be triangulated from the current view");
  NbvStep step;
  step.gradient = *g;
  step.objective_before_m2 = g->value_m2;
  step.objective_after_m2 = g->value_m2;
  step.next_view = T;
  step.converged = true;

  // Stage 2: ξ = −∇U with the yaw weighed by yaw_length_m, restricted to the base's freedom.
  Eigen::Vector3d dt = -g->d_translation;
  if (o.mobility == Mobility::kPlanar) dt.y() = 0.0;  // rig y = world vertical
  // Projected gradient: at an active constraint (a target at min range, a wall, an obstacle) the
  // part of the descent direction that points into it is removed, so the step slides along the
  // boundary (around the target) instead of being projected back to where it started.
  dt = T.linear().transpose() * tangent_direction(targets, c, T.linear() * dt, o);
  const double dphi_scaled = -g->d_yaw / o.yaw_length_m;
  const double norm = std::sqrt(dt.squaredNorm() + dphi_scaled * dphi_scaled);
  if (!(norm > 0.0) || !std::isfinite(norm)) {
    step.detail = "zero gradient";
    return step;
  }
  Eigen::Vector3d t_full = dt / norm * o.step_m;
  double phi_full = dphi_scaled / norm * o.step_m / o.yaw_length_m;
  phi_full = std::clamp(phi_full, -o.max_yaw_step_rad, o.max_yaw_step_rad);

  // Backtracking along (t, φ) (rig frame): the first halving whose projected pose is feasible
  // and lowers U, no shorter than min_step_m.
  struct Found {
    Eigen::Isometry3d view;
    double u = 0.0;
    double s = 0.0;
  };
  std::string last_problem = "no decrease";
  // `retreat` (a horizontal unit vector away from the targets): a candidate whose targets do
  // not fit into the view is moved back along it, by bisection up to step_m, to the first
  // distance where they do (the projection onto the field-of-view constraint, which bounds the
  // range to a group of targets like min_range_m does to one).
  const auto search = [&](const Eigen::Vector3d& t, double phi,
                          const std::optional<Eigen::Vector3d>& retreat) -> std::optional<Found> {
    double s = 1.0;
    for (int i = 0; i < o.line_search_steps; ++i, s *= 0.5) {
      if (o.min_step_m > 0.0 && s * (t.norm() + std::abs(phi) * o.yaw_length_m) < o.min_step_m) {
        last_problem = "no feasible decrease of at least min_step_m";
        break;
      }
      Eigen::Vector3d c_new = c + T.linear() * (s * t);  // Euler on the position
      if (o.mobility == Mobility::kPlanar) c_new.z() = c.z();
      const double yaw_new = wrap_angle(yaw + s * phi);  // exact rotation about the vertical
      Eigen::Isometry3d candidate = project_to_constraints(targets, c_new, yaw_new, model, o);
      std::string problem = constraint_violation(targets, candidate, model, o);
      if (!problem.empty() && retreat) {
        const auto at = [&](double r) {
          return project_to_constraints(targets, c_new + r * *retreat, yaw_new, model, o);
        };
        if (constraint_violation(targets, at(o.step_m), model, o).empty()) {
          double bad = 0.0, good = o.step_m;
          for (int k = 0; k < 12; ++k) {
            const double mid = 0.5 * (bad + good);
            (constraint_violation(targets, at(mid), model, o).empty() ? good : bad) = mid;
          }
          candidate = at(good);
          problem = constraint_violation(targets, candidate, model, o);
        }
      }
      if (!problem.empty()) {
        last_problem = problem;
        continue;
      }
      const auto u = objective(targets, candidate, model);
      if (!u || !(*u < g->value_m2)) {
        last_problem = "no decrease";
        continue;
      }
      // A candidate the projection moved back to (nearly) the current pose is no step either.
      const double moved = (candidate.translation() - c).norm() +
                           std::abs(angle_diff(look_yaw(candidate), yaw)) * o.yaw_length_m;
      if (o.min_step_m > 0.0 && moved < o.min_step_m) {
        last_problem = "projected back within min_step_m";
        continue;
      }
      return Found{candidate, *u, s};
    }
    return std::nullopt;
  };
  std::optional<Found> found = search(t_full, phi_full, std::nullopt);
  if (!found && o.slide_when_blocked) {
    // Across the line of sight to the targets' centroid (horizontal), both ways.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& t : targets) centroid += t.x_world;
    centroid /= static_cast<double>(targets.size());
    Eigen::Vector3d los = centroid - c;
    los.z() = 0.0;
    if (los.norm() > 1e-9) {
      const Eigen::Vector3d across = Eigen::Vector3d(-los.y(), los.x(), 0.0).normalized();
      for (const double sign : {1.0, -1.0}) {
        const Eigen::Vector3d t = T.linear().transpose() * (sign * o.step_m * across);
        const auto f = search(t, 0.0, Eigen::Vector3d(-los.normalized()));
        if (f && (!found || f->u < found->u)) found = f;
      }
      if (found) step.detail = "slid across the line of sight";
    }
  }
  if (found) {
    step.next_view = found->view;
    step.objective_after_m2 = found->u;
    step.step_fraction = found->s;
    step.converged = false;
    return step;
  }
  step.detail = last_problem;
  return step;
}

}  // namespace encircle::nbv
