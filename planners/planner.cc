#include "planners/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

namespace merge {

bool Planner::DeclaresStat(std::string_view key) const {
  for (const std::string& declared : StatKeys()) {
    if (!declared.empty() && declared.back() == '*') {
      if (key.starts_with(std::string_view(declared).substr(0, declared.size() - 1))) return true;
    } else if (key == declared) {
      return true;
    }
  }
  return false;
}

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kTimeout: return "timeout";
    case PlanStatus::kError: return "error";
  }
  return "unknown";
}

void Planner::Reset(std::uint64_t seed, const ScenarioContext& context) { DoReset(seed, context); }

PlanResult Planner::Plan(const Observation& observation, const PlanningBudget& budget) {
  const auto start = std::chrono::steady_clock::now();
  PlanningBudget held = budget;
  held.time_ms = std::min(budget.time_ms, OwnBudgetMs());
  held.start = start;
  PlanResult result;
  try {
    result = DoPlan(observation, held);
  } catch (const std::exception& error) {
    result = PlanResult{};
    result.status = PlanStatus::kError;
    result.message = std::string("planner threw: ") + error.what();
  } catch (...) {
    result = PlanResult{};
    result.status = PlanStatus::kError;
    result.message = "planner threw a non-standard exception";
  }
  const auto end = std::chrono::steady_clock::now();
  result.elapsed_ms = std::chrono::duration<double, std::milli>(end - start).count();
  if (result.status != PlanStatus::kError &&
      !(std::isfinite(result.control.a) && std::isfinite(result.control.dtheta))) {
    result.status = PlanStatus::kError;
    result.message = "planner returned a non-finite control";
  }
  result.budget_ms = held.time_ms;
  if (result.status == PlanStatus::kOk && result.elapsed_ms > held.time_ms) {
    result.status = PlanStatus::kTimeout;
  }
  return result;
}

}  // namespace merge
