#include "planners/pomdp_abt/pomdp_abt_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "planners/registry.h"

namespace merge {
namespace {

// Two planning calls are consecutive when their times differ by the period within this [s].
constexpr double kTimeTolerance = 1e-3;

// The search ends this long before the call's deadline, at most (and at most 5 % of the budget):
// the clock is read every few episodes and the work after the search takes microseconds.
constexpr double kSearchReserveMs = 0.5;
constexpr double kSearchReserveShare = 0.05;

enum RebuildReason { kNone = 0, kFirstCall = 1, kVehicleSet = 2, kDiscontinuity = 3, kEmpty = 4 };

Vec2 EgoPosition(const Road& road, const EgoState& ego) {
  return road.lane(ego.lane).ToGlobalFast(ego.p, ego.d);
}

}  // namespace

PomdpAbtPlanner::PomdpAbtPlanner(PomdpAbtParams params) : params_(std::move(params)) {
  std::string error;
  if (!params_.IsValid(&error)) throw std::invalid_argument(error);
}

PomdpAbtPlanner::~PomdpAbtPlanner() = default;

void PomdpAbtPlanner::DoReset(std::uint64_t seed, const ScenarioContext& context) {
  if (context.road == nullptr) throw std::invalid_argument("pomdp_abt: the context has no road");
  context_ = context;
  seed_ = seed;
  solver_.reset();
  model_ = std::make_unique<MergingModel>(*context.road, context.target_lane,
                                          context.control_period, context.ego_length,
                                          context.ego_width, context.limits, params_);
  solver_ = std::make_unique<abt::Solver<MergingModel>>(*model_, params_.Solver());
  // Size the solver's pools here, outside the timed planning calls, on a placeholder belief
  // (no vehicles); the first call rebuilds the belief from its measurement.
  MergeMeasurement placeholder;
  placeholder.ego = EgoState{0.0, 0.0, 0.0, context.target_lane};
  model_->SetVehicles(placeholder);
  model_->SetMeasurement(placeholder, 0);
  model_->SetRoot(placeholder.ego, 0.0, 0);
  solver_->Reset(abt::Rng(seed_));
  has_tree_ = false;
  first_reset_ = true;
  last_action_ = -1;
  last_time_ = 0.0;
  last_ego_ = EgoState{};
  time_index_ = 0;
  rebuilds_ = 0;
}

void PomdpAbtPlanner::Rebuild(const MergeMeasurement& measurement) {
  ++time_index_;
  model_->SetVehicles(measurement);
  model_->SetMeasurement(measurement, time_index_);
  model_->SetRoot(measurement.ego, measurement.ego_dtheta, time_index_);
  // The first belief of a run is seeded by the run's seed; later rebuilds continue the stream.
  solver_->Reset(first_reset_ ? abt::Rng(seed_) : solver_->rng());
  first_reset_ = false;
  ++rebuilds_;
}

double PomdpAbtPlanner::OwnBudgetMs() const {
  return params_.solver.time_budget_ms > 0.0 ? params_.solver.time_budget_ms
                                             : std::numeric_limits<double>::infinity();
}

PlanResult PomdpAbtPlanner::DoPlan(const Observation& observation, const PlanningBudget& budget) {
  if (model_ == nullptr) throw std::logic_error("pomdp_abt: Plan before Reset");
  if (observation.road != nullptr && observation.road != context_.road) {
    throw std::invalid_argument("pomdp_abt: the observation's road is not the run's road");
  }
  if (observation.target_lane >= 0 && observation.target_lane != context_.target_lane) {
    throw std::invalid_argument("pomdp_abt: the observation's target lane is not the run's");
  }
  const Road& road = *context_.road;
  const MergeMeasurement measurement = model_->Measure(observation);

  // ---- Belief update with tree reuse, or rebuild.
  int reason = kNone;
  double ego_error = std::numeric_limits<double>::quiet_NaN();
  abt::UpdateStats update;
  if (!has_tree_) {
    reason = kFirstCall;
  } else if (!model_->SameVehicles(measurement)) {
    reason = kVehicleSet;
  } else {
    const bool consecutive =
        std::abs(observation.time - (last_time_ + model_->dt())) <= kTimeTolerance;
    const EgoState predicted = model_->PredictEgo(last_ego_, last_action_);
    ego_error = (EgoPosition(road, predicted) - EgoPosition(road, measurement.ego)).norm();
    if (!consecutive || !(ego_error <= params_.belief.rebuild_ego_error)) reason = kDiscontinuity;
  }
  if (reason == kNone) {
    ++time_index_;
    model_->SetMeasurement(measurement, time_index_);
    model_->BeginUpdate();
    const abt::UpdateResult result = solver_->Update(
        last_action_, model_->MakeObservation(measurement), budget.At(params_.belief.update_share));
    model_->EndUpdate();
    model_->SetRoot(measurement.ego, measurement.ego_dtheta, time_index_);
    update = result.stats;
    if (result.status != abt::UpdateStatus::kOk) reason = kEmpty;
  }
  if (reason != kNone) Rebuild(measurement);

  // ---- Search.
  const double reserve_ms = std::min(kSearchReserveMs, kSearchReserveShare * budget.time_ms);
  const abt::PlanResult plan = solver_->Plan(budget.At(1.0 - reserve_ms / budget.time_ms));
  if (plan.status != abt::PlanStatus::kOk) {
    throw std::runtime_error(std::string("pomdp_abt: the solver returned ") +
                             std::string(abt::ToString(plan.status)));
  }
  const MergingModel::Action& action = model_->action(plan.action);

  PlanResult result;
  result.control.a = action.a;
  result.control.dtheta = action.dtheta;
  auto& stats = result.stats;
  const abt::PlanStats& s = plan.stats;
  const bool rebuilt = reason != kNone;
  stats["episodes"] = s.episodes;
  stats["model_steps"] = static_cast<double>(s.model_steps);
  stats["stop_by_time"] = s.stop_reason == abt::StopReason::kTime ? 1.0 : 0.0;
  stats["tree_belief_nodes"] = s.belief_nodes;
  stats["tree_action_nodes"] = s.action_nodes;
  stats["tree_entries"] = s.entries;
  stats["root_particles"] = s.root_particles;
  stats["particles_kept"] = rebuilt ? 0.0 : update.particles_before;
  stats["particles_replenished"] = rebuilt ? 0.0 : update.particles_replenished;
  stats["particles_from_measurement"] =
      rebuilt ? static_cast<double>(s.root_particles) : update.particles_from_model;
  stats["depleted"] = !rebuilt && update.depleted ? 1.0 : 0.0;
  stats["depletions"] = static_cast<double>(solver_->depletion_count());
  stats["observation_in_tree"] = !rebuilt && update.observation_in_tree ? 1.0 : 0.0;
  stats["belief_rebuilt"] = rebuilt ? 1.0 : 0.0;
  stats["rebuild_reason"] = reason;
  stats["belief_rebuilds"] = rebuilds_;
  stats["vehicles"] = model_->num_vehicles();
  stats["action"] = plan.action;
  stats["action_value"] = s.action_value;
  stats["action_visits"] = s.action_visits;
  if (std::isfinite(ego_error)) stats["ego_prediction_error_m"] = ego_error;
  stats["update_ms"] = rebuilt ? 0.0 : update.elapsed_ms;
  stats["solver_ms"] = s.elapsed_ms;
  stats["update_stopped_by_time"] = !rebuilt && update.replenish_stopped_by_time ? 1.0 : 0.0;

  has_tree_ = true;
  last_action_ = plan.action;
  last_time_ = observation.time;
  last_ego_ = measurement.ego;
  return result;
}

std::unique_ptr<Planner> MakePomdpAbtPlanner(const yaml::RawNode& params) {
  return std::make_unique<PomdpAbtPlanner>(ReadPlannerParams<PomdpAbtParams>(params));
}

}  // namespace merge
