#pragma once
// A rule-based planner in the spirit of PDM-Closed (issue 16): D. Dauner, M. Hallgarten,
// A. Geiger, K. Chitta, "Parting with Misconceptions about Learning-based Vehicle Motion
// Planning", CoRL 2023 -- IDM proposals along a few lateral offsets, each simulated forward and
// scored, the best one executed; in nuPlan it beat the learned planners. Here the proposals are
// the merge policy of planners/common/merge_policy.h (IDM car following, gap alignment, the
// calibrated gap-acceptance rule) with
//   target gap  (the policy's own choice, as idm_mobil makes it, and each of the max_gaps gaps
//     the ego can align with earliest, planners/common/gaps.h)
//   x speed offset (speed_offsets_mps, added to the gap's speed while aligning)
//   x lane-change timing (acceptance_scales: the critical gaps scaled, so the change comes
//     earlier or later),
// plus one proposal that keeps the lane and stops before its end. Each is rolled out over
// horizon_s against the others predicted at constant speed (planners/common/rollout.h) and
// scored as PDM scores, multiplicative penalties times a weighted average:
//   score = [no at-fault collision] [on the road] [not past the lane's end]
//           * (w_progress P + w_ttc T + w_merge M + w_comfort C) / (sum of the weights),
//   P = progress along the target lane / the best proposal's, T = min(1, TTC / ttc_ok_s) with
//   TTC the smallest time to collision to a leader or from a follower in a lane the ego
//   reaches into, M = 1 if the ego is in the target lane by the horizon (else 0), C = 1 if
//   |a| <= comfort_accel_mps2 and |jerk| <= comfort_jerk_mps3 (else 0). At fault, as in PDM:
//   the vehicle hit is ahead of the ego, or the ego was changing lanes; being hit from behind
//   in the own lane (the constant-speed prediction lets nobody brake) sets T = 0 instead. If
//   every proposal fails a
//   penalty, the one whose first failure comes latest is taken. The previous call's gap gets
//   hysteresis_bonus (no dithering between equal gaps). The chosen proposal's first decision is
//   executed, and its state (a change started, the gap) carried to the next call.
// Deterministic. Stats give the number of proposals, the chosen one's score and terms and the
// call's time; with the defaults ((1 + 2 gaps) x 3 x 3 + 1 proposals of 40 steps) a call takes a
// few milliseconds, within its 10 ms (benchmarks/rule_planners_benchmark.cc).

#include <memory>
#include <string>
#include <vector>

#include "planners/common/merge_policy.h"
#include "planners/common/rollout.h"
#include "planners/planner.h"
#include "utilities/yaml_fields.h"

namespace merge {

struct PdmRulesParams {
  MergePolicyParams policy;  ///< key policy (merge_policy.h's keys)
  double horizon_s = 8.0;    ///< rollout length [s], key horizon_s
  double step_s = 0.2;       ///< rollout step and decision period [s], key step_s
  int max_gaps = 2;          ///< gaps proposed besides the policy's own choice, key max_gaps
  std::vector<double> speed_offsets = {-2.0, 0.0, 2.0};     ///< [m/s], key speed_offsets_mps
  std::vector<double> acceptance_scales = {0.8, 1.0, 1.25};  ///< [-], key acceptance_scales
  double w_progress = 5.0, w_ttc = 5.0, w_merge = 4.0, w_comfort = 2.0;  ///< keys w_*
  double ttc_ok = 3.0;         ///< TTC from which the TTC term is 1 [s], key ttc_ok_s
  double comfort_accel = 2.5;  ///< [m/s^2], key comfort_accel_mps2
  double comfort_jerk = 4.0;   ///< [m/s^3], key comfort_jerk_mps3
  double hysteresis_bonus = 0.05;  ///< key hysteresis_bonus

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("policy", &policy);
    a->Visit("horizon_s", &horizon_s, yaml::Positive());
    a->Visit("step_s", &step_s, yaml::Positive());
    a->Visit("max_gaps", &max_gaps, yaml::InRange{1, 10});
    a->Visit("speed_offsets_mps", &speed_offsets);
    a->Visit("acceptance_scales", &acceptance_scales);
    a->Visit("w_progress", &w_progress, yaml::NonNegative());
    a->Visit("w_ttc", &w_ttc, yaml::NonNegative());
    a->Visit("w_merge", &w_merge, yaml::NonNegative());
    a->Visit("w_comfort", &w_comfort, yaml::NonNegative());
    a->Visit("ttc_ok_s", &ttc_ok, yaml::Positive());
    a->Visit("comfort_accel_mps2", &comfort_accel, yaml::Positive());
    a->Visit("comfort_jerk_mps3", &comfort_jerk, yaml::Positive());
    a->Visit("hysteresis_bonus", &hysteresis_bonus, yaml::NonNegative());
  }
  /// Serialize's constraints plus: step < horizon, non-empty offset / scale lists with finite
  /// entries (scales > 0), a positive weight sum.
  bool IsValid(std::string* error = nullptr) const;
};

/// The "pdm_rules" planner.
class PdmRulesPlanner : public Planner {
 public:
  /// Throws std::invalid_argument if !params.IsValid().
  explicit PdmRulesPlanner(PdmRulesParams params = {});
  std::string type() const override { return "pdm_rules"; }
  std::vector<std::string> StatKeys() const override {
    std::vector<std::string> keys = MergePolicyStatKeys();
    keys.insert(keys.end(),
                {"chosen_acceptance_scale", "chosen_gap_rank", "chosen_merge", "chosen_merges",
                 "chosen_progress_m", "chosen_score", "chosen_speed_offset_mps", "chosen_ttc_s",
                 "feasible_proposals", "proposals", "score_ms"});
    return keys;
  }
  const PdmRulesParams& params() const { return params_; }

 protected:
  void DoReset(std::uint64_t seed, const ScenarioContext& context) override;
  /// Stats: "proposals", "feasible_proposals", "chosen_score", "chosen_progress_m",
  /// "chosen_ttc_s", "chosen_merges" (0/1), "chosen_gap_rank" (-1: keep the lane),
  /// "chosen_speed_offset_mps", "chosen_acceptance_scale", plus the policy's stats of the
  /// executed decision (merge_policy.h).
  PlanResult DoPlan(const Observation& observation, const PlanningBudget& budget) override;

 private:
  PdmRulesParams params_;
  ScenarioContext context_;
  MergePolicyState state_;
};

std::unique_ptr<Planner> MakePdmRulesPlanner(const yaml::RawNode& params);

}  // namespace merge
