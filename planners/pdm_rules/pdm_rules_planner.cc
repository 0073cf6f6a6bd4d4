#include "planners/pdm_rules/pdm_rules_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "planners/common/merge_scene.h"
#include "planners/registry.h"

namespace merge {
namespace {

// A proposal's score terms.
struct Score {
  double total = 0.0;
  bool feasible = false;        // no penalty applied
  double first_failure = 0.0;   // [s] when infeasible
  double progress = 0.0, ttc = 0.0, merge = 0.0, comfort = 0.0;
};

struct Candidate {
  MergeProposal proposal;
  RolloutResult rollout;
  Score score;
};

}  // namespace

bool PdmRulesParams::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& what) {
    if (error != nullptr) *error = "PdmRulesParams: " + what;
    return false;
  };
  std::string why;
  if (!policy.IsValid(&why)) return fail(why);
  if (!(std::isfinite(horizon_s) && horizon_s > 0.0)) return fail("horizon_s must be > 0");
  if (!(std::isfinite(step_s) && step_s > 0.0 && step_s < horizon_s)) {
    return fail("step_s must be > 0 and < horizon_s");
  }
  if (max_gaps < 1 || max_gaps > 10) return fail("max_gaps must be in [1, 10]");
  if (speed_offsets.empty()) return fail("speed_offsets_mps must not be empty");
  for (double offset : speed_offsets) {
    if (!std::isfinite(offset)) return fail("speed_offsets_mps must be finite");
  }
  if (acceptance_scales.empty()) return fail("acceptance_scales must not be empty");
  for (double scale : acceptance_scales) {
    if (!(std::isfinite(scale) && scale > 0.0)) return fail("acceptance_scales must be > 0");
  }
  for (double w : {w_progress, w_ttc, w_merge, w_comfort}) {
    if (!(std::isfinite(w) && w >= 0.0)) return fail("weights must be >= 0");
  }
  if (!(w_progress + w_ttc + w_merge + w_comfort > 0.0)) return fail("the weights sum to 0");
  if (!(std::isfinite(ttc_ok) && ttc_ok > 0.0)) return fail("ttc_ok_s must be > 0");
  if (!(std::isfinite(comfort_accel) && comfort_accel > 0.0)) {
    return fail("comfort_accel_mps2 must be > 0");
  }
  if (!(std::isfinite(comfort_jerk) && comfort_jerk > 0.0)) {
    return fail("comfort_jerk_mps3 must be > 0");
  }
  if (!(std::isfinite(hysteresis_bonus) && hysteresis_bonus >= 0.0)) {
    return fail("hysteresis_bonus must be >= 0");
  }
  return true;
}

PdmRulesPlanner::PdmRulesPlanner(PdmRulesParams params) : params_(std::move(params)) {
  std::string error;
  if (!params_.IsValid(&error)) throw std::invalid_argument(error);
}

void PdmRulesPlanner::DoReset(std::uint64_t /*seed: deterministic planner*/,
                              const ScenarioContext& context) {
  context_ = context;
  state_ = MergePolicyState{};
}

