// Non-template parts of the ABT solver: parameter validation and enum names.

#include <cmath>
#include <string>
#include <string_view>

#include "planners/pomdp_abt/solver/solver_params.h"
#include "planners/pomdp_abt/solver/solver_stats.h"

namespace merge::abt {
namespace {

bool Fail(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
  return false;
}

}  // namespace

bool SolverParams::IsValid(std::string* error) const {
  if (episodes < 0) return Fail(error, "episodes = " + std::to_string(episodes) + " < 0");
  if (!(time_budget_ms >= 0.0) || !std::isfinite(time_budget_ms)) {
    return Fail(error, "time_budget_ms = " + std::to_string(time_budget_ms) +
                           " must be finite and >= 0");
  }
  if (episodes == 0 && time_budget_ms == 0.0 && !deadline_from_caller) {
    return Fail(error, "episodes = 0 and time_budget_ms = 0: Plan() would never stop");
  }
  if (max_depth < 1) return Fail(error, "max_depth = " + std::to_string(max_depth) + " < 1");
  if (!(ucb_c >= 0.0) || !std::isfinite(ucb_c)) {
    return Fail(error, "ucb_c = " + std::to_string(ucb_c) + " must be finite and >= 0");
  }
  if (!(discount > 0.0 && discount <= 1.0)) {
    return Fail(error, "discount = " + std::to_string(discount) + " not in (0, 1]");
  }
  if (num_particles < 1) {
    return Fail(error, "num_particles = " + std::to_string(num_particles) + " < 1");
  }
  if (!(observation_threshold >= 0.0)) {
    return Fail(error, "observation_threshold = " + std::to_string(observation_threshold) +
                           " < 0");
  }
  if (!(replenish_attempts_per_particle >= 0.0) ||
      !std::isfinite(replenish_attempts_per_particle)) {
    return Fail(error, "replenish_attempts_per_particle = " +
                           std::to_string(replenish_attempts_per_particle) +
                           " must be finite and >= 0");
  }
  if (reserve_slots < 0) {
    return Fail(error, "reserve_slots = " + std::to_string(reserve_slots) + " < 0");
  }
  return true;
}

std::string_view ToString(EpisodeEnd episode_end) {
  switch (episode_end) {
    case EpisodeEnd::kAfterNewAction: return "after_new_action";
    case EpisodeEnd::kAtDepth: return "at_depth";
  }
  return "unknown";
}

std::string_view ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kEmptyBelief: return "empty_belief";
    case PlanStatus::kTerminalBelief: return "terminal_belief";
  }
  return "unknown";
}

std::string_view ToString(UpdateStatus status) {
  switch (status) {
    case UpdateStatus::kOk: return "ok";
    case UpdateStatus::kEmptyBelief: return "empty_belief";
  }
  return "unknown";
}

std::string_view ToString(BudgetMode mode) {
  switch (mode) {
    case BudgetMode::kEpisodes: return "episodes";
    case BudgetMode::kTime: return "time";
    case BudgetMode::kEpisodesOrTime: return "episodes_or_time";
  }
  return "unknown";
}

std::string_view ToString(StopReason reason) {
  switch (reason) {
    case StopReason::kEpisodes: return "episodes";
    case StopReason::kTime: return "time";
  }
  return "unknown";
}

}  // namespace merge::abt
