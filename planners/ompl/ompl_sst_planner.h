#pragma once
// Sampling-based kinodynamic baseline (issue 7): OMPL's SST planning the merge in space-time.
//
// External documentation:
//  - SST: Y. Li, Z. Littlefield, K. E. Bekris, "Asymptotically optimal sampling-based
//    kinodynamic planning", IJRR 35(5) (2016) 528-564, arXiv:1407.2896 (ompl::control::SST).
//  - OMPL: I. A. Sucan, M. Moll, L. E. Kavraki, "The Open Motion Planning Library", IEEE Robotics
//    & Automation Magazine 19(4) (2012) 72-82.
//
// What the planner does at every call (planners/ompl/space_time_merge.h holds the model):
//  1. The ego is mapped into the target lane's Frenet frame (Road::MapToLane); the search state is
//     (p, d, v, t) plus the control held over the last motion (a, dtheta), so that the goal can ask
//     for a heading offset near zero and the cost can ask for smoothness. The merge is a change of
//     d; the merge lane's end bounds p while the ego still reaches into it (MergeCorridor).
//  2. An SST control is (a, change of dtheta): a within the observation's vehicle limits, the
//     heading offset changing by at most max_dtheta_change_deg per control period (each component
//     exactly 0 with probability zero_control_probability, so cruising and holding the heading are
//     representable), held for 1..max_motion_duration_s / period periods; every period is
//     propagated with the simulator's ego model holding (a, dtheta) as the simulator does, so a
//     plan is executable as it stands. A state is valid when the ego is on the road and overlaps
//     no predicted vehicle at its t (checked every check_step_s; constant velocity along its lane,
//     or IDM; boxes inflated by the margins and a time headway).
//  3. Goal: t >= min_plan_duration_s, |d| <= goal_lateral_tolerance_m in the target lane,
//     |dtheta| <= goal_dtheta_tolerance_deg, and holding the speed for terminal_check_s stays
//     collision-free. SST minimises the motion cost of SpaceTimeMergeProblem::MotionCost (time
//     off the lane centre, speed error, acceleration, jerk, heading offset and its change), so
//     it improves its plan as long as it runs.
//  4. Candidates besides SST's own, all computed before the search and checked by the same model
//     (every period valid; the goal reached) so that none is trusted more than SST's plans:
//     - Warm start: OMPL's SST cannot be seeded with a path, so the previous plan's remaining
//       controls are re-simulated from the new start (extended by lane keeping at constant speed
//       if they end early).
//     - Rule seeds (issue 16): a random tree with a small iteration cap often finds no way into a
//       dense lane although a simple rule does. The merge policy of planners/common/merge_policy.h
//       is rolled out (RolloutMerge, one decision per control period over the model's horizon)
//       for its own gap choice, for each of the seed_gaps earliest reachable gaps
//       (ReachableGaps) and for keeping the lane. Its heading rate is capped at
//       max_dtheta_change_deg per period, so its controls lie in SST's control space; each
//       control (a, dtheta in the ego's current lane) becomes a period of a plan (dtheta changed
//       in the target lane's frame, ToTargetLaneDtheta), and the plan ends at its first goal
//       state, as SST's plans do.
//     The rollouts cost microseconds; their time counts against the budget (SST gets the rest).
//  5. SST runs until max_iterations or budget_fraction of the planning budget (minus the time of
//     step 4), whichever comes first. Its state sampler draws with probability
//     gap_bias_probability a goal-like state inside a reachable gap's window of the target lane
//     (planners/common/gaps.h WindowAt at the sampled time, kept apart from the gap's vehicles by
//     the model's margins and headway, within the ego's reach): SST extends the node nearest to
//     a sample, so the tree grows towards the open gaps instead of only uniformly.
//  6. The cheapest goal-reaching plan (SST's, the warm start's or a rule seed's; stat
//     "plan_source") is executed: its first control, dtheta converted to the ego's own lane frame.
//  7. No goal-reaching plan ("fallback" = 1): the best safe plan known is executed instead of
//     blind braking -- among SST's approximate solution (its node nearest to the goal), the warm
//     start and the rule seeds (keeping the lane among them), the one that keeps the ego valid
//     longest -- its valid periods (cut at the first invalid one) plus how long braking at
//     fallback_decel_mps2 after them stays clear (ClearTime), since a plan is only as safe as
//     what can follow its end -- then the cheapest. Only if none is valid for even one period:
//     brake (fallback_decel_mps2, harder if the merge lane would otherwise end before a
//     stop; within the limits) and keep the lane. "failure_rate" counts such calls over the run.
// Seeding: OMPL's global RNG is never used for a decision. The state and control samplers draw
// from the planner's own std::mt19937_64 (seeded by Reset), and SST's internal RNG (goal bias,
// control duration) gets a local seed drawn from it (ompl::RNG::setLocalSeed). The nearest-
// neighbour structure (GNAT) has an internally seeded RNG, but it only shapes the tree of its
// exact queries, not their answers. The rule seeds are deterministic. So the same seed gives the
// same plans whenever the iteration cap, not the wall clock, ends the search (stat
// "time_limited" = 0).

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "planners/common/merge_policy.h"
#include "planners/ompl/space_time_merge.h"
#include "planners/planner.h"
#include "utilities/yaml_fields.h"

