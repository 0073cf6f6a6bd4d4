#pragma once
// The rule-based mandatory-merge baseline "idm_mobil" (issue 3, made competent in issue 16):
// IDM car following, a target gap chosen among those the ego can reach (ahead, alongside or
// behind), IDM-bounded speed adaptation that aligns the ego with it, and a forced-merging
// gap-acceptance rule (critical lead and lag gaps that shrink as the acceleration lane runs out,
// calibrated on the suite's dev split) that includes MOBIL's safety criterion for the new
// follower. planners/common/merge_policy.h describes the policy step by step;
// planners/common/gap_acceptance.h the rule and its calibration.
//
// External documentation:
//  - IDM: M. Treiber, A. Hennecke, D. Helbing, "Congested traffic states in empirical
//    observations and microscopic simulations", Phys. Rev. E 62 (2000) 1805-1824.
//  - MOBIL: A. Kesting, M. Treiber, D. Helbing, "General Lane-Changing Model MOBIL for
//    Car-Following Models", Transportation Research Record 1999 (2007) 86-94. For a mandatory
//    merge MOBIL's incentive is always met near the lane's end, so only its safety criterion is
//    kept -- a bound b_safe on the braking the change imposes on the new follower, growing with
//    urgency -- with a kinematic deceleration instead of IDM's (gap_acceptance.h says why).
// Before issue 16 the baseline changed lanes only where MOBIL accepted the gap alongside; in
// dense traffic faster than the ego it never found one (0 of 10 runs merged on a dense entry)
// and stopped at the lane's end. It stops there now only when no gap can be reached.
//
// Deterministic (no random stream). State between calls: the chosen gap (track ids) and a change
// in progress. A call takes well under a millisecond, so the budget is not consulted. The
// predicted trajectory is the policy's 8 s rollout against constant-speed traffic.

#include <memory>
#include <string>

#include "planners/common/merge_policy.h"
#include "planners/planner.h"
#include "utilities/yaml_fields.h"

namespace merge {

/// Typed parameters of the "idm_mobil" planner: the merge policy's (merge_policy.h).
using IdmMobilParams = MergePolicyParams;

/// The "idm_mobil" planner.
class IdmMobilPlanner : public Planner {
 public:
  /// Throws std::invalid_argument if !params.IsValid().
  explicit IdmMobilPlanner(IdmMobilParams params = {});

  std::string type() const override { return "idm_mobil"; }
  std::vector<std::string> StatKeys() const override {
    std::vector<std::string> keys = MergePolicyStatKeys();
    keys.push_back("reachable_gaps");
    return keys;
  }
  const IdmMobilParams& params() const { return params_; }

 protected:
  void DoReset(std::uint64_t seed, const ScenarioContext& context) override;
  /// Stats: "a_idm_mps2" (demand before limits), "leader_gap_m" / "leader_speed_mps" (own lane),
  /// "end_gap_m" (to the virtual obstacle), "urgency", "gap_rank" / "gap_time_s" (the chosen
  /// gap, counted from the rear, and its earliest alignment), "a_align_mps2",
  /// "gap_accepted" / "target_leader_gap_m" / "target_follower_gap_m" (where a change is
  /// allowed), "reachable_gaps", "changing_lane" (0/1), "lateral_error_m", "aborts".
  PlanResult DoPlan(const Observation& observation, const PlanningBudget& budget) override;

 private:
  IdmMobilParams params_;
  ScenarioContext context_;
  MergePolicyState state_;
};

/// Registry factory: reads `params` strictly into IdmMobilParams (yaml::YamlError on an unknown
/// key or a bad value).
std::unique_ptr<Planner> MakeIdmMobilPlanner(const yaml::RawNode& params);

}  // namespace merge
