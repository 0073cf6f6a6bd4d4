#pragma once
// What the "ompl_sst" planner's files share (internal to planners/ompl/): the phases of one
// planning call (OmplSstPlanner::DoPlan) and the values passed between them. No OMPL type appears
// here; the OMPL search lives in ompl_sst_search.cc behind RunSst.
//
//  - ompl_sst_params.cc: OmplSstParams::IsValid.
//  - ompl_sst_phases.cc: the call's set-up (time grid, headway urgency, search bounds, sampling
//    bias) and the candidates computed before the search (warm start, rule seeds).
//  - ompl_sst_search.cc: the OMPL problem (state and control spaces, samplers, goal, objective),
//    SST's run and its solution.
//  - ompl_sst_fallback.cc: the choice among the candidates, the fallback, the executed control.
//  - ompl_sst_planner.cc: the planner itself (DoPlan: the phases in order).

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "planners/common/gaps.h"
#include "planners/common/merge_policy.h"
#include "planners/common/merge_scene.h"
#include "planners/ompl/ompl_sst_planner.h"
#include "planners/ompl/space_time_merge.h"
#include "planners/planner.h"

namespace merge::ompl_sst_internal {

using Stats = decltype(PlanResult::stats);

// ---- Values shared by the phases ----------------------------------------------------------------

// Where the search may go: times, speeds and positions reachable from the start under the limits.
struct Reach {
  SpaceTimeState start;
  double a_min = -4.0;
  double a_max = 2.0;
  double v_max = 33.3;
  double dtheta_max = 0.0873;
  double d_low = -5.0;
  double d_high = 2.0;
  double horizon = 10.0;

  double VLow(double t) const { return std::max(0.0, start.v + a_min * t); }
  double VHigh(double t) const { return std::max(VLow(t), std::min(v_max, start.v + a_max * t)); }
  // Travel [m] braking as hard as allowed (to a stop) and accelerating up to v_max.
  double PLow(double t) const {
    const double v0 = start.v;
    if (v0 + a_min * t >= 0.0) return v0 * t + 0.5 * a_min * t * t;
    return v0 * v0 / (2.0 * -a_min);
  }
  double PHigh(double t) const {
    const double v0 = start.v;
    if (v0 >= v_max) return v0 * t;
    const double t1 = (v_max - v0) / a_max;
    if (t <= t1) return v0 * t + 0.5 * a_max * t * t;
    return v0 * t1 + 0.5 * a_max * t1 * t1 + v_max * (t - t1);
  }
};

// A goal-like sample inside a gap of the target lane (ompl_sst_planner.h's header comment,
// step 5).
struct GapBias {
  double probability = 0.0;
  std::vector<LaneVehicle> vehicles;  // the target lane's, sorted by p (VehiclesInLane)
  std::vector<Gap> gaps;              // reachable gaps (indices into vehicles) ...
  std::vector<double> times;          // ... and their earliest alignment [s]
  double ego_length = 4.5;
  double margin_lon = 0.5;  // the model's margins and headway keep the ego off the boxes
  double margin_lon_growth = 0.3;
  double time_headway = 0.8;
  double lateral_tolerance = 0.5;  // the goal's tolerances
  double dtheta_tolerance = 0.026;
  double min_plan_duration = 3.0;
};

// A plan re-simulated from a start: `plan` keeps what was replayed -- the valid prefix, up to
// the first goal state if asked -- with the state after every period and the cost (by motion, as
// SST adds it up).
struct Replay {
  std::vector<PlanMotion> plan;
  std::vector<SpaceTimeState> states;  // start, then the end of every valid period
  double cost = 0.0;
  bool complete = false;  // no period was invalid
  bool goal = false;      // the last state lies in the goal region
  int periods() const { return static_cast<int>(states.size()) - 1; }
};

// Where the executed control came from (stat "plan_source").
enum PlanSource { kSourceSst = 0, kSourceWarmStart = 1, kSourceRuleSeed = 2, kSourceBraking = 3 };

// Time grid of a call: OMPL propagates one control period per step; validity is checked every
// `check` seconds within it; a motion lasts 1..max_periods periods.
struct TimeGrid {
  int checks_per_period = 1;
  double check = 0.0;  // [s]
  int max_periods = 1;
  int prediction_steps = 0;  // of the predicted traffic, at `check`
  double t_end = 0.0;        // the latest end of a motion that starts within the horizon [s]
};

// What every phase of one call reads: the observation, the search problem in the target lane's
// frame and its start, the control period and the time grid.
struct CallContext {
  const Observation& observation;
  const VehicleLimits& limits;
  const SpaceTimeMergeParams& model;
  const MergeCorridor& corridor;
  const SpaceTimeMergeProblem& problem;
  const SpaceTimeState& start;
  double period;
  TimeGrid grid;
};

// The merge policy's view of the call: its parameters (heading rate capped, SeedPolicyFor), the
// scene, the ego and the gaps it can reach (rule seeds, sampling bias).
struct PolicyView {
  const MergeScene& scene;
  const MergePolicyParams& policy;
  PolicyEgo ego;
  std::vector<ReachableGap> reachable;
};

// SST's plan (exact), or its node nearest to the goal (approximate; for the fallback only).
struct SstOutcome {
  std::optional<std::vector<PlanMotion>> plan;
  double cost = std::numeric_limits<double>::infinity();
  std::optional<Replay> approximate;
};

// The candidate plans of a call.
struct Candidates {
  std::optional<Replay> warm;  // the previous plan's remainder (warm_start)
  std::vector<Replay> seeds;   // the rule seeds (rule_seeds)
  SstOutcome sst;
};

// The plan to execute: null if none (brake); `cost` is a goal-reaching plan's.
struct Choice {
  const std::vector<PlanMotion>* plan = nullptr;
  double cost = 0.0;
  int source = kSourceBraking;
};

// The heading offset of the period after one held at `dtheta`, changed by `change` (clamped).
inline double NextDtheta(double dtheta, double change, const VehicleLimits& limits) {
  return std::clamp(dtheta + change, -limits.dtheta_max, limits.dtheta_max);
}

// ---- ompl_sst_phases.cc: the call's set-up ------------------------------------------------------

// Throws std::invalid_argument if the observation has no road or its ego or target lane is not a
// lane of the road.
void ValidateObservation(const Observation& observation);

// The merge policy of the rule seeds, its heading rate capped at what the search allows per
// period, so that its rollouts are plans of SST's control space rather than plans the conversion
// has to slow down.
MergePolicyParams SeedPolicyFor(const OmplSstParams& params, double period);

// Forced merging: the predicted vehicles' headway boxes shrink as the merge lane runs out
// (urgency u from where the change becomes allowed to the deadline, at step k where the ego
// would be at its current speed), as the rule planners' critical gaps do; with the full
// 0.8 s no plan fits a dense platoon's 35 m gaps at 23 m/s.
class MergeUrgency {
 public:
  explicit MergeUrgency(const MergeScene& scene);
  // The urgency of the merge at source-lane p (0 unless the merge is forced).
  double At(double p) const;