namespace merge {

/// The merge policy the rule seeds roll out: the shared policy (what idm_mobil executes) except
/// for IDM's time headway, 1.0 s instead of 1.5 s. The search's model asks only time_headway_s
/// (0.8 s) of the leader and of the follower; an ego that falls back to 1.5 s behind its new
/// leader in dense traffic lets the (non-reacting) follower into its headway box, and the seed
/// fails the model's check (e.g. a lane at 25 m/s with 75 m between vehicles: no valid seed at
/// 1.5 s, a merge in the first call at 1.0 s).
inline MergePolicyParams DefaultSeedPolicy() {
  MergePolicyParams policy;
  policy.tau = 1.0;
  // The search's traffic does not react to the ego: a seed that relies on the new follower
  // braking (the rule's forced merge near the lane's end) is invalid in it by construction.
  policy.acceptance.lag_brake_urgent = 0.0;
  return policy;
}

/// Typed parameters of the "ompl_sst" planner; YAML keys carry their units, angles in degrees.
struct OmplSstParams {
  SpaceTimeMergeParams model;  ///< the search problem (keys listed in Serialize)

  // ---- SST.
  int max_iterations = 10000;        ///< iteration cap per call (reproducible searches)
  double budget_fraction = 0.5;      ///< wall-clock cap: this fraction of the planning budget
  double max_motion_duration = 2.0;  ///< longest hold of one SST control [s] (whole periods, >= 1)
  double selection_radius = 0.5;     ///< SST's delta_BN in the weighted state metric [-]
  double pruning_radius = 0.25;      ///< SST's delta_s in the weighted state metric [-]
  double zero_control_probability = 0.25;  ///< P(a = 0), P(dtheta change = 0) of a control
  bool warm_start = true;                  ///< re-check the previous plan (see the header comment)
  /// P(a state sample lies in a reachable gap's window of the target lane instead of uniformly
  /// in the reachable set) [-]
  double gap_bias_probability = 0.3;
  /// The headway of the predicted vehicles' boxes (time_headway_s) shrinks by this fraction at
  /// urgency 1 (the ego at the merge deadline), linearly from 0 where the change becomes
  /// allowed, evaluated at each prediction step where the ego would be at its current speed: a
  /// forced merge accepts short gaps near the lane's end [-], key headway_urgency_shrink.
  double headway_urgency_shrink = 0.7;

