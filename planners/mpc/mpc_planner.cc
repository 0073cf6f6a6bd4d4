// The "mpc" planner (mpc_planner.h): its reset (the corridor cache), DoPlan as the sequence of the
// call's steps (mpc_plan_steps.h) and the steps that set up the call's problem and its result.
#include "planners/mpc/mpc_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "planners/common/merge_scene.h"
#include "planners/mpc/mpc_plan_steps.h"
#include "planners/mpc/mpc_problem.h"

namespace merge {
namespace {

using mpc::BuildCorridorTables;
using mpc::CallSetup;
using mpc::Corridor;
using mpc::kInf;
using mpc::kUnbounded;
using mpc::MpcProblem;

// The observation checked, this call's control limits and the merge frame: the ego's (p, d)
// mapped into the target lane's frame, `side` = -1 if it comes from the target lane's left.
CallSetup MakeCallSetup(const Observation& observation, double context_period,
                        const MpcParams& params, std::chrono::steady_clock::time_point call_start) {
  if (observation.road == nullptr) throw std::invalid_argument("observation without a road");
  const Road& road = *observation.road;
  const EgoObservation& ego = observation.ego;
  const int target_index = observation.target_lane;
  if (ego.state.lane < 0 || ego.state.lane >= road.num_lanes() || target_index < 0 ||
      target_index >= road.num_lanes()) {
    throw std::invalid_argument("ego lane or target lane is not a lane of the road");
  }
  const Lane& target = road.lane(target_index);
  const double period =
      observation.control_period > 0.0 ? observation.control_period : context_period;
  const double dtheta_max = std::min(params.dtheta_max, observation.limits.dtheta_max);
  const double a_min = observation.limits.a_min, a_max = observation.limits.a_max;

  // The merge frame.
  const bool in_target = ego.state.lane == target_index;
  const int source_index = in_target ? -1 : ego.state.lane;
  LanePoint ego_target{ego.state.p, ego.state.d};
  if (!in_target) {
    ego_target = road.MapToLane(ego.state.lane, ego.state.p, ego.state.d, target_index);
  }
  const double side = in_target || ego_target.d <= 0.0 ? 1.0 : -1.0;
  const Side toward_target = side > 0.0 ? Side::kLeft : Side::kRight;  // from the source
  return CallSetup{.call_start = call_start,
                   .observation = observation,
                   .road = road,
                   .ego = ego,
                   .target_index = target_index,
                   .target = target,
                   .period = period,
                   .dtheta_max = dtheta_max,
                   .a_min = a_min,
                   .a_max = a_max,
                   .in_target = in_target,
                   .source_index = source_index,
                   .ego_target = ego_target,
                   .side = side,
                   .toward_target = toward_target};
}

// The knots (the first lasts max(knot, control period) so that it is what the simulator holds;
// a sliver at the end lengthens the last knot) and the integration steps within them.
void BuildKnotsAndSteps(const MpcParams& params, double period, MpcProblem* problem_out) {
  MpcProblem& problem = *problem_out;
  const double first = std::max(params.knot_s, period);
  problem.knot_durations.push_back(std::min(first, params.horizon_s));
  double t = problem.knot_durations.back();
  while (t < params.horizon_s - 1e-9) {
    const double tau = std::min(params.knot_s, params.horizon_s - t);
    if (tau < 0.25 * params.knot_s) {  // a sliver: lengthen the last knot instead
      problem.knot_durations.back() += tau;
    } else {
      problem.knot_durations.push_back(tau);
    }
    t += tau;
  }
  const double dt_nominal = params.knot_s / params.substeps;
  double t_end = 0.0;
  for (int j = 0; j < problem.num_knots(); ++j) {
    const double tau = problem.knot_durations[j];
    const int n = std::max(1, static_cast<int>(std::lround(tau / dt_nominal)));
    for (int k = 0; k < n; ++k) {
      t_end += tau / n;
      problem.steps.push_back(mpc::HorizonStep{j, tau / n, t_end});
    }
  }
}

// The cost weights and the ego's state in the merge frame.
void SetProblemConstants(const MpcParams& params, const CallSetup& call, MpcProblem* problem_out) {
  MpcProblem& problem = *problem_out;
  const EgoObservation& ego = call.ego;
  const double side = call.side;
  mpc::CostWeights& w = problem.weights;
  const double per_deg2 = 1.0 / (yaml::kRadiansPerDegree * yaml::kRadiansPerDegree);
  w.r_vel = params.r_vel;
  w.r_acc = params.r_acc;
  w.r_steer = params.r_steer_per_deg2 * per_deg2;
  w.r_center = params.r_center;
  w.r_cst = params.r_cst;
  w.r_end = params.r_end;
  w.r_dist = params.r_dist;
  w.r_collision = params.r_collision;
  w.r_bounds = params.r_bounds;
  w.r_gap = params.r_gap;
  w.r_acc_rate = params.r_acc_rate;
  w.r_steer_rate = params.r_steer_rate_per_deg2 * per_deg2;
  problem.v_des = params.v_des;
  problem.ego_length = ego.length;
  problem.ego_width = ego.width;
  problem.side = side;
  problem.p0 = call.ego_target.p;
  problem.d0 = side * call.ego_target.d;
  problem.v0 = ego.state.v;
  problem.a_held = ego.a;
  problem.dtheta_held = ego.dtheta;
  problem.in_lane_softness = params.in_lane_softness;
  problem.collision_lon_margin = params.collision_lon_margin;
  problem.collision_lat_margin = params.collision_lat_margin;
  problem.collision_time_gap = params.collision_time_gap;
  problem.dtheta_rate_max = params.dtheta_rate_max;
}

// The ego's reachable set (for pruning vehicle-step pairs and ranking gaps): hard braking to
// full acceleration along the lane, the heading bound across it.
mpc::ReachableSet EgoReachableSet(const CallSetup& call, const MpcProblem& problem) {
  const double a_min = call.a_min, a_max = call.a_max, dtheta_max = call.dtheta_max;
  const int num_steps = static_cast<int>(problem.steps.size());
  std::vector<double> reach_lo(num_steps), reach_hi(num_steps), reach_dlo(num_steps),
      reach_dhi(num_steps);
  for (int k = 0; k < num_steps; ++k) {
    const double t = problem.steps[k].t_end;
    const double v0 = problem.v0;
    const double t_stop = a_min < 0.0 ? v0 / -a_min : kInf;
    const double brake = t < t_stop ? v0 * t + 0.5 * a_min * t * t : 0.5 * v0 * t_stop;
    reach_lo[k] = problem.p0 + brake;
    reach_hi[k] = problem.p0 + v0 * t + 0.5 * std::max(a_max, 0.0) * t * t;
    const double lateral = (v0 + std::max(a_max, 0.0) * t) * t * std::sin(dtheta_max) + 0.5;
    reach_dlo[k] = problem.d0 - lateral;
    reach_dhi[k] = problem.d0 + lateral;
  }
  return mpc::ReachableSet{std::move(reach_lo), std::move(reach_hi), std::move(reach_dlo),
                           std::move(reach_dhi)};
}

// The chosen candidate's first knot as the control, its rollout as the predicted trajectory and
// the stats documented at MpcPlanner::DoPlan.
PlanResult MakePlanResult(const CallSetup& call, const MpcProblem& problem,
                          const mpc::SolveOutcome& outcome, const mpc::Candidate& best,
                          double urgency, const std::vector<mpc::PredictedVehicle>& vehicles) {
  const double a_min = call.a_min, a_max = call.a_max, dtheta_max = call.dtheta_max;
  const double horizon = problem.steps.back().t_end;
  const std::vector<mpc::Candidate>& candidates = outcome.candidates;
  PlanResult result;
  result.control.a = std::clamp(best.a[0], a_min, a_max);
  result.control.dtheta = std::clamp(best.dtheta[0], -dtheta_max, dtheta_max);
  result.predicted_trajectory = best.check.trajectory;
  auto& stats = result.stats;
  stats["gaps"] = static_cast<double>(candidates.size());
  stats["chosen_gap"] = best.gap->index;
  stats["urgency"] = urgency;
  const auto [leader_id, follower_id] = mpc::GapKey(*best.gap, vehicles);
  stats["gap_leader_id"] = leader_id;
  stats["gap_follower_id"] = follower_id;
  stats["iterations"] = best.report.iterations;
  stats["iterations_total"] = outcome.iterations_total;
  stats["initial_cost"] = best.report.initial_cost;
  stats["final_cost"] = best.report.final_cost;
  stats["collision_free"] = best.check.collision_free ? 1.0 : 0.0;
  stats["first_conflict_s"] = best.check.collision_free ? horizon : best.check.first_conflict;
  stats["warm_started"] = best.warm ? 1.0 : 0.0;
  stats["obstacle_pairs"] = static_cast<double>(problem.obstacles.size());
  stats["target_d_m"] = call.ego_target.d;
  stats["solve_capped"] = outcome.capped ? 1.0 : 0.0;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const std::string prefix = "candidate" + std::to_string(k) + "_";
    stats[prefix + "gap"] = candidates[k].gap->index;
    stats[prefix + "cost"] = candidates[k].report.final_cost;
    stats[prefix + "free"] = candidates[k].check.collision_free ? 1.0 : 0.0;
  }
  stats["solve_ms"] = outcome.solve_ms;
  stats["evaluation_ms"] = outcome.jacobian_ms;
  stats["linear_solver_ms"] = outcome.linear_solver_ms;
  stats["jacobian_evaluations"] = outcome.jacobian_evaluations;
  return result;
}

}  // namespace

