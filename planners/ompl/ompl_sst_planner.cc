// The "ompl_sst" planner (ompl_sst_planner.h): its corridor cache and DoPlan, the sequence of the
// call's phases (ompl_sst_internal.h).
#include "planners/ompl/ompl_sst_planner.h"

#include <ompl/util/Console.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "planners/ompl/ompl_sst_internal.h"
#include "planners/registry.h"

namespace merge {

using ompl_sst_internal::BrakeAndKeepLane;
using ompl_sst_internal::CallContext;
using ompl_sst_internal::Candidates;
using ompl_sst_internal::CheapestGoalPlan;
using ompl_sst_internal::Choice;
using ompl_sst_internal::ChooseSafestPlan;
using ompl_sst_internal::ExecutePlan;
using ompl_sst_internal::GapBias;
using ompl_sst_internal::HeadwayScale;
using ompl_sst_internal::kSourceWarmStart;
using ompl_sst_internal::MakeGapBias;
using ompl_sst_internal::MakeTimeGrid;
using ompl_sst_internal::MergeUrgency;
using ompl_sst_internal::PolicyView;
using ompl_sst_internal::RampEndAhead;
using ompl_sst_internal::Reach;
using ompl_sst_internal::RecordSeedStats;
using ompl_sst_internal::RuleSeeds;
using ompl_sst_internal::RunSst;
using ompl_sst_internal::SearchReach;
using ompl_sst_internal::SeedPolicyFor;
using ompl_sst_internal::Stats;
using ompl_sst_internal::TimeGrid;
using ompl_sst_internal::ValidateObservation;
using ompl_sst_internal::WarmStart;

// ---- Planner ------------------------------------------------------------------------------------

struct OmplSstPlanner::Corridors {
  struct Entry {
    const Road* road;
    int target;
    int merge;
    Side side;
    std::unique_ptr<MergeCorridor> corridor;
  };
  std::vector<Entry> entries;
  const Entry* last = nullptr;  // the one used at the previous call
};

OmplSstPlanner::OmplSstPlanner(OmplSstParams params)
    : params_(std::move(params)), corridors_(std::make_unique<Corridors>()) {
  std::string error;
  if (!params_.IsValid(&error)) throw std::invalid_argument(error);
  // OMPL logs every solve at INFO level; keep warnings and errors only (process-wide setting).
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
}

OmplSstPlanner::~OmplSstPlanner() = default;

void OmplSstPlanner::DoReset(std::uint64_t seed, const ScenarioContext& context) {
  context_ = context;
  engine_.seed(seed);
  corridors_ = std::make_unique<Corridors>();
  previous_plan_.clear();
  previous_time_ = 0.0;
  calls_ = 0;
  failed_calls_ = 0;
}

const MergeCorridor& OmplSstPlanner::CorridorFor(const Observation& observation) {
  const Road& road = *observation.road;
  const int target = observation.target_lane;
  const EgoState& ego = observation.ego.state;
  int merge = -1;
  Side side = Side::kRight;  // side of the target lane on which the merge lane lies
  if (ego.lane != target) {
    merge = ego.lane;
    if (road.NeighborAt(ego.lane, Side::kLeft, ego.p) == target) {
      side = Side::kRight;
    } else if (road.NeighborAt(ego.lane, Side::kRight, ego.p) == target) {
      side = Side::kLeft;
    } else {
      side = road.MapToLane(ego.lane, ego.p, ego.d, target).d <= 0.0 ? Side::kRight : Side::kLeft;
    }
  } else if (corridors_->last != nullptr && corridors_->last->target == target &&
             corridors_->last->road == &road) {
    return *corridors_->last->corridor;  // merged: keep the corridor of the lane we came from
  } else if (const auto right = road.NeighborAt(target, Side::kRight, ego.p)) {
    merge = *right;
    side = Side::kRight;
  } else if (const auto left = road.NeighborAt(target, Side::kLeft, ego.p)) {
    merge = *left;
    side = Side::kLeft;
  }
  for (const Corridors::Entry& entry : corridors_->entries) {
    if (entry.road == &road && entry.target == target && entry.merge == merge &&
        entry.side == side) {
      corridors_->last = &entry;
      return *entry.corridor;
    }
  }
  const double width = observation.ego.width;
  corridors_->entries.push_back(
      Corridors::Entry{&road, target, merge, side,
                       std::make_unique<MergeCorridor>(road, target, merge, side, width,
                                                       params_.model.usable_width_margin)});
  corridors_->last = &corridors_->entries.back();
  return *corridors_->last->corridor;
}

PlanResult OmplSstPlanner::DoPlan(const Observation& observation, const PlanningBudget& budget) {
  const auto call_start = std::chrono::steady_clock::now();
  ValidateObservation(observation);
  const Road& road = *observation.road;
  const EgoObservation& ego = observation.ego;
  const VehicleLimits& limits = observation.limits;
  const double period =
      observation.control_period > 0.0 ? observation.control_period : context_.control_period;
  const SpaceTimeMergeParams& model = params_.model;

  // ---- The merge policy's view of the call, the urgency of a forced merge, the time grid.
  const MergePolicyParams policy = SeedPolicyFor(params_, period);
  const MergeScene scene(observation, observation.target_lane, policy.Scene());
  const MergeUrgency urgency(scene);
  const TimeGrid grid = MakeTimeGrid(model, params_.max_motion_duration, period);

  // ---- The search problem in the target lane's frame, against the predicted traffic (its
  // headway shrunk by the urgency).
  const MergeCorridor& corridor = CorridorFor(observation);
  const OrientedBox ego_now = BoxAt(VehiclePose{ego.position, ego.heading}, ego.length, ego.width);
  const PredictedTraffic traffic(
      road, observation.others, model, grid.check, grid.prediction_steps, &ego_now,
      HeadwayScale(urgency, ego.state, grid, params_.headway_urgency_shrink));
  const SpaceTimeMergeProblem problem(road, corridor, traffic, model, limits, ego.length,
                                      ego.width);
  const SpaceTimeState start = problem.StartState(observation);
  const CallContext call{observation, limits, model, corridor, problem, start, period, grid};

  PlanResult result;
  Stats& stats = result.stats;
  stats["start_invalid"] = traffic.Overlaps(problem.EgoBox(start), 0) ? 1.0 : 0.0;
  const double ramp_end = RampEndAhead(call);
  if (std::isfinite(ramp_end)) stats["merge_lane_end_m"] = ramp_end - start.p;
  stats["urgency"] = urgency.At(ego.state.p);
  const PolicyEgo policy_ego{ego.state, ego.a, ego.dtheta, ego.length, ego.width};
  const PolicyView view{scene, policy, policy_ego,
                        ReachableGaps(scene, policy, policy_ego, limits)};
  stats["reachable_gaps"] = static_cast<double>(view.reachable.size());

  // ---- Candidates besides SST's (their time counts against its budget), then SST's own.
  Candidates candidates;
  if (params_.warm_start) candidates.warm = WarmStart(call, previous_plan_, previous_time_);
  if (params_.rule_seeds) candidates.seeds = RuleSeeds(call, view, params_.seed_gaps);
  RecordSeedStats(candidates.seeds, &stats);
  const GapBias bias = MakeGapBias(call, view, params_.gap_bias_probability);
  const Reach reach = SearchReach(call);
  candidates.sst = RunSst(call, reach, bias, params_, call_start, budget, &engine_, &stats);

  // ---- The cheapest goal-reaching plan; none: the safest plan (the fallback).
  Choice choice = CheapestGoalPlan(candidates);
  const bool plan_found = choice.plan != nullptr;
  if (!plan_found) ChooseSafestPlan(call, params_.fallback_decel, candidates, &choice, &stats);

  ++calls_;
  if (!plan_found) ++failed_calls_;
  stats["plan_found"] = plan_found ? 1.0 : 0.0;
  stats["fallback"] = plan_found ? 0.0 : 1.0;
  stats["failure_rate"] = static_cast<double>(failed_calls_) / static_cast<double>(calls_);
  stats["plan_source"] = static_cast<double>(choice.source);
  stats["warm_start_used"] = choice.source == kSourceWarmStart ? 1.0 : 0.0;

  if (choice.plan != nullptr) {
    ExecutePlan(call, choice, plan_found, &result);
    previous_plan_ = *choice.plan;
    previous_time_ = observation.time;
    return result;
  }
  // ---- Nothing valid for even a period.
  BrakeAndKeepLane(call, ramp_end, params_, &result.control);
  previous_plan_.clear();
  return result;
}

std::unique_ptr<Planner> MakeOmplSstPlanner(const yaml::RawNode& params) {
  return std::make_unique<OmplSstPlanner>(ReadPlannerParams<OmplSstParams>(params));
}

}  // namespace merge
