// The discrete part of the MPC: the target lane's gaps as p-windows over the horizon, the gaps
// kept as candidates (one solve each, mpc_solve.cc) and the choice among the solved candidates.

#include <algorithm>
#include <utility>
#include <vector>

#include "planners/common/gap_acceptance.h"
#include "planners/common/gaps.h"
#include "planners/mpc/mpc_plan_steps.h"
#include "planners/mpc/mpc_planner.h"
#include "planners/mpc/mpc_problem.h"

namespace merge {
namespace mpc {
namespace {

constexpr double kMinMergeTime = 1.0;  // gap ranking looks at t >= this [s]

}  // namespace

GapSet GapWindows(const CallSetup& call, const MpcParams& params, const MpcProblem& problem,
                  const ReachableSet& reach, const OthersInFrame& others) {
  const EgoObservation& ego = call.ego;
  const bool in_target = call.in_target;
  const Corridor& corridor = problem.corridor;
  const int num_steps = static_cast<int>(problem.steps.size());
  const std::vector<PredictedVehicle>& vehicles = others.vehicles;
  const std::vector<std::vector<FramePoint>>& frame = others.frame;
  // The shared enumerator (planners/common/gaps.h) over the target-lane vehicles by their
  // merge-frame p now.
  std::vector<GapMember> members;
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    if (vehicles[i].in_target && frame[i][0].valid) {
      members.push_back(GapMember{static_cast<int>(i), frame[i][0].p});
    }
  }
  // Forced merging: the time parts of the windows shrink as the merge lane runs out (as the
  // rule planners' gap acceptance, planners/common/gap_acceptance.h), urgency u = how far the
  // ego is from where a change becomes allowed to the deadline.
  // At step k the urgency is taken where the ego would be at its current speed (a gap too
  // small now may be acceptable where the ego meets it).
  const bool forced =
      !in_target && corridor.deadline_p < kUnbounded && corridor.change_from_p < kUnbounded;
  const auto urgency_at = [&](double p) {
    return forced ? ForcedMergeUrgency(p, corridor.change_from_p, corridor.deadline_p) : 0.0;
  };
  const double urgency = urgency_at(problem.p0);
  std::vector<MpcGap> gaps;
  for (const Gap& enumerated : EnumerateGaps(std::move(members))) {
    MpcGap gap;
    gap.index = enumerated.rank;
    gap.follower = enumerated.follower;
    gap.leader = enumerated.leader;
    if (in_target) {  // only the ego's own gap
      const bool follower_behind = gap.follower < 0 || frame[gap.follower][0].p < problem.p0;
      const bool leader_ahead = gap.leader < 0 || frame[gap.leader][0].p >= problem.p0;
      if (!(follower_behind && leader_ahead)) continue;
    }
    gap.lo.assign(num_steps, -kUnbounded);
    gap.hi.assign(num_steps, kUnbounded);
    gap.rank = kInf;
    bool reachable = false;
    for (int k = 0; k < num_steps; ++k) {
      const double t = problem.steps[k].t_end;
      const double window_scale =
          1.0 - params.gap_urgency_shrink * urgency_at(problem.p0 + problem.v0 * t);
      if (gap.follower >= 0 && frame[gap.follower][k + 1].valid) {
        const FramePoint& f = frame[gap.follower][k + 1];
        gap.lo[k] = f.p + 0.5 * (vehicles[gap.follower].length + ego.length) + params.gap_min +
                    window_scale * params.gap_time_rear * f.v;
      }
      if (gap.leader >= 0 && frame[gap.leader][k + 1].valid) {
        const FramePoint& l = frame[gap.leader][k + 1];
        gap.hi[k] = l.p - 0.5 * (vehicles[gap.leader].length + ego.length) - params.gap_min -
                    window_scale * params.gap_time_front * l.v;
      }
      if (gap.lo[k] > gap.hi[k]) continue;
      if (reach.hi[k] >= gap.lo[k] && reach.lo[k] <= gap.hi[k]) reachable = true;
      if (t >= kMinMergeTime) {
        const double p_cv = problem.p0 + problem.v0 * t;
        gap.rank = std::min(gap.rank, std::max({0.0, gap.lo[k] - p_cv, p_cv - gap.hi[k]}));
      }
    }
    if (!reachable && !in_target) gap.rank += 1e6;  // kept only if nothing else is reachable
    gaps.push_back(std::move(gap));
  }
  return GapSet{std::move(gaps), urgency};
}

void KeepCandidateGaps(const MpcParams& params, int num_steps, GapSet* gap_set) {
  std::vector<MpcGap>& gaps = gap_set->gaps;
  std::stable_sort(gaps.begin(), gaps.end(),
                   [](const MpcGap& x, const MpcGap& y) { return x.rank < y.rank; });
  {
    // Reachable gaps only (at most max_gaps); the best unreachable one if there is none.
    std::size_t keep = 0;
    while (keep < gaps.size() && keep < static_cast<std::size_t>(params.max_gaps) &&
           gaps[keep].rank < 1e6) {
      ++keep;
    }
    gaps.resize(std::min(gaps.size(), std::max<std::size_t>(keep, 1)));
  }
  if (gaps.empty()) {  // in the target lane between vehicles that overlap it: no window
    MpcGap none;
    none.lo.assign(num_steps, -kUnbounded);
    none.hi.assign(num_steps, kUnbounded);
    gaps.push_back(std::move(none));
  }
}

std::pair<int, int> GapKey(const MpcGap& gap, const std::vector<PredictedVehicle>& vehicles) {
  return std::make_pair(gap.leader >= 0 ? vehicles[gap.leader].track_id : -1,
                        gap.follower >= 0 ? vehicles[gap.follower].track_id : -1);
}

}  // namespace mpc

// Choice: lowest cost among collision-free rollouts (the previously chosen gap's cost discounted by
// gap_hysteresis, so that near-ties do not flip the decision at every call), else the latest
// first conflict.
const mpc::Candidate& MpcPlanner::ChooseCandidate(
    const std::vector<mpc::Candidate>& candidates,
    const std::vector<mpc::PredictedVehicle>& vehicles) {
  using mpc::Candidate;
  const auto effective_cost = [&](const Candidate& candidate) {
    const bool kept = chosen_key_ && *chosen_key_ == mpc::GapKey(*candidate.gap, vehicles);
    return candidate.report.final_cost * (kept ? 1.0 - params_.gap_hysteresis : 1.0);
  };
  const Candidate* best = nullptr;
  for (const Candidate& candidate : candidates) {
    if (best == nullptr) {
      best = &candidate;
      continue;
    }
    const bool free = candidate.check.collision_free, best_free = best->check.collision_free;
    if (free != best_free) {
      if (free) best = &candidate;
      continue;
    }
    if (free) {
      if (effective_cost(candidate) < effective_cost(*best)) best = &candidate;
    } else if (candidate.check.first_conflict > best->check.first_conflict ||
               (candidate.check.first_conflict == best->check.first_conflict &&
                effective_cost(candidate) < effective_cost(*best))) {
      best = &candidate;
    }
  }
  chosen_key_ = mpc::GapKey(*best->gap, vehicles);
  return *best;
}

}  // namespace merge