  // ---- Rule seeds (see the header comment).
  bool rule_seeds = true;  ///< roll out the merge policy as candidate plans
  int seed_gaps = 3;       ///< one seed per reachable gap, for this many earliest ones
  MergePolicyParams seed_policy = DefaultSeedPolicy();  ///< merge_policy.h's keys

  // ---- Fallback.
  double fallback_decel = 1.0;  ///< braking of the fallback [m/s^2], > 0 (harder if needed);
                                ///< also the braking a fallback plan must be able to end with
  double k_lateral = 0.5;       ///< lane keeping of the fallback: lateral speed per m [1/s]

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("horizon_s", &model.horizon_s, yaml::Positive());
    a->Visit("min_plan_duration_s", &model.min_plan_duration, yaml::Positive());
    a->Visit("check_step_s", &model.check_step, yaml::Positive());
    a->Visit("integration_step_s", &model.integration_step, yaml::Positive());
    a->Visit("v_des_mps", &model.v_des, yaml::Positive());
    a->Visit("v_max_mps", &model.v_max, yaml::Positive());
    a->Visit("goal_lateral_tolerance_m", &model.goal_lateral_tolerance, yaml::Positive());
    a->VisitDegrees("goal_dtheta_tolerance_deg", &model.goal_dtheta_tolerance,
                    yaml::InRange{0.01, 45.0});
    a->Visit("terminal_check_s", &model.terminal_check, yaml::NonNegative());
    a->Visit("margin_lon_m", &model.margin_lon, yaml::NonNegative());
    a->Visit("margin_lon_growth_mps", &model.margin_lon_growth, yaml::NonNegative());
    a->Visit("margin_lat_m", &model.margin_lat, yaml::NonNegative());
    a->Visit("time_headway_s", &model.time_headway, yaml::NonNegative());
    a->Visit("headway_ramp_s", &model.headway_ramp, yaml::Positive());
    a->VisitDegrees("max_dtheta_change_deg", &model.max_dtheta_change, yaml::Positive());
    a->Visit("usable_width_margin_m", &model.usable_width_margin, yaml::NonNegative());
    a->Visit("lateral_prediction_s", &model.lateral_prediction, yaml::NonNegative());
    a->VisitEnum("prediction", &model.prediction,
                 {{"constant_velocity", TrafficPrediction::kConstantVelocity},
                  {"idm", TrafficPrediction::kIdm}});
    a->Visit("w_lateral", &model.w_lateral, yaml::NonNegative());
    a->Visit("w_speed", &model.w_speed, yaml::NonNegative());
    a->Visit("w_accel", &model.w_accel, yaml::NonNegative());
    a->Visit("w_jerk", &model.w_jerk, yaml::NonNegative());
    a->Visit("w_dtheta", &model.w_dtheta, yaml::NonNegative());
    a->Visit("w_dtheta_rate", &model.w_dtheta_rate, yaml::NonNegative());
    a->Visit("max_iterations", &max_iterations,
             yaml::Satisfies{[](int v) { return v >= 1; }, "an integer >= 1"});
    a->Visit("budget_fraction", &budget_fraction,
             yaml::Satisfies{[](double v) { return v > 0.0 && v <= 1.0; }, "a number in (0, 1]"});
    a->Visit("max_motion_duration_s", &max_motion_duration, yaml::Positive());
    a->Visit("selection_radius", &selection_radius, yaml::Positive());
    a->Visit("pruning_radius", &pruning_radius, yaml::Positive());
    a->Visit("zero_control_probability", &zero_control_probability, yaml::InRange{0.0, 1.0});
    a->Visit("warm_start", &warm_start);
    a->Visit("gap_bias_probability", &gap_bias_probability, yaml::InRange{0.0, 1.0});
    a->Visit("headway_urgency_shrink", &headway_urgency_shrink, yaml::InRange{0.0, 1.0});
    a->Visit("rule_seeds", &rule_seeds);
    a->Visit("seed_gaps", &seed_gaps,
             yaml::Satisfies{[](int v) { return v >= 0; }, "an integer >= 0"});
    a->Visit("seed_policy", &seed_policy);
    a->Visit("fallback_decel_mps2", &fallback_decel, yaml::Positive());
    a->Visit("k_lateral_per_s", &k_lateral, yaml::Positive());
  }