// ---------------------------------------------------------------- planner

MpcPlanner::MpcPlanner(MpcParams params) : params_(std::move(params)) {
  std::string error;
  if (!params_.IsValid(&error)) throw std::invalid_argument(error);
}

MpcPlanner::~MpcPlanner() = default;

void MpcPlanner::DoReset(std::uint64_t /*seed: deterministic planner*/,
                         const ScenarioContext& context) {
  context_ = context;
  previous_.clear();
  corridors_.clear();
  chosen_key_.reset();
  // The corridor tables of every lane the ego can merge from (and of the target lane itself)
  // are built here, outside the timed calls: on a new road the first call otherwise spent
  // about 3 ms on them, over a 5 ms budget. DoPlan still builds any other on demand.
  if (context.road == nullptr || context.target_lane < 0 ||
      context.target_lane >= context.road->num_lanes()) {
    return;
  }
  const Road& road = *context.road;
  const int target = context.target_lane;
  corridors_.emplace(std::make_tuple(&road, target, -1, true),
                     BuildCorridorTables(road, target, -1, 1.0));
  for (int lane = 0; lane < road.num_lanes(); ++lane) {
    if (lane == target) continue;
    for (const NeighborInterval& interval : road.neighbors(lane)) {
      if (interval.neighbor != target) continue;
      const bool left = interval.side == Side::kLeft;  // DoPlan's side > 0: toward the left
      const auto key = std::make_tuple(&road, target, lane, left);
      if (corridors_.find(key) == corridors_.end()) {
        corridors_.emplace(key, BuildCorridorTables(road, target, lane, left ? 1.0 : -1.0));
      }
    }
  }
}

