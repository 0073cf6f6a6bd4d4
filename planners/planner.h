#pragma once
// The one interface every planner implements (after BARK's BehaviorModel and OMPL's
// base::Planner): a non-virtual Plan() that times the call and checks what comes back around a
// protected virtual DoPlan(), so every planner is timed and guarded the same way by construction.

#include <chrono>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "simulation/observation.h"

namespace merge {

/// What a planner is given for one call. The budget covers the whole call -- belief update,
/// preprocessing, search and post-processing -- so a planner that searches reads the clock
/// against Deadline() rather than assuming a quiet machine.
struct PlanningBudget {
  using Clock = std::chrono::steady_clock;
  double time_ms = 1000.0;  ///< wall-clock budget for this call [ms] (steady clock)
  /// When the call started; Planner::Plan sets it before DoPlan (a default value means "now").
  Clock::time_point start{};

  /// start + time_ms.
  Clock::time_point Deadline() const { return At(1.0); }
  /// start + share * time_ms: where a planner ends one phase of its call (e.g. its update).
  Clock::time_point At(double share) const {
    const Clock::time_point begin = start == Clock::time_point{} ? Clock::now() : start;
    const double ms = share * time_ms;
    if (!(ms < 1e12)) return Clock::time_point::max();  // no limit (or none representable)
    return begin + std::chrono::duration_cast<Clock::duration>(
                       std::chrono::duration<double, std::milli>(ms));
  }
  /// Milliseconds left until Deadline() (negative once it has passed).
  double RemainingMs() const {
    return std::chrono::duration<double, std::milli>(Deadline() - Clock::now()).count();
  }
};

enum class PlanStatus {
  kOk,       ///< a control was produced within the budget
  kTimeout,  ///< the call overran its budget (the control is still used: it is what a car
             ///< would have executed late)
  kError,    ///< the planner threw, or returned a non-finite control; the control is not used
};
const char* ToString(PlanStatus status);

/// One point of a planner's predicted ego trajectory (optional output).
struct PlannedPoint {
  double t = 0.0;  ///< [s] after the call
  double x = 0.0;  ///< [m]
  double y = 0.0;  ///< [m]
  double v = 0.0;  ///< [m/s]
};

struct PlanResult {
  PlanStatus status = PlanStatus::kOk;
  EgoControl control;                           ///< a [m/s^2], dtheta [rad]
  std::vector<PlannedPoint> predicted_trajectory;
  std::map<std::string, double> stats;          ///< diagnostics, e.g. "tree_nodes"
  std::string message;                          ///< why, for kError
  double elapsed_ms = 0.0;                      ///< filled in by Planner::Plan
  /// The budget the call was held to [ms], filled in by Planner::Plan: the given budget, or the
  /// planner's own per-call limit (OwnBudgetMs) where that is smaller. A call longer than this
  /// is a timeout and, in the runner, a deadline miss.
  double budget_ms = 0.0;
};

/// What a planner knows about a scenario before the first call.
struct ScenarioContext {
  std::string scenario_name;
  const Road* road = nullptr;   ///< outlives the run
  int target_lane = -1;         ///< mu_des
  double control_period = 1.0;  ///< [s] between planning calls
  VehicleLimits limits;
  double ego_length = 4.5;      ///< [m]
  double ego_width = 2.0;       ///< [m]
  /// The budget each planning call of the run will get [ms] (0: not known). Lets a planner
  /// size its memory at Reset, outside the timed calls.
  double budget_ms = 0.0;
};

class Planner {
 public:
  virtual ~Planner() = default;

  /// Prepares for a new run. `seed` seeds the planner's own random stream (the runner derives it
  /// from the experiment seed, the planner's name, the scenario and the run index).
  void Reset(std::uint64_t seed, const ScenarioContext& context);

  /// Plans one control. Never throws: an exception from DoPlan becomes kError with its message, a
  /// non-finite control becomes kError, and a call longer than its budget -- min(budget.time_ms,
  /// OwnBudgetMs()) -- becomes kTimeout. DoPlan gets that budget with its start time set.
  PlanResult Plan(const Observation& observation, const PlanningBudget& budget);

  /// The registry type name, e.g. "idm_mobil".
  virtual std::string type() const = 0;

  /// The keys this planner's PlanResult::stats may hold, each named once here. An entry ending in
  /// '*' names a family by its prefix ("candidate*": candidate0_cost, candidate1_gap, ...). The
  /// conformance suite fails a planner that reports a key it does not declare, and tests read
  /// stats through a helper that fails for an undeclared key: a mistyped key is an error, not a
  /// silent NaN. A planner without stats declares none.
  virtual std::vector<std::string> StatKeys() const { return {}; }
  /// Whether `key` is one of StatKeys() or of a family there.
  bool DeclaresStat(std::string_view key) const;

  /// The planner's own per-call wall-clock limit [ms] where its parameters set one (pomdp_abt's
  /// solver.time_budget_ms); +inf when it has none. A call is held to the smaller of this and the
  /// runner's budget, so a call over its own limit counts as a deadline miss too.
  virtual double OwnBudgetMs() const { return std::numeric_limits<double>::infinity(); }

 protected:
  /// Required. Called by Reset; clear all state of the previous run here.
  virtual void DoReset(std::uint64_t seed, const ScenarioContext& context) = 0;
  /// Required. Produce a control for `observation`; may throw on internal errors.
  virtual PlanResult DoPlan(const Observation& observation, const PlanningBudget& budget) = 0;
};

}  // namespace merge
