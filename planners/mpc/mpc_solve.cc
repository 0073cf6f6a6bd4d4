// One Ceres solve per candidate gap: the initial guesses (the gap's previous solution shifted, a
// family of merge manoeuvres), the solve within the call's wall-clock cap, and the check of each
// solution by a rollout with the simulator's own model.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "models/collision.h"
#include "models/vehicle_models.h"
#include "planners/mpc/mpc_plan_steps.h"
#include "planners/mpc/mpc_planner.h"
#include "planners/mpc/mpc_problem.h"

namespace merge {
namespace {

using mpc::CallSetup;
using mpc::Candidate;
using mpc::CheckResult;
using mpc::kInf;
using mpc::MpcGap;
using mpc::MpcProblem;
using mpc::PredictedVehicle;

constexpr double kCheckStep = 0.1;      // rollout check with the simulator's model [s]
constexpr double kInitAccelTime = 3.0;  // initial guesses hold their acceleration this long [s]

// ---------------------------------------------------------------- the rollout check

// The solution rolled out with StepEgoFast on the real road and checked against the predicted
// rectangles and the road bounds; the rollout is the planner's predicted trajectory.
CheckResult CheckSolution(const Road& road, const EgoObservation& ego,
                          const std::vector<PredictedVehicle>& vehicles,
                          const std::vector<double>& knot_durations, const std::vector<double>& a,
                          const std::vector<double>& dtheta) {
  CheckResult result;
  EgoState s = ego.state;
  double t = 0.0;
  const VehiclePose start = EgoGlobalPoseFast(road, s, ego.dtheta);
  result.trajectory.push_back(PlannedPoint{0.0, start.position.x(), start.position.y(), s.v});
  for (std::size_t j = 0; j < knot_durations.size(); ++j) {
    const EgoControl control{a[j], dtheta[j]};
    const int n = std::max(1, static_cast<int>(std::ceil(knot_durations[j] / kCheckStep - 1e-9)));
    const double dt = knot_durations[j] / n;
    for (int k = 0; k < n; ++k) {
      s = StepEgoFast(road, s, control, dt);
      t += dt;
      if (!result.collision_free) continue;
      const OrientedBox ego_box =
          BoxAt(EgoGlobalPoseFast(road, s, control.dtheta), ego.length, ego.width);
      bool conflict =
          CheckRoadBounds(road, s, control.dtheta, ego.length, ego.width) != RoadBound::kInside;
      for (const PredictedVehicle& vehicle : vehicles) {
        if (conflict) break;
        const Lane& lane = road.lane(vehicle.lane);
        const double p = vehicle.PAt(t);
        const Vec2 heading = lane.HeadingFast(p);
        const OrientedBox box{lane.ToGlobalFast(p, vehicle.d_lane),
                              std::atan2(heading.y(), heading.x()), vehicle.length, vehicle.width};
        conflict = BoxesOverlap(ego_box, box);
      }
      if (conflict) {
        result.collision_free = false;
        result.first_conflict = t;
      }
    }
    const VehiclePose pose = EgoGlobalPoseFast(road, s, control.dtheta);
    result.trajectory.push_back(PlannedPoint{t, pose.position.x(), pose.position.y(), s.v});
  }
  return result;
}

// A family of merge manoeuvres as initial guesses: hold a0 for the first kInitAccelTime seconds
// (then 0) and from t_enter on steer towards the target lane's centre, the heading offset ramped
// at the rate limit up to dtheta_max and back to 0 when the predicted d reaches the centre
// (kinematics in the merge frame, straight lanes). In the target lane only t_enter = 0.
std::vector<std::pair<std::vector<double>, std::vector<double>>> InitialGuesses(
    const MpcProblem& problem, double a_min, double a_max, double dtheta_max) {
  static constexpr double kAccelerations[] = {-3.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0};
  static constexpr double kEnterTimes[] = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0};
  std::vector<std::pair<std::vector<double>, std::vector<double>>> guesses;
  const int n = problem.num_knots();
  const double rate = problem.dtheta_rate_max;
  for (double a0 : kAccelerations) {
    a0 = std::clamp(a0, a_min, a_max);
    for (double t_enter : kEnterTimes) {
      if (!problem.corridor.has_source && t_enter > 0.0) break;
      std::vector<double> a(n, 0.0), dtheta(n, 0.0);
      double t = 0.0, v = problem.v0, d = problem.d0;
      double th = 0.0;  // merge-frame heading offset towards the centre (>= 0)
      for (int j = 0; j < n; ++j) {
        const double tau = problem.knot_durations[j];
        a[j] = t < kInitAccelTime - 1e-9 ? a0 : 0.0;
        const double v_next = std::max(0.0, v + a[j] * tau);
        const double v_mean = 0.5 * (v + v_next);
        const double remaining = std::abs(d);
        if (t >= t_enter - 1e-9 && v_mean > 0.1) {
          const double step = rate * tau;
          // Lateral distance still covered while ramping down from th + step to 0.
          const double up = std::min(th + step, dtheta_max);
          const double stop = v_mean * up * up / (2.0 * rate);
          th = remaining > stop + v_mean * std::sin(up) * tau ? up : std::max(0.0, th - step);
          th = std::min(th, std::asin(std::min(1.0, remaining / (v_mean * tau))));
          const double direction = d < 0.0 ? 1.0 : -1.0;
          dtheta[j] = problem.side * direction * th;
          d += direction * v_mean * std::sin(th) * tau;
        }
        v = v_next;
        t += tau;
      }
      guesses.emplace_back(std::move(a), std::move(dtheta));
    }
  }
  return guesses;
}

// Knot start times now (absolute), what a solution is kept with for the next call's warm start.
std::vector<double> KnotStartTimes(double time, const MpcProblem& problem) {
  const int num_knots = problem.num_knots();
  std::vector<double> knot_start(num_knots);
  double t = time;
  for (int j = 0; j < num_knots; ++j) {
    knot_start[j] = t;
    t += problem.knot_durations[j];
  }
  return knot_start;
}

// The solver's limits for one gap: the call's control bounds, the heading-rate limit on the
// first knot, and an even share of the remaining wall-clock cap over the gaps still to solve.
mpc::SolveOptions SolveOptionsFor(const MpcParams& params, const CallSetup& call,
                                  double remaining_ms, std::size_t gaps_left) {
  const EgoObservation& ego = call.ego;
  const double dtheta_max = call.dtheta_max;
  mpc::SolveOptions options;
  options.max_iterations = params.max_iterations;
  options.max_time_s = std::max(remaining_ms, 1.0) / gaps_left / 1000.0;
  options.a_min = call.a_min;
  options.a_max = call.a_max;
  options.dtheta_max = dtheta_max;
  // The heading-rate limit on the first knot, around the held heading offset (clipped so that
  // the interval stays non-empty inside +-dtheta_max).
  const double rate_step = params.dtheta_rate_max * call.period;
  options.dtheta_0_lo = std::min(ego.dtheta - rate_step, dtheta_max);
  options.dtheta_0_hi = std::max(ego.dtheta + rate_step, -dtheta_max);
  return options;
}

// Initial guess: the cheapest of the warm start (this gap's previous solution shifted by the
// time since it was computed) and a small family of merge manoeuvres (InitialGuesses), into
// candidate's a, dtheta and warm. Without the family the solver tends to stay in the local
// minimum "keep out of the target lane": entering it through a gap the ego is not yet aligned
// with first costs more.
void ChooseInitialGuess(
    const CallSetup& call, const MpcProblem& problem, const mpc::SolveOptions& options,
    const std::optional<std::pair<std::vector<double>, std::vector<double>>>& warm_start,
    Candidate* candidate_out) {
  const double a_min = call.a_min, a_max = call.a_max, dtheta_max = call.dtheta_max;
  const int num_knots = problem.num_knots();
  Candidate& candidate = *candidate_out;
  double best_initial = kInf;
  const auto consider = [&](std::vector<double> a, std::vector<double> dtheta, bool warm) {
    for (int j = 0; j < num_knots; ++j) {  // into the bounds, as SolveMpcProblem would
      a[j] = std::clamp(a[j], a_min, a_max);
      const double lo = j == 0 ? std::max(-dtheta_max, options.dtheta_0_lo) : -dtheta_max;
      const double hi = j == 0 ? std::min(dtheta_max, options.dtheta_0_hi) : dtheta_max;
      dtheta[j] = std::clamp(dtheta[j], lo, hi);
    }
    const double cost = problem.Cost(a.data(), dtheta.data());
    if (cost < best_initial) {
      best_initial = cost;
      candidate.a = a;
      candidate.dtheta = dtheta;
      candidate.warm = warm;
    }
  };
  if (warm_start) consider(warm_start->first, warm_start->second, true);
  for (const auto& [a, dtheta] : InitialGuesses(problem, a_min, a_max, dtheta_max)) {
    consider(a, dtheta, false);
  }
}

}  // namespace