 private:
  const MergeScene* scene_;
  bool forced_;
};

TimeGrid MakeTimeGrid(const SpaceTimeMergeParams& model, double max_motion_duration, double period);

// The factor of the time headway at each prediction step (PredictedTraffic's headway_scale).
std::vector<double> HeadwayScale(const MergeUrgency& urgency, const EgoState& ego,
                                 const TimeGrid& grid, double headway_urgency_shrink);

// Where the merge lane ends ahead (target frame) while the ego is on it; NaN otherwise.
double RampEndAhead(const CallContext& call);

// ---- ompl_sst_phases.cc: candidates and search bounds -------------------------------------------

// Re-simulates `plan` from `start` (see Replay), stopping at the first goal state if asked.
Replay ReplayPlan(const SpaceTimeMergeProblem& problem, const SpaceTimeState& start,
                  const std::vector<PlanMotion>& plan, double period, bool stop_at_goal);

// The warm start: the previous plan's remainder, extended by straight cruising periods if it ends
// before the goal; nullopt if nothing of it remains.
std::optional<Replay> WarmStart(const CallContext& call,
                                const std::vector<PlanMotion>& previous_plan, double previous_time);

// The rule seeds: the policy's own choice, each of the `seed_gaps` earliest reachable gaps,
// keeping the lane (the last one matters for the fallback: it is usually the safest plan when no
// gap is open); distinct plans only, each replayed up to its first goal state.
std::vector<Replay> RuleSeeds(const CallContext& call, const PolicyView& view, int seed_gaps);

// Stats "rule_seeds" and "rule_seeds_valid".
void RecordSeedStats(const std::vector<Replay>& seeds, Stats* stats);

// The sampling bias towards the reachable gaps; their vehicles are in the next lane's frame,
// the search's only if that lane is the target lane (otherwise probability 0).
GapBias MakeGapBias(const CallContext& call, const PolicyView& view, double probability);

// The search bounds: reachable speeds and travel from the start, the corridor's lateral extent.
Reach SearchReach(const CallContext& call);

// ---- ompl_sst_search.cc: SST --------------------------------------------------------------------

// Sets up the OMPL problem (state space bounded by `reach`, samplers drawing from `engine`, goal
// and objective of call.problem), runs SST until params.max_iterations or what is left of
// params.budget_fraction of the budget since `call_start`, and returns its solution. Stats
// "nodes_sampled", "propagations", "time_limited", "sst_cost", "solution_found".
SstOutcome RunSst(const CallContext& call, const Reach& reach, const GapBias& bias,
                  const OmplSstParams& params, std::chrono::steady_clock::time_point call_start,
                  const PlanningBudget& budget, std::mt19937_64* engine, Stats* stats);

// ---- ompl_sst_fallback.cc: the choice and the executed control ----------------------------------

// The cheapest goal-reaching plan (ties: SST, then the warm start, then the seeds); none: null.
Choice CheapestGoalPlan(const Candidates& candidates);

// The fallback when no plan reaches the goal: the plan that keeps the ego on the road and clear
// of the traffic longest, then the cheapest (into *choice; unchanged if none is valid for even a
// period). Stat "fallback_safe_s".
void ChooseSafestPlan(const CallContext& call, double fallback_decel, const Candidates& candidates,
                      Choice* choice, Stats* stats);

// Executes *choice.plan (non-null): its first control into result->control, the predicted
// trajectory at the check step, stats "solution_cost" (if goal_reaching), "plan_duration_s",
// "plan_segments".
void ExecutePlan(const CallContext& call, const Choice& choice, bool goal_reaching,
                 PlanResult* result);

// Nothing valid for even a period: brake within the limits (harder if the merge lane ending at
// `ramp_end` requires it), keep the lane.
void BrakeAndKeepLane(const CallContext& call, double ramp_end, const OmplSstParams& params,
                      EgoControl* control);

}  // namespace merge::ompl_sst_internal
