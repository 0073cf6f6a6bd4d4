// The end of an "ompl_sst" call (ompl_sst_internal.h): the choice among the candidate plans, the
// fallback when none reaches the goal, and the executed control.
#include "planners/ompl/ompl_sst_internal.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

namespace merge::ompl_sst_internal {
namespace {

// Lateral command keeping the ego's own lane (offset `error` from its centre) [rad].
double KeepLane(double error, double v, double period, double k_lateral, double dtheta_max) {
  const double v_eff = std::max(v, 1.0);
  const double magnitude = std::abs(error);
  if (magnitude == 0.0) return 0.0;
  double theta = std::asin(std::min(1.0, k_lateral * magnitude / v_eff));
  if (period > 0.0) theta = std::min(theta, std::asin(std::min(1.0, magnitude / (v_eff * period))));
  theta = std::min(theta, dtheta_max);
  return error > 0.0 ? -theta : theta;
}

}  // namespace

Choice CheapestGoalPlan(const Candidates& candidates) {
  const std::optional<Replay>& warm = candidates.warm;
  Choice choice;
  const auto consider = [&](const std::vector<PlanMotion>& plan, double cost, int from) {
    if (plan.empty() || (choice.plan != nullptr && !(cost < choice.cost))) return;
    choice.plan = &plan;
    choice.cost = cost;
    choice.source = from;
  };
  if (candidates.sst.plan) consider(*candidates.sst.plan, candidates.sst.cost, kSourceSst);
  if (warm && warm->complete && warm->goal) consider(warm->plan, warm->cost, kSourceWarmStart);
  for (const Replay& seed : candidates.seeds) {
    if (seed.goal) consider(seed.plan, seed.cost, kSourceRuleSeed);
  }
  return choice;
}

// The plan that keeps the ego on the road and clear of the traffic longest -- its valid periods
// (cut at the first invalid one) plus how long the fallback's gentle braking (fallback_decel_mps2)
// after them stays clear (ClearTime over terminal_check_s), so that a plan ending where only an
// emergency stop, or none, avoids a collision or the lane's end does not count as safe -- then the
// cheapest. A plan that ends valid is a safe start even if it misses the goal: the next call
// replans from where it leads (and re-checks it as the warm start).
void ChooseSafestPlan(const CallContext& call, double fallback_decel, const Candidates& candidates,
                      Choice* choice, Stats* stats) {
  const SpaceTimeMergeProblem& problem = call.problem;
  const double period = call.period;
  const Replay* safest = nullptr;
  double safest_time = 0.0;
  const auto consider_safe = [&](const Replay& replay, int from) {
    if (replay.periods() < 1) return;
    const double time =
        replay.periods() * period +
        problem.ClearTime(replay.states.back(), -fallback_decel, call.model.terminal_check);
    if (safest != nullptr && (time < safest_time - 1e-9 ||
                              (time < safest_time + 1e-9 && !(replay.cost < safest->cost)))) {
      return;
    }
    safest = &replay;
    safest_time = time;
    choice->source = from;
  };
  if (candidates.sst.approximate) consider_safe(*candidates.sst.approximate, kSourceSst);
  if (candidates.warm) consider_safe(*candidates.warm, kSourceWarmStart);
  for (const Replay& seed : candidates.seeds) consider_safe(seed, kSourceRuleSeed);
  if (safest != nullptr) {
    choice->plan = &safest->plan;
    (*stats)["fallback_safe_s"] = safest_time;
  }
}

void ExecutePlan(const CallContext& call, const Choice& choice, bool goal_reaching,
                 PlanResult* result) {
  const SpaceTimeMergeProblem& problem = call.problem;
  const SpaceTimeState& start = call.start;
  const VehicleLimits& limits = call.limits;
  const std::vector<PlanMotion>* chosen = choice.plan;
  Stats& stats = result->stats;
  if (goal_reaching) stats["solution_cost"] = choice.cost;
  int periods = 0;
  for (const PlanMotion& motion : *chosen) periods += motion.periods;
  stats["plan_duration_s"] = periods * call.period;
  stats["plan_segments"] = static_cast<double>(chosen->size());
  const PlanMotion& first = chosen->front();
  result->control.a = std::clamp(first.a, limits.a_min, limits.a_max);
  result->control.dtheta =
      std::clamp(problem.ToEgoLaneDtheta(call.observation, start,
                                         NextDtheta(start.dtheta, first.dtheta_change, limits)),
                 -limits.dtheta_max, limits.dtheta_max);
  // Predicted trajectory at the check step.
  const auto add_point = [&](const SpaceTimeState& state) {
    const VehiclePose pose = problem.Pose(state);
    result->predicted_trajectory.push_back(
        PlannedPoint{state.t, pose.position.x(), pose.position.y(), state.v});
  };
  SpaceTimeState s = start;
  add_point(s);
  for (const PlanMotion& motion : *chosen) {
    for (int j = 0; j < motion.periods; ++j) {
      const EgoControl control{motion.a, NextDtheta(s.dtheta, motion.dtheta_change, limits)};
      for (int k = 0; k < call.grid.checks_per_period; ++k) {
        s = problem.Propagate(s, control, call.grid.check);
        add_point(s);
      }
    }
  }
}

void BrakeAndKeepLane(const CallContext& call, double ramp_end, const OmplSstParams& params,
                      EgoControl* control) {
  const EgoObservation& ego = call.observation.ego;
  const VehicleLimits& limits = call.limits;
  double decel = params.fallback_decel;
  if (std::isfinite(ramp_end)) {
    const double room = ramp_end - call.start.p - 0.5 * ego.length - 1.0;
    decel = room > 0.0 ? std::max(decel, ego.state.v * ego.state.v / (2.0 * room)) : -limits.a_min;
  }
  control->a = ego.state.v > 0.0 ? std::max(limits.a_min, -decel) : 0.0;
  control->dtheta =
      KeepLane(ego.state.d, ego.state.v, call.period, params.k_lateral, limits.dtheta_max);
}

}  // namespace merge::ompl_sst_internal