  /// True if every field satisfies the constraints of Serialize (seed_policy: its own IsValid)
  /// and the cross-field ones (min_plan_duration < horizon, integration_step <= check_step);
  /// otherwise false with *error naming the field.
  bool IsValid(std::string* error = nullptr) const;
};

/// One motion of a plan (one SST control): the acceleration `a` [m/s^2] held for `periods`
/// control periods, while the heading offset to the target lane changes by `dtheta_change` [rad]
/// at the start of every period (then is held for the period, as the simulator holds it),
/// clamped to the vehicle limit.
struct PlanMotion {
  double a = 0.0;
  double dtheta_change = 0.0;
  int periods = 1;
  bool operator==(const PlanMotion&) const = default;
};

/// The "ompl_sst" planner.
class OmplSstPlanner : public Planner {
 public:
  /// Throws std::invalid_argument if !params.IsValid().
  explicit OmplSstPlanner(OmplSstParams params = {});
  ~OmplSstPlanner() override;

  std::string type() const override { return "ompl_sst"; }
  std::vector<std::string> StatKeys() const override {
    return {"failure_rate",     "fallback",        "fallback_safe_s", "merge_lane_end_m",
            "nodes_sampled",    "plan_duration_s", "plan_found",      "plan_segments",
            "plan_source",      "propagations",    "reachable_gaps",  "rule_seeds",
            "rule_seeds_valid", "solution_cost",   "solution_found",  "sst_cost",
            "start_invalid",    "time_limited",    "urgency",         "warm_start_used"};
  }
  const OmplSstParams& params() const { return params_; }

 protected:
  void DoReset(std::uint64_t seed, const ScenarioContext& context) override;
  /// Stats: "nodes_sampled" (SST iterations), "propagations" (control propagations tried),
  /// "solution_found" (SST reached the goal, 0/1), "sst_cost" (SST's best; absent if none),
  /// "rule_seeds" (distinct seed plans), "rule_seeds_valid" (of them, goal-reaching),
  /// "reachable_gaps" (ReachableGaps from the start), "plan_found" (a goal-reaching plan existed
  /// this call, 0/1), "fallback" (= 1 - plan_found), "plan_source" (of the executed control: 0
  /// SST, 1 warm start, 2 rule seed, 3 braking), "warm_start_used" (plan_source == 1, 0/1),
  /// "failure_rate" (calls without a goal-reaching plan / calls, since Reset), "solution_cost"
  /// (cost of the executed goal-reaching plan; absent on fallback), "fallback_safe_s" (how long
  /// the executed fallback plan and braking after it stay clear; absent otherwise), "time_limited"
  /// (the wall clock ended the search, 0/1), "plan_duration_s", "plan_segments" (motions of the
  /// executed plan; absent when braking), "merge_lane_end_m" (distance to the merge lane's end;
  /// absent in the target lane), "start_invalid" (0/1: the present state already violates the
  /// margins).
  PlanResult DoPlan(const Observation& observation, const PlanningBudget& budget) override;

 private:
  struct Corridors;
  const MergeCorridor& CorridorFor(const Observation& observation);

  OmplSstParams params_;
  ScenarioContext context_;
  std::mt19937_64 engine_;
  std::unique_ptr<Corridors> corridors_;
  std::vector<PlanMotion> previous_plan_;  // as planned at previous_time_
  double previous_time_ = 0.0;
  long calls_ = 0;         // planning calls since Reset
  long failed_calls_ = 0;  // ... of which without a goal-reaching plan
};

/// Registry factory: reads `params` strictly into OmplSstParams.
std::unique_ptr<Planner> MakeOmplSstPlanner(const yaml::RawNode& params);

}  // namespace merge