PlanResult PdmRulesPlanner::DoPlan(const Observation& given, const PlanningBudget& /*budget*/) {
  const auto start = std::chrono::steady_clock::now();
  Observation observation = given;
  if (observation.road == nullptr) observation.road = context_.road;
  if (observation.road == nullptr) {
    throw std::invalid_argument("no road in the observation or context");
  }
  const int target = observation.target_lane >= 0 ? observation.target_lane : context_.target_lane;
  const MergePolicyParams& policy = params_.policy;
  const MergeScene scene(observation, target, policy.Scene());
  const EgoObservation& ego = observation.ego;
  const PolicyEgo policy_ego{ego.state, ego.a, ego.dtheta, ego.length, ego.width};
  const double period =
      observation.control_period > 0.0 ? observation.control_period : context_.control_period;

  // ---- Proposals.
  std::vector<Candidate> candidates;
  const bool merging = scene.needs_change() && ego.state.lane == scene.source_lane();
  if (merging) {
    const std::vector<ReachableGap> reachable =
        ReachableGaps(scene, policy, policy_ego, observation.limits);
    const std::size_t gaps = std::min<std::size_t>(reachable.size(), params_.max_gaps);
    // The policy's own gap choice (nullptr, as idm_mobil) and each of the earliest gaps fixed.
    std::vector<const Gap*> targets = {nullptr};
    for (std::size_t g = 0; g < gaps; ++g) targets.push_back(reachable[g].gap);
    if (state_.Changing()) targets = {nullptr};  // a change under way goes on (or is aborted)
    for (const Gap* gap : targets) {
      for (double offset : params_.speed_offsets) {
        for (double scale : params_.acceptance_scales) {
          Candidate candidate;
          candidate.proposal.gap = gap;
          candidate.proposal.speed_offset = offset;
          candidate.proposal.acceptance_scale = scale;
          candidates.push_back(candidate);
        }
      }
    }
    Candidate stay;
    stay.proposal.merge = false;
    candidates.push_back(stay);
  } else {
    candidates.push_back(Candidate{});  // in the target lane: IDM behind the leader
  }

  // ---- Rollouts and scores.
  RolloutParams rollout;
  rollout.horizon = params_.horizon_s;
  rollout.step = params_.step_s;
  rollout.decision_period = params_.step_s;
  double best_progress = 1e-3;
  for (Candidate& candidate : candidates) {
    candidate.rollout = RolloutMerge(scene, policy, candidate.proposal, state_, policy_ego,
                                     observation.limits, rollout);
    best_progress = std::max(best_progress, candidate.rollout.progress);
  }
  const double weight_sum =
      params_.w_progress + params_.w_ttc + params_.w_merge + params_.w_comfort;
  const auto gap_ids = [&](const Gap* gap) {
    const std::vector<LaneVehicle>& vehicles = scene.next_vehicles();
    return std::pair<int, int>{gap->follower >= 0 ? vehicles[gap->follower].track_id : -1,
                               gap->leader >= 0 ? vehicles[gap->leader].track_id : -1};
  };
  const std::pair<int, int> previous_gap{state_.gap_follower_id, state_.gap_leader_id};
  for (Candidate& candidate : candidates) {
    const RolloutResult& r = candidate.rollout;
    Score& score = candidate.score;
    score.feasible = r.Feasible();
    score.first_failure = r.failure_time;
    score.progress = std::max(0.0, r.progress) / best_progress;
    // A predicted collision from behind (not the ego's fault) leaves the proposal feasible but
    // takes its TTC term.
    score.ttc = r.collision ? 0.0
                            : std::min(1.0, std::min(r.min_ttc_front, r.min_ttc_rear) /
                                                params_.ttc_ok);
    score.merge = r.merged ? 1.0 : 0.0;
    score.comfort = r.max_abs_accel <= params_.comfort_accel &&
                            r.max_abs_jerk <= params_.comfort_jerk
                        ? 1.0
                        : 0.0;
    double weighted = (params_.w_progress * score.progress + params_.w_ttc * score.ttc +
                       params_.w_merge * score.merge + params_.w_comfort * score.comfort) /
                      weight_sum;
    // The policy's own choice keeps its gap by its own hysteresis: it counts as the previous gap.
    if (candidate.proposal.merge && (candidate.proposal.gap == nullptr ||
                                     gap_ids(candidate.proposal.gap) == previous_gap)) {
      weighted += params_.hysteresis_bonus;
    }
    score.total = score.feasible ? weighted : 0.0;
    // Infeasible: ranked by how late the first failure comes, then by the weighted terms.
    if (!score.feasible) score.total = -1.0 / (1.0 + score.first_failure) + 1e-3 * weighted;
  }
  const Candidate* best = &candidates.front();
  int feasible = 0;
  for (const Candidate& candidate : candidates) {
    if (candidate.score.feasible) ++feasible;
    if (candidate.score.total > best->score.total) best = &candidate;
  }

  // ---- Execute the chosen proposal's first decision (and keep its state).
  PlanResult result;
  auto& stats = result.stats;
  result.control = DecideMerge(scene, policy, best->proposal, policy_ego, 0.0, period,
                               observation.limits, &state_, &stats);
  result.predicted_trajectory = best->rollout.trajectory;
  stats["proposals"] = static_cast<double>(candidates.size());
  stats["feasible_proposals"] = feasible;
  stats["chosen_score"] = best->score.total;
  stats["chosen_progress_m"] = best->rollout.progress;
  stats["chosen_ttc_s"] = std::min({best->rollout.min_ttc_front, best->rollout.min_ttc_rear,
                                    1e3});
  stats["chosen_merges"] = best->rollout.merged ? 1.0 : 0.0;
  stats["chosen_gap_rank"] = best->proposal.gap != nullptr ? best->proposal.gap->rank : -1.0;
  stats["chosen_speed_offset_mps"] = best->proposal.speed_offset;
  stats["chosen_acceptance_scale"] = best->proposal.acceptance_scale;
  stats["chosen_merge"] = best->proposal.merge ? 1.0 : 0.0;
  stats["score_ms"] = std::chrono::duration<double, std::milli>(
                          std::chrono::steady_clock::now() - start)
                          .count();
  return result;
}

std::unique_ptr<Planner> MakePdmRulesPlanner(const yaml::RawNode& params) {
  return std::make_unique<PdmRulesPlanner>(ReadPlannerParams<PdmRulesParams>(params));
}

}  // namespace merge
