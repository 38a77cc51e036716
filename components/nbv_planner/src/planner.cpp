#include "encircle/nbv/planner.hpp"

#include <cmath>
#include <limits>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::nbv {

void PlannerOptions::validate() const {
  OptionChecker c("nbv_planner");
  c.gt("max_iterations", max_iterations, 0);
  c.gt("arrive_position_m", arrive_position_m, 0.0);
  c.gt("arrive_yaw_rad", arrive_yaw_rad, 0.0);
  c.gt("arrive_timeout_s", arrive_timeout_s, 0.0);
  c.gt("finish_after_converged", finish_after_converged, 0);
  c.gt("max_targets", max_targets, 0);
  c.nested([&] { nbv.validate(); });
  c.nested([&] { fusion.validate(); });
  c.throw_if_any();
}

Planner::Planner(PlannerOptions options, RigModel model)
    : o_(std::move(options)), model_(std::move(model)) {
  o_.validate();
  if (!model_.covariance || !model_.in_view) {
    throw InvalidArgument("nbv_planner: the rig model needs a covariance and a view test");
  }
}

void Planner::set_model(RigModel model) {
  if (!model.covariance || !model.in_view) {
    throw InvalidArgument("nbv_planner: the rig model needs a covariance and a view test");
  }
  model_ = std::move(model);
}

bool Planner::at_planned_view(const Eigen::Isometry3d& T) const {
  if (!planned_) return true;
  const double d = (T.translation() - planned_->translation()).norm();
  const double dyaw = std::abs(angle_diff(look_yaw(T), look_yaw(*planned_)));
  return d <= o_.arrive_position_m && dyaw <= o_.arrive_yaw_rad;
}

std::vector<PlannedTarget> Planner::planned_targets() const {
  std::vector<PlannedTarget> out;
  for (const auto& [id, f] : filters_) {
    if (!f.initialised()) continue;
    out.push_back({id, f.position(), f.covariance(), kinds_.at(id), f.calibration_correlation()});
  }
  return out;
}

std::optional<Iteration> Planner::on_view(const std::vector<ViewedTarget>& targets,
                                          const Eigen::Isometry3d& T, Time stamp) {
  if (finished_) return std::nullopt;
  if (!T.matrix().allFinite()) {
    ++skipped_;
    return std::nullopt;
  }
  const bool arrived = at_planned_view(T);
  const bool timed_out = planned_ && to_seconds(stamp - planned_at_) >= o_.arrive_timeout_s;
  if (!arrived && !timed_out) {
    ++in_transit_;
    return std::nullopt;
  }
  Iteration it;
  it.number = ++iterations_;
  it.stamp = stamp;
  it.T_world_rig = T;
  it.arrived = arrived;
  for (const auto& v : targets) {
    if (filters_.size() >= static_cast<std::size_t>(o_.max_targets) && !filters_.count(v.id)) {
      ++refused_["too_many_targets"];
      continue;
    }
    auto [pos, inserted] = filters_.try_emplace(v.id, o_.fusion);
    if (inserted) kinds_[v.id] = v.kind;
    TargetFilter& f = pos->second;
    const UpdateResult r = f.update(v.p_world_m, v.covariance_world_m2, stamp, v.calibration_world);
    if (!accepted(r)) ++refused_[to_string(r)];
    if (r == UpdateResult::kReinitialised) ++reinitialised_;
    TargetOutcome out;
    out.id = v.id;
    out.kind = v.kind;
    out.result = r;
    out.mahalanobis_sq = std::numeric_limits<double>::quiet_NaN();
    if (f.initialised()) {
      out.fused_world_m = f.position();
      out.fused_covariance_m2 = f.covariance();
      if (r == UpdateResult::kFused || r == UpdateResult::kGated ||
          r == UpdateResult::kReinitialised) {
        out.mahalanobis_sq = f.last_mahalanobis_sq();
      }
    } else {
      // Its first observation was refused: no estimate yet, forget the target again.
      filters_.erase(pos);
      kinds_.erase(v.id);
    }
    it.targets.push_back(std::move(out));
  }
  const auto planned = planned_targets();
  if (iterations_ >= o_.max_iterations) {
    finished_ = true;
    it.finished = true;
    it.detail = "max_iterations reached";
    planned_.reset();
    return it;
  }
  if (planned.empty()) {
    it.detail = "no target estimated yet";
    planned_.reset();
    return it;
  }
  try {
    NbvStep step = next_best_view(planned, T, model_, o_.nbv);
    converged_in_a_row_ = step.converged ? converged_in_a_row_ + 1 : 0;
    planned_ = step.next_view;
    planned_at_ = stamp;
    it.step = std::move(step);
  } catch (const InvalidArgument& e) {
    // A target the model cannot see from here (behind the rig): no plan from this view.
    it.detail = e.what();
    planned_.reset();
    return it;
  }
  if (converged_in_a_row_ >= o_.finish_after_converged) {
    finished_ = true;
    it.finished = true;
    it.detail = "converged: no feasible descent in " + std::to_string(converged_in_a_row_) +
                " views in a row";
    planned_.reset();
  }
  return it;
}

}  // namespace encircle::nbv