void MpcPlanner::SetUpCorridor(const CallSetup& call, MpcProblem* problem_out) {
  const Road& road = call.road;
  const EgoObservation& ego = call.ego;
  const int target_index = call.target_index;
  const bool in_target = call.in_target;
  const int source_index = call.source_index;
  const double side = call.side;
  const Side toward_target = call.toward_target;
  MpcProblem& problem = *problem_out;
  const auto corridor_key = std::make_tuple(&road, target_index, source_index, side > 0.0);
  auto cached = corridors_.find(corridor_key);
  if (cached == corridors_.end()) {
    cached = corridors_.emplace(corridor_key,
                                BuildCorridorTables(road, target_index, source_index, side))
                 .first;
  }
  problem.corridor = cached->second;
  Corridor& corridor = problem.corridor;
  if (!in_target) {
    const Lane& source = road.lane(source_index);
    const double usable = UsableLaneEnd(source, 0.0, ego.width + params_.usable_width_margin);
    double change_from = kInf, deadline = usable;
    for (const NeighborInterval& interval : road.neighbors(source_index)) {
      if (interval.side != toward_target || interval.neighbor != target_index ||
          !interval.change_allowed || interval.to_p <= ego.state.p) {
        continue;
      }
      if (interval.from_p < change_from) {
        change_from = interval.from_p;
        deadline = std::min(usable, interval.to_p);
      }
    }
    const auto to_target_p = [&](double p_source) {
      return road.MapToLane(source_index, p_source, 0.0, target_index).p;
    };
    corridor.change_from_p = std::isfinite(change_from) ? to_target_p(change_from) : kUnbounded;
    corridor.deadline_p = to_target_p(deadline);
    corridor.source_end_p = to_target_p(source.length());
  }
}

PlanResult MpcPlanner::DoPlan(const Observation& observation, const PlanningBudget& budget) {
  const auto call_start = std::chrono::steady_clock::now();
  // 1. Frame, horizon and corridor (mpc_planner.h's list of what happens at every call).
  const CallSetup call = MakeCallSetup(observation, context_.control_period, params_, call_start);
  MpcProblem problem;
  BuildKnotsAndSteps(params_, call.period, &problem);
  SetUpCorridor(call, &problem);
  SetProblemConstants(params_, call, &problem);
  const mpc::ReachableSet reach = EgoReachableSet(call, problem);
  // 2. Prediction of the others.
  const mpc::OthersInFrame others = mpc::PredictOthersInFrame(call, params_, problem);
  mpc::AddObstacleSamples(call, params_, reach, others, &problem);
  // 3. Gaps.
  mpc::GapSet gaps = mpc::GapWindows(call, params_, problem, reach, others);
  mpc::KeepCandidateGaps(params_, static_cast<int>(problem.steps.size()), &gaps);
  // 4. One problem per gap, and 5. the check of each solution by a rollout.
  const mpc::SolveOutcome outcome = SolveGaps(call, budget, others.vehicles, gaps.gaps, &problem);
  // 5. The choice; its first knot is the control.
  const mpc::Candidate& best = ChooseCandidate(outcome.candidates, others.vehicles);
  return MakePlanResult(call, problem, outcome, best, gaps.urgency, others.vehicles);
}

}  // namespace merge
