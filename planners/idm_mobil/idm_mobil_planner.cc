#include "planners/idm_mobil/idm_mobil_planner.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "planners/common/merge_scene.h"
#include "planners/common/rollout.h"
#include "planners/registry.h"

namespace merge {

IdmMobilPlanner::IdmMobilPlanner(IdmMobilParams params) : params_(std::move(params)) {
  std::string error;
  if (!params_.IsValid(&error)) throw std::invalid_argument(error);
}

void IdmMobilPlanner::DoReset(std::uint64_t /*seed: deterministic planner*/,
                              const ScenarioContext& context) {
  context_ = context;
  state_ = MergePolicyState{};
}

PlanResult IdmMobilPlanner::DoPlan(const Observation& given,
                                   const PlanningBudget& /*budget: far below any budget*/) {
  Observation observation = given;
  if (observation.road == nullptr) observation.road = context_.road;
  if (observation.road == nullptr) {
    throw std::invalid_argument("no road in the observation or context");
  }
  const int target = observation.target_lane >= 0 ? observation.target_lane : context_.target_lane;
  const MergeScene scene(observation, target, params_.Scene());
  const EgoObservation& ego = observation.ego;
  const PolicyEgo policy_ego{ego.state, ego.a, ego.dtheta, ego.length, ego.width};
  const double period =
      observation.control_period > 0.0 ? observation.control_period : context_.control_period;

  PlanResult result;
  result.stats["reachable_gaps"] =
      static_cast<double>(ReachableGaps(scene, params_, policy_ego, observation.limits).size());
  const MergePolicyState before = state_;
  result.control = DecideMerge(scene, params_, MergeProposal{}, policy_ego, 0.0, period,
                               observation.limits, &state_, &result.stats);
  // The predicted trajectory: the same policy from the same state, simulated forward.
  RolloutParams rollout;
  rollout.decision_period = std::max(rollout.step, period);
  result.predicted_trajectory =
      RolloutMerge(scene, params_, MergeProposal{}, before, policy_ego, observation.limits,
                   rollout)
          .trajectory;
  return result;
}

std::unique_ptr<Planner> MakeIdmMobilPlanner(const yaml::RawNode& params) {
  return std::make_unique<IdmMobilPlanner>(ReadPlannerParams<IdmMobilParams>(params));
}

}  // namespace merge
