// The phases of an "ompl_sst" call before the search (ompl_sst_internal.h): its set-up (time grid,
// headway urgency, search bounds, sampling bias) and the candidates that need no OMPL (warm start,
// rule seeds).
#include "planners/ompl/ompl_sst_internal.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "planners/common/gap_acceptance.h"
#include "planners/common/rollout.h"

namespace merge::ompl_sst_internal {
namespace {

// A rule rollout (one control per period, dtheta in the ego's lane at each state) as a plan:
// dtheta changed per period in the target lane's frame, the change capped at max_change (the
// search's control space); consecutive periods with the same control merged into one motion of
// at most max_periods, as SST holds a control.
std::vector<PlanMotion> SeedPlan(const RolloutResult& rollout, const SpaceTimeMergeProblem& problem,
                                 const SpaceTimeState& start, double max_change, int max_periods) {
  std::vector<PlanMotion> plan;
  double held = start.dtheta;
  for (std::size_t k = 0; k < rollout.controls.size(); ++k) {
    const EgoControl& u = rollout.controls[k];
    const double wanted = problem.ToTargetLaneDtheta(rollout.states[k], u.dtheta);
    const double change = std::clamp(wanted - held, -max_change, max_change);
    held = NextDtheta(held, change, problem.limits());
    if (!plan.empty() && plan.back().a == u.a && plan.back().dtheta_change == change &&
        plan.back().periods < max_periods) {
      ++plan.back().periods;
    } else {
      plan.push_back(PlanMotion{u.a, change, 1});
    }
  }
  return plan;
}

}  // namespace

// ---- The call's set-up --------------------------------------------------------------------------

void ValidateObservation(const Observation& observation) {
  if (observation.road == nullptr) throw std::invalid_argument("observation without a road");
  const Road& road = *observation.road;
  const EgoObservation& ego = observation.ego;
  if (ego.state.lane < 0 || ego.state.lane >= road.num_lanes() || observation.target_lane < 0 ||
      observation.target_lane >= road.num_lanes()) {
    throw std::invalid_argument("ego lane or target lane is not a lane of the road");
  }
}

MergePolicyParams SeedPolicyFor(const OmplSstParams& params, double period) {
  MergePolicyParams policy = params.seed_policy;
  policy.dtheta_rate_max =
      std::min(policy.dtheta_rate_max, params.model.max_dtheta_change / period);
  return policy;
}

MergeUrgency::MergeUrgency(const MergeScene& scene)
    : scene_(&scene),
      forced_(scene.needs_change() && std::isfinite(scene.deadline()) &&
              std::isfinite(scene.change_from())) {}

double MergeUrgency::At(double p) const {
  return forced_ ? ForcedMergeUrgency(p, scene_->change_from(), scene_->deadline()) : 0.0;
}

TimeGrid MakeTimeGrid(const SpaceTimeMergeParams& model, double max_motion_duration,
                      double period) {
  TimeGrid grid;
  grid.checks_per_period = std::max(1, static_cast<int>(std::lround(period / model.check_step)));
  grid.check = period / grid.checks_per_period;
  grid.max_periods = std::max(1, static_cast<int>(std::lround(max_motion_duration / period)));
  grid.prediction_steps =
      static_cast<int>(std::ceil(
          (model.horizon_s + grid.max_periods * period + model.terminal_check) / grid.check)) +
      1;
  grid.t_end = model.horizon_s + grid.max_periods * period;
  return grid;
}

std::vector<double> HeadwayScale(const MergeUrgency& urgency, const EgoState& ego,
                                 const TimeGrid& grid, double headway_urgency_shrink) {
  std::vector<double> headway_scale(grid.prediction_steps + 1, 1.0);
  for (int k = 0; k <= grid.prediction_steps; ++k) {
    headway_scale[k] = 1.0 - headway_urgency_shrink * urgency.At(ego.p + ego.v * k * grid.check);
  }
  return headway_scale;
}

double RampEndAhead(const CallContext& call) {
  double ramp_end = std::numeric_limits<double>::quiet_NaN();
  if (call.observation.ego.state.lane != call.observation.target_lane) {
    if (const std::optional<double> end = call.corridor.RampEnd(call.start.p)) ramp_end = *end;
  }
  return ramp_end;
}

// ---- Candidates and search bounds ---------------------------------------------------------------

Replay ReplayPlan(const SpaceTimeMergeProblem& problem, const SpaceTimeState& start,
                  const std::vector<PlanMotion>& plan, double period, bool stop_at_goal) {
  Replay replay;
  replay.states.push_back(start);
  SpaceTimeState s = start;
  for (const PlanMotion& motion : plan) {
    const SpaceTimeState from = s;
    int done = 0;
    bool invalid = false;
    while (done < motion.periods && !replay.goal) {
      const EgoControl control{motion.a,
                               NextDtheta(s.dtheta, motion.dtheta_change, problem.limits())};
      const std::optional<SpaceTimeState> next = problem.Advance(s, control, period);
      if (!next) {
        invalid = true;
        break;
      }
      s = *next;
      ++done;
      replay.states.push_back(s);
      replay.goal = stop_at_goal && problem.InGoal(s);
    }
    if (done > 0) {
      replay.plan.push_back(PlanMotion{motion.a, motion.dtheta_change, done});
      replay.cost += problem.MotionCost(from, s);
    }
    if (invalid) return replay;
    if (replay.goal) break;
  }
  replay.complete = true;
  if (!stop_at_goal) replay.goal = replay.periods() > 0 && problem.InGoal(s);
  return replay;
}

std::optional<Replay> WarmStart(const CallContext& call,
                                const std::vector<PlanMotion>& previous_plan,
                                double previous_time) {
  if (previous_plan.empty()) return std::nullopt;
  const SpaceTimeMergeProblem& problem = call.problem;
  const SpaceTimeMergeParams& model = call.model;
  const VehicleLimits& limits = call.limits;
  const double period = call.period;
  int elapsed = static_cast<int>(std::lround((call.observation.time - previous_time) / period));
  std::vector<PlanMotion> plan;
  for (PlanMotion motion : previous_plan) {
    const int dropped = std::clamp(elapsed, 0, motion.periods);
    elapsed -= dropped;
    motion.periods -= dropped;
    if (motion.periods > 0) plan.push_back(motion);
  }
  if (plan.empty()) return std::nullopt;
  Replay replay = ReplayPlan(problem, call.start, plan, period, /*stop_at_goal=*/false);
  while (replay.complete && !replay.goal) {
    const SpaceTimeState end = replay.states.back();
    if (end.t + period > model.horizon_s + 1e-9 || std::abs(end.dtheta) > model.max_dtheta_change) {
      break;
    }
    const PlanMotion tail{0.0, -end.dtheta, 1};
    const std::optional<SpaceTimeState> next = problem.Advance(
        end, EgoControl{0.0, NextDtheta(end.dtheta, tail.dtheta_change, limits)}, period);
    if (!next) break;
    replay.plan.push_back(tail);
    replay.states.push_back(*next);
    replay.cost += problem.MotionCost(end, *next);
    replay.goal = problem.InGoal(*next);
  }
  return replay;
}

std::vector<Replay> RuleSeeds(const CallContext& call, const PolicyView& view, int seed_gaps) {
  const MergeScene& scene = view.scene;
  const std::vector<ReachableGap>& reachable = view.reachable;
  const EgoObservation& ego = call.observation.ego;
  const SpaceTimeMergeProblem& problem = call.problem;
  const double period = call.period;
  std::vector<Replay> seeds;
  std::vector<MergeProposal> proposals = {MergeProposal{}};
  if (scene.needs_change() && ego.state.lane == scene.source_lane()) {
    const std::size_t gaps = std::min(reachable.size(), static_cast<std::size_t>(seed_gaps));
    for (std::size_t g = 0; g < gaps; ++g) {
      MergeProposal fixed;
      fixed.gap = reachable[g].gap;
      proposals.push_back(fixed);
    }
    MergeProposal stay;
    stay.merge = false;
    proposals.push_back(stay);
  }
  const RolloutParams rollout_params{call.model.horizon_s, period, period};
  std::vector<std::vector<PlanMotion>> plans;
  for (const MergeProposal& proposal : proposals) {
    const RolloutResult rollout = RolloutMerge(scene, view.policy, proposal, MergePolicyState{},
                                               view.ego, call.limits, rollout_params);
    std::vector<PlanMotion> plan =
        SeedPlan(rollout, problem, call.start, call.model.max_dtheta_change, call.grid.max_periods);
    // Proposals often coincide (no gap open: the policy's own choice is to keep the lane).
    if (std::find(plans.begin(), plans.end(), plan) != plans.end()) continue;
    seeds.push_back(ReplayPlan(problem, call.start, plan, period, /*stop_at_goal=*/true));
    plans.push_back(std::move(plan));
  }
  return seeds;
}

void RecordSeedStats(const std::vector<Replay>& seeds, Stats* stats) {
  int seeds_valid = 0;
  for (const Replay& seed : seeds) seeds_valid += seed.goal ? 1 : 0;
  (*stats)["rule_seeds"] = static_cast<double>(seeds.size());
  (*stats)["rule_seeds_valid"] = static_cast<double>(seeds_valid);
}

GapBias MakeGapBias(const CallContext& call, const PolicyView& view, double probability) {
  const MergeScene& scene = view.scene;
  const SpaceTimeMergeParams& model = call.model;
  GapBias bias;
  if (scene.next_lane() == call.observation.target_lane && scene.needs_change()) {
    bias.probability = probability;
    bias.vehicles = scene.next_vehicles();
    for (const ReachableGap& gap : view.reachable) {
      bias.gaps.push_back(*gap.gap);
      bias.times.push_back(gap.time);
    }
    bias.ego_length = call.observation.ego.length;
    bias.margin_lon = model.margin_lon;
    bias.margin_lon_growth = model.margin_lon_growth;
    bias.time_headway = model.time_headway;
    bias.lateral_tolerance = model.goal_lateral_tolerance;
    bias.dtheta_tolerance = model.goal_dtheta_tolerance;
    bias.min_plan_duration = model.min_plan_duration;
  }
  return bias;
}

Reach SearchReach(const CallContext& call) {
  const SpaceTimeState& start = call.start;
  const VehicleLimits& limits = call.limits;
  const SpaceTimeMergeParams& model = call.model;
  const MergeCorridor& corridor = call.corridor;
  const EgoObservation& ego = call.observation.ego;
  const Road& road = *call.observation.road;
  const double t_end = call.grid.t_end;
  Reach reach;
  reach.start = start;
  reach.a_min = limits.a_min;
  reach.a_max = limits.a_max;
  reach.v_max = std::max(model.v_max, start.v);
  reach.dtheta_max = limits.dtheta_max;
  reach.horizon = model.horizon_s;
  const double p_hi = start.p + reach.PHigh(t_end);
  const double edge = corridor.OuterEdge(start.p - ego.length, p_hi + ego.length);
  const double far = (corridor.ramp_side() == Side::kLeft ? -0.5 : 0.5) *
                     road.lane(call.observation.target_lane).WidthFast(start.p);
  reach.d_low = std::min(std::min(edge, far) + 0.5 * ego.width, start.d);
  reach.d_high = std::max(std::max(edge, far) - 0.5 * ego.width, start.d);
  return reach;
}

}  // namespace merge::ompl_sst_internal
