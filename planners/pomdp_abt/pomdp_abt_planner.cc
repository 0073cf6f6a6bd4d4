#include "planners/pomdp_abt/pomdp_abt_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <tbb/parallel_for.h>

#include "planners/registry.h"

namespace merge {
namespace {

// Two planning calls are consecutive when their times differ by the period within this [s].
constexpr double kTimeTolerance = 1e-3;

// The search ends this long before the call's deadline, at most (and at most 5 % of the budget):
// the clock is read every few episodes and the work after the search takes microseconds.
constexpr double kSearchReserveMs = 0.5;
constexpr double kSearchReserveShare = 0.05;

// Episodes per millisecond of search to size the pools for (time-only mode), and the most to
// size them for (each a few hundred bytes in every pool).
constexpr double kEpisodesPerMs = 350.0;
constexpr double kMaxReservedEpisodes = 400000.0;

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
  const int threads = std::max(1, params_.solver.threads);
  // Without an episode limit the budget ends the search: size the pools for the episodes the
  // run's budget will take (kEpisodesPerMs, measured: 250-350 episodes per ms of search on the
  // suite), so that the first call does not grow them while it searches.
  abt::SolverParams solver_params = params_.Solver();
  const double budget_ms = std::min(context.budget_ms > 0.0 ? context.budget_ms : 0.0,
                                    OwnBudgetMs());
  if (params_.solver.episodes == 0 && budget_ms > 0.0) {
    const double expected =
        std::clamp(kEpisodesPerMs * budget_ms / threads, 10000.0, kMaxReservedEpisodes);
    // About 3 model steps (states) per episode (29,000 per 10,000 at Table 1).
    solver_params.reserve_slots = params_.solver.particles + 3 * static_cast<int>(expected);
  }
  workers_.clear();
  workers_.resize(static_cast<std::size_t>(threads));
  for (int k = 0; k < threads; ++k) {
    Worker& worker = workers_[static_cast<std::size_t>(k)];
    // Tree 0 takes the run's seed (the single-tree planner's stream); tree k mixes in k.
    worker.seed = k == 0 ? seed_ : seed_ ^ (0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(k));
    worker.model = std::make_unique<MergingModel>(*context.road, context.target_lane,
                                                  context.control_period, context.ego_length,
                                                  context.ego_width, context.limits, params_);
    worker.solver = std::make_unique<abt::Solver<MergingModel>>(*worker.model, solver_params);
    // Size the solver's pools here, outside the timed planning calls, on a placeholder belief
    // (no vehicles); the first call rebuilds the belief from its measurement.
    MergeMeasurement placeholder;
    placeholder.ego = EgoState{0.0, 0.0, 0.0, context.target_lane};
    worker.model->SetVehicles(placeholder);
    worker.model->SetMeasurement(placeholder, 0);
    worker.model->SetRoot(placeholder.ego, 0.0, 0);
    worker.solver->Reset(abt::Rng(worker.seed));
  }
  has_tree_ = false;
  first_reset_ = true;
  last_action_ = -1;
  last_time_ = 0.0;
  last_ego_ = EgoState{};
  time_index_ = 0;
  rebuilds_ = 0;
}

void PomdpAbtPlanner::Rebuild(Worker& worker, const MergeMeasurement& measurement,
                              int time_index) {
  worker.model->SetVehicles(measurement);
  worker.model->SetMeasurement(measurement, time_index);
  worker.model->SetRoot(measurement.ego, measurement.ego_dtheta, time_index);
  // The first belief of a run is seeded by the run's seed; later rebuilds continue the stream.
  worker.solver->Reset(first_reset_ ? abt::Rng(worker.seed) : worker.solver->rng());
}

void PomdpAbtPlanner::RunWorker(Worker& worker, const MergeMeasurement& measurement, int reason,
                                int time_index, const PlanningBudget& budget) {
  MergingModel& model = *worker.model;
  worker.update = abt::UpdateResult{};
  if (reason == kNone) {
    model.SetMeasurement(measurement, time_index);
    model.BeginUpdate();
    worker.update = worker.solver->Update(last_action_, model.MakeObservation(measurement),
                                          budget.At(params_.belief.update_share));
    model.EndUpdate();
    model.SetRoot(measurement.ego, measurement.ego_dtheta, time_index);
  }
  if (reason != kNone || worker.update.status != abt::UpdateStatus::kOk) {
    Rebuild(worker, measurement, time_index);
  }
  const double reserve_ms = std::min(kSearchReserveMs, kSearchReserveShare * budget.time_ms);
  worker.plan = worker.solver->Plan(budget.At(1.0 - reserve_ms / budget.time_ms));
}

double PomdpAbtPlanner::OwnBudgetMs() const {
  return params_.solver.time_budget_ms > 0.0 ? params_.solver.time_budget_ms
                                             : std::numeric_limits<double>::infinity();
}

PlanResult PomdpAbtPlanner::DoPlan(const Observation& observation, const PlanningBudget& budget) {
  if (workers_.empty()) throw std::logic_error("pomdp_abt: Plan before Reset");
  if (observation.road != nullptr && observation.road != context_.road) {
    throw std::invalid_argument("pomdp_abt: the observation's road is not the run's road");
  }
  if (observation.target_lane >= 0 && observation.target_lane != context_.target_lane) {
    throw std::invalid_argument("pomdp_abt: the observation's target lane is not the run's");
  }
  const Road& road = *context_.road;
  Worker& first = workers_[0];
  MergingModel& model = *first.model;
  const MergeMeasurement measurement = model.Measure(observation);

  // ---- Belief update with tree reuse, or rebuild (decided once, for every tree).
  int reason = kNone;
  double ego_error = std::numeric_limits<double>::quiet_NaN();
  if (!has_tree_) {
    reason = kFirstCall;
  } else if (!model.SameVehicles(measurement)) {
    reason = kVehicleSet;
  } else {
    const bool consecutive =
        std::abs(observation.time - (last_time_ + model.dt())) <= kTimeTolerance;
    const EgoState predicted = model.PredictEgo(last_ego_, last_action_);
    ego_error = (EgoPosition(road, predicted) - EgoPosition(road, measurement.ego)).norm();
    if (!consecutive || !(ego_error <= params_.belief.rebuild_ego_error)) reason = kDiscontinuity;
  }
  const int time_index = ++time_index_;

  // ---- Update and search, one tree per thread.
  if (workers_.size() == 1) {
    RunWorker(first, measurement, reason, time_index, budget);
  } else {
    tbb::parallel_for(std::size_t{0}, workers_.size(), [&](std::size_t k) {
      RunWorker(workers_[k], measurement, reason, time_index, budget);
    });
  }
  if (reason == kNone && first.update.status != abt::UpdateStatus::kOk) reason = kEmpty;
  const bool rebuilt = reason != kNone;
  if (rebuilt) ++rebuilds_;
  first_reset_ = false;
  for (const Worker& worker : workers_) {
    if (worker.plan.status != abt::PlanStatus::kOk) {
      throw std::runtime_error(std::string("pomdp_abt: the solver returned ") +
                               std::string(abt::ToString(worker.plan.status)));
    }
  }
  const abt::UpdateStats& update = first.update.stats;
  const abt::PlanStats& s = first.plan.stats;

  // ---- The action: the single tree's, or the best pooled root action.
  int chosen = first.plan.action;
  double chosen_value = s.action_value;
  double chosen_visits = s.action_visits;
  double episodes = s.episodes;
  double model_steps = static_cast<double>(s.model_steps);
  if (workers_.size() > 1) {
    episodes = 0.0;
    model_steps = 0.0;
    for (const Worker& worker : workers_) {
      episodes += worker.plan.stats.episodes;
      model_steps += static_cast<double>(worker.plan.stats.model_steps);
    }
    double best_mean = -std::numeric_limits<double>::infinity();
    double best_visits = 0.0;
    for (int a = 0; a < first.solver->num_actions(); ++a) {
      double visits = 0.0, sum = 0.0;
      for (const Worker& worker : workers_) {
        const abt::ActionValue value = worker.solver->RootActionValue(a);
        visits += value.visits;
        sum += value.visits * value.mean;
      }
      if (visits == 0.0) continue;
      const double mean = sum / visits;
      if (mean > best_mean || (mean == best_mean && visits > best_visits)) {
        chosen = a;
        best_mean = mean;
        best_visits = visits;
      }
    }
    chosen_value = best_mean;
    chosen_visits = best_visits;
  }
  const MergingModel::Action& action = model.action(chosen);

  PlanResult result;
  result.control.a = action.a;
  result.control.dtheta = action.dtheta;
  auto& stats = result.stats;
  stats["episodes"] = episodes;
  stats["model_steps"] = model_steps;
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
  stats["depletions"] = static_cast<double>(first.solver->depletion_count());
  stats["observation_in_tree"] = !rebuilt && update.observation_in_tree ? 1.0 : 0.0;
  stats["belief_rebuilt"] = rebuilt ? 1.0 : 0.0;
  stats["rebuild_reason"] = reason;
  stats["belief_rebuilds"] = rebuilds_;
  stats["vehicles"] = model.num_vehicles();
  stats["action"] = chosen;
  stats["action_value"] = chosen_value;
  stats["action_visits"] = chosen_visits;
  if (std::isfinite(ego_error)) stats["ego_prediction_error_m"] = ego_error;
  stats["update_ms"] = rebuilt ? 0.0 : update.elapsed_ms;
  stats["solver_ms"] = s.elapsed_ms;
  stats["update_stopped_by_time"] = !rebuilt && update.replenish_stopped_by_time ? 1.0 : 0.0;
  if (workers_.size() > 1) stats["threads"] = static_cast<double>(workers_.size());
  stats["reused_episodes"] = s.reused_episodes;

  has_tree_ = true;
  last_action_ = chosen;
  last_time_ = observation.time;
  last_ego_ = measurement.ego;
  return result;
}

std::unique_ptr<Planner> MakePomdpAbtPlanner(const yaml::RawNode& params) {
  return std::make_unique<PomdpAbtPlanner>(ReadPlannerParams<PomdpAbtParams>(params));
}

}  // namespace merge