mpc::SolveOutcome MpcPlanner::SolveGaps(const CallSetup& call, const PlanningBudget& budget,
                                        const std::vector<PredictedVehicle>& vehicles,
                                        const std::vector<MpcGap>& gaps, MpcProblem* problem_out) {
  const Road& road = call.road;
  const EgoObservation& ego = call.ego;
  MpcProblem& problem = *problem_out;
  const std::vector<double> knot_start = KnotStartTimes(call.observation.time, problem);
  // 70 % of the call: the rollout check of each solution and the choice come after the solves.
  const double cap_ms = std::min(params_.max_solve_ms, 0.7 * budget.time_ms);
  mpc::SolveOutcome outcome;
  std::vector<Candidate>& candidates = outcome.candidates;
  std::map<std::pair<int, int>, Solution> next_previous;
  for (std::size_t g = 0; g < gaps.size(); ++g) {
    const double elapsed_ms = std::chrono::duration<double, std::milli>(
                                  std::chrono::steady_clock::now() - call.call_start)
                                  .count();
    const double remaining_ms = cap_ms - elapsed_ms;
    if (remaining_ms <= 0.0 && !candidates.empty()) {
      outcome.capped = true;
      break;
    }
    const MpcGap& gap = gaps[g];
    problem.slot_lo = gap.lo;
    problem.slot_hi = gap.hi;
    std::string why;
    if (!problem.IsConsistent(&why)) throw std::logic_error(why);

    Candidate candidate;
    candidate.gap = &gap;
    const mpc::SolveOptions options = SolveOptionsFor(params_, call, remaining_ms, gaps.size() - g);
    ChooseInitialGuess(call, problem, options,
                       WarmStart(mpc::GapKey(gap, vehicles), knot_start, problem.num_knots()),
                       &candidate);
    const auto solve_start = std::chrono::steady_clock::now();
    candidate.report = mpc::SolveMpcProblem(problem, options, &candidate.a, &candidate.dtheta);
    outcome.solve_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - solve_start)
            .count();
    outcome.iterations_total += candidate.report.iterations;
    outcome.jacobian_ms += candidate.report.jacobian_ms;
    outcome.linear_solver_ms += candidate.report.linear_solver_ms;
    outcome.jacobian_evaluations += candidate.report.jacobian_evaluations;
    if (candidate.report.message.find("time") != std::string::npos) outcome.capped = true;
    if (!candidate.report.usable) continue;
    candidate.check =
        CheckSolution(road, ego, vehicles, problem.knot_durations, candidate.a, candidate.dtheta);
    next_previous[mpc::GapKey(gap, vehicles)] = Solution{knot_start, candidate.a, candidate.dtheta};
    candidates.push_back(std::move(candidate));
  }
  previous_ = std::move(next_previous);
  if (candidates.empty()) throw std::runtime_error("no MPC solve gave a usable solution");
  return outcome;
}

std::optional<std::pair<std::vector<double>, std::vector<double>>> MpcPlanner::WarmStart(
    const std::pair<int, int>& key, const std::vector<double>& knot_start, int num_knots) const {
  const auto previous = previous_.find(key);
  if (previous == previous_.end() || previous->second.a.empty()) return std::nullopt;
  const Solution& old = previous->second;
  std::vector<double> a(num_knots), dtheta(num_knots);
  for (int j = 0; j < num_knots; ++j) {
    std::size_t i = 0;
    while (i + 1 < old.knot_start.size() && old.knot_start[i + 1] <= knot_start[j] + 1e-9) ++i;
    a[j] = old.a[i];
    dtheta[j] = old.dtheta[i];
  }
  return std::make_pair(std::move(a), std::move(dtheta));
}

}  // namespace merge
