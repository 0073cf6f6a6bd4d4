#pragma once
// The optimisation-based baseline (issue 6): receding-horizon model predictive control of the
// ego's controls (a, dtheta) with Ceres Solver, with a cost that mirrors the POMDP's reward so
// that the comparison is about the method, not the objective.
//
// External documentation:
//  - Reference paper (the reward mirrored here): Kollarcik & Hanzalek, "POMDP-based trajectory
//    planning for on-ramp highway merging", section "Reward Function and Heuristics", Table 1.
//  - Ceres Solver (S. Agarwal, K. Mierle et al., http://ceres-solver.org): trust-region
//    Levenberg-Marquardt with bounds, automatic differentiation with dual numbers (Jets).
//  - Decision layer: the reference paper's related work cites a "reference model" (its
//    ref. [WANG]) that chooses the merge with Monte Carlo tree search and executes it with MPC;
//    here the discrete choice is an enumeration of the target lane's gaps with one MPC solve per
//    gap, as in sampling one optimisation per target end state (M. Werling, J. Ziegler,
//    S. Kammel, S. Thrun, "Optimal trajectory generation for dynamic street scenarios in a
//    Frenet frame", ICRA 2010).
//
// At every planning call:
//  1. Frame. Everything is expressed in the TARGET lane's Frenet frame (the merge frame of
//     planners/mpc/mpc_problem.h): the ego's (p, d) on its lane is mapped with Road::MapToLane,
//     so a merge is a change of d from about -3.75 m to 0 and the end of the merge lane is a
//     bound on p while d is still beyond the boundary. Road quantities along the horizon
//     (curvature, widths, road edges, the merge lane's centre and heading offset) are sampled
//     into piecewise-linear tables at 1 m.
//  2. Prediction of the others. Each measured vehicle is placed on its lane with
//     Road::ProjectToNearestLane (p, d, speed = velocity . lane heading), then predicted along
//     that lane at constant speed (default) or with IDM behind its predicted leader in the same
//     lane (`prediction: idm`, the paper's Table 1 IDM parameters, desired speed raised to the
//     vehicle's current speed), and mapped into the merge frame. They do not react to the ego.
//  3. Gaps. The vehicles in the target lane (rectangle reaching `lane_overlap_m` into it) are
//     sorted by p; the gaps before, between and after them define p-windows over time,
//       lo(t) = p_F(t) + (L_F + L)/2 + gap_min_m + gap_time_rear_s * v_F,
//       hi(t) = p_L(t) - (L_L + L)/2 - gap_min_m - gap_time_front_s * v_L,
//     the time parts scaled by 1 - gap_urgency_shrink * u, u in [0, 1] how far the ego would
//     have come at its current speed by t from where the change becomes allowed to the deadline
//     (forced merging, as the rule planners' gap acceptance: without it no window fits a dense
//     platoon's 35 m gaps at 23 m/s).
//     Gaps the ego cannot reach within the horizon are dropped; of the rest the `max_gaps`
//     nearest to the ego's constant-speed prediction are kept. Once in the target lane only the
//     ego's own gap is kept (its window then acts as car following).
//  4. One problem per gap (mpc_problem.h: the cost, the Frenet rollout templated for Jets, the
//     smooth collision penalties), solved by Ceres from the cheapest of: the warm start (that
//     gap's previous solution shifted by the time since the last call) and a family of merge
//     manoeuvres (constant acceleration for 3 s; from t_enter on the heading offset ramped at
//     the rate limit to dtheta_max towards the target centre and back; a grid of 8
//     accelerations x 6 t_enter). Without the family the solver stays in the local minimum
//     "keep out of the target lane" whenever entering a gap first needs a speed change.
//     Bounds (Ceres parameter bounds): a within the vehicle limits, |dtheta| <= dtheta_max, and
//     the first knot's dtheta within dtheta_rate_max * period of the held one; later knots keep
//     the rate limit through a penalty (mpc_problem.h).
//  5. Check and choice. Each solution is rolled out with the simulator's own model
//     (StepEgoFast at 0.1 s on the real road) and checked with BoxesOverlap against the
//     predicted rectangles and with CheckRoadBounds. The lowest-cost collision-free, in-bounds
//     solution is chosen (the previous call's gap with its cost discounted by gap_hysteresis);
//     if there is none, the one whose first predicted conflict is latest.
//     Its first knot is the control.
// Determinism: no random stream; the result depends only on the observations and the previous
// solutions (cleared by Reset), as long as no solve hits its wall-clock cap (max_solve_ms,
// split over the gaps; default 250 ms against a typical 5-15 ms per call, so the iteration limit
// is what binds).

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "planners/mpc/mpc_problem.h"
#include "planners/planner.h"
#include "utilities/yaml_fields.h"

namespace merge {

namespace mpc {  // the steps of a planning call (planners/mpc/mpc_plan_steps.h)
struct CallSetup;
struct Candidate;
struct MpcGap;
struct PredictedVehicle;
struct SolveOutcome;
}  // namespace mpc

/// How the MPC predicts the other vehicles.
enum class MpcPrediction {
  kConstantVelocity,  ///< constant speed along their lane
  kIdm,               ///< IDM behind their predicted leader in the same lane
};

/// Typed parameters of the "mpc" planner. Cost weights default to the reference paper's Table 1
/// (keys r_*); those marked "ours" have no counterpart in the paper.
struct MpcParams {
  // ---- Horizon.
  double horizon_s = 8.0;  ///< [s], key horizon_s
  double knot_s = 0.5;     ///< knot spacing [s], key knot_s; the first knot lasts
                           ///< max(knot_s, control period) so that it is what the simulator holds
  int substeps = 1;       ///< integration steps per knot, key integration_substeps (the
                          ///< speed is integrated exactly within a step; finer steps mainly
                          ///< sample the collision penalties more densely)

  // ---- Paper's reward (Table 1).
  double v_des = 27.8;            ///< [m/s], key v_des_mps
  double r_acc = 100.0;           ///< R_acc [1/(m/s^2)^2], key r_acc
  double r_steer_per_deg2 = 10.0; ///< R_steer = 10 (180/pi)^2 per rad^2, key r_steer_per_deg2
  double r_vel = 100.0;           ///< R_vel, key r_vel
  double r_center = 500.0;        ///< R_center [1/m^2], key r_center
  double r_cst = 1000.0;          ///< R_cst, key r_cst
  double r_end = 10000.0;         ///< R_end, key r_end
  double r_dist = 500.0;          ///< R_dist [1/m^2], key r_dist
  /// Weight of the smooth collision penalty hinge(1 - f)^2 (the paper's R_crash, 1e6), key
  /// r_collision.
  double r_collision = 1.0e6;
  /// Weight of the road-bound, solid-line and deadline penalties per m^2 (R_crash), key r_bounds.
  double r_bounds = 1.0e6;

  // ---- Ours.
  double r_gap = 1.0e4;               ///< gap window penalty [1/m^2], key r_gap
  double r_acc_rate = 100.0;          ///< [1/(m/s^3)^2], key r_acc_rate
  double r_steer_rate_per_deg2 = 10.0;  ///< [1/(deg/s)^2], key r_steer_rate_per_deg2
  double collision_lon_margin = 1.0;  ///< [m], key collision_lon_margin_m
  double collision_lat_margin = 0.2;  ///< [m], key collision_lat_margin_m
  double collision_time_gap = 0.3;    ///< times the rear vehicle's speed [s], key
                                      ///< collision_time_gap_s
  double gap_min = 2.0;               ///< bumper-to-bumper part of a gap window [m], key gap_min_m
  double gap_time_front = 0.8;        ///< [s] behind the gap's leader, key gap_time_front_s
  double gap_time_rear = 0.6;         ///< [s] ahead of the gap's follower, key gap_time_rear_s
  double gap_urgency_shrink = 0.7;    ///< the time parts' reduction at u = 1 [-], key
                                      ///< gap_urgency_shrink
  double lane_overlap = 0.3;          ///< a vehicle reaching this far into the target lane is
                                      ///< in it [m], key lane_overlap_m
  double in_lane_softness = 0.1;      ///< width of the smooth lane indicators [m], key
                                      ///< in_lane_softness_m
  double usable_width_margin = 0.3;   ///< the merge lane ends where narrower than the ego's
                                      ///< width + this [m], key usable_width_margin_m
  int max_gaps = 3;                   ///< candidate gaps solved per call, key max_gaps
  /// The previously chosen gap's cost counts this fraction less when choosing [-], key
  /// gap_hysteresis.
  double gap_hysteresis = 0.1;
  MpcPrediction prediction = MpcPrediction::kConstantVelocity;  ///< key prediction
  /// Heading-rate limit [rad/s], key dtheta_rate_max_deg_per_s: the first knot's heading offset
  /// stays within this rate times the control period of the held one (a Ceres parameter
  /// bound), later knot changes are penalised beyond it (comfort: a 5 deg step in one call is a
  /// lateral jerk spike past nuPlan's bound).
  double dtheta_rate_max = 4.0 * yaml::kRadiansPerDegree;
  double dtheta_max = 5.0 * yaml::kRadiansPerDegree;  ///< |dtheta| bound [rad], key
                                                      ///< dtheta_max_deg (also capped by the
                                                      ///< vehicle limits)

  // ---- Solver.
  int max_iterations = 10;     ///< Ceres iterations per gap, key max_iterations
  double max_solve_ms = 250.0; ///< wall-clock cap of all solves of one call [ms], key
                               ///< max_solve_ms (also capped at 70 % of the call's budget)

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("horizon_s", &horizon_s, yaml::Positive());
    a->Visit("knot_s", &knot_s, yaml::Positive());
    a->Visit("integration_substeps", &substeps, yaml::InRange{1, 20});
    a->Visit("v_des_mps", &v_des, yaml::Positive());
    a->Visit("r_acc", &r_acc, yaml::NonNegative());
    a->Visit("r_steer_per_deg2", &r_steer_per_deg2, yaml::NonNegative());
    a->Visit("r_vel", &r_vel, yaml::NonNegative());
    a->Visit("r_center", &r_center, yaml::NonNegative());
    a->Visit("r_cst", &r_cst, yaml::NonNegative());
    a->Visit("r_end", &r_end, yaml::NonNegative());
    a->Visit("r_dist", &r_dist, yaml::NonNegative());
    a->Visit("r_collision", &r_collision, yaml::NonNegative());
    a->Visit("r_bounds", &r_bounds, yaml::NonNegative());
    a->Visit("r_gap", &r_gap, yaml::NonNegative());
    a->Visit("r_acc_rate", &r_acc_rate, yaml::NonNegative());
    a->Visit("r_steer_rate_per_deg2", &r_steer_rate_per_deg2, yaml::NonNegative());
    a->Visit("collision_lon_margin_m", &collision_lon_margin, yaml::NonNegative());
    a->Visit("collision_lat_margin_m", &collision_lat_margin, yaml::NonNegative());
    a->Visit("collision_time_gap_s", &collision_time_gap, yaml::NonNegative());
    a->Visit("gap_min_m", &gap_min, yaml::NonNegative());
    a->Visit("gap_time_front_s", &gap_time_front, yaml::NonNegative());
    a->Visit("gap_time_rear_s", &gap_time_rear, yaml::NonNegative());
    a->Visit("gap_urgency_shrink", &gap_urgency_shrink, yaml::InRange{0.0, 1.0});
    a->Visit("lane_overlap_m", &lane_overlap, yaml::NonNegative());
    a->Visit("in_lane_softness_m", &in_lane_softness, yaml::Positive());
    a->Visit("usable_width_margin_m", &usable_width_margin, yaml::NonNegative());
    a->Visit("max_gaps", &max_gaps, yaml::InRange{1, 20});
    a->Visit("gap_hysteresis", &gap_hysteresis, yaml::InRange{0.0, 0.9});
    a->VisitEnum("prediction", &prediction,
                 {{"constant_velocity", MpcPrediction::kConstantVelocity},
                  {"idm", MpcPrediction::kIdm}});
    a->VisitDegrees("dtheta_rate_max_deg_per_s", &dtheta_rate_max, yaml::Positive());
    a->VisitDegrees("dtheta_max_deg", &dtheta_max, yaml::InRange{0.1, 45.0});
    a->Visit("max_iterations", &max_iterations, yaml::InRange{1, 1000});
    a->Visit("max_solve_ms", &max_solve_ms, yaml::Positive());
  }

  /// True if every field satisfies the constraints of Serialize (for params built in code);
  /// otherwise false with *error naming the field.
  bool IsValid(std::string* error = nullptr) const;
};

/// The "mpc" planner.
class MpcPlanner : public Planner {
 public:
  /// Throws std::invalid_argument if !params.IsValid().
  explicit MpcPlanner(MpcParams params = {});
  ~MpcPlanner() override;

  std::string type() const override { return "mpc"; }
  std::vector<std::string> StatKeys() const override {
    return {"chosen_gap",       "collision_free",  "evaluation_ms",    "final_cost",
            "first_conflict_s", "gap_follower_id", "gap_leader_id",    "gaps",
            "initial_cost",     "iterations",      "iterations_total", "jacobian_evaluations",
            "linear_solver_ms", "obstacle_pairs",  "solve_capped",     "solve_ms",
            "target_d_m",       "urgency",         "warm_started",     "candidate*"};
  }
  const MpcParams& params() const { return params_; }

 protected:
  void DoReset(std::uint64_t seed, const ScenarioContext& context) override;
  /// Stats: "gaps" (candidates solved), "chosen_gap" (index of the chosen gap counted from the
  /// rear in the target lane's sorted order), "gap_leader_id" / "gap_follower_id" (track ids,
  /// -1 for none), "iterations" (Ceres iterations of the chosen solve), "iterations_total"
  /// (over all gaps), "initial_cost" / "final_cost" (of the chosen solve), "collision_free"
  /// (0/1: the chosen rollout passed BoxesOverlap and CheckRoadBounds over the horizon),
  /// "first_conflict_s" (time of its first predicted overlap or bound violation; horizon if
  /// none), "warm_started" (0/1), "obstacle_pairs" (vehicle-step pairs in the cost),
  /// "target_d_m" (ego's d in the target lane's frame), "solve_capped" (0/1: a solve was cut by
  /// the wall-clock cap or a gap was skipped), "solve_ms" (time spent in Ceres), "evaluation_ms"
  /// and "linear_solver_ms" (its parts), "jacobian_evaluations"; per solved candidate k (in
  /// the order solved) "candidate<k>_gap", "candidate<k>_cost", "candidate<k>_free".
  PlanResult DoPlan(const Observation& observation, const PlanningBudget& budget) override;

 private:
  // Knot controls of one gap's last solution, with the absolute start time of each knot.
  struct Solution {
    std::vector<double> knot_start;  // [s] since scenario start
    std::vector<double> a;           // [m/s^2]
    std::vector<double> dtheta;      // [rad]
  };

  // The steps of DoPlan that use the state below (the others are in mpc_plan_steps.h).
  // The call's corridor: the cached static tables of its source lane and this call's scalars.
  void SetUpCorridor(const mpc::CallSetup& call, mpc::MpcProblem* problem);
  // One solve per gap from its best initial guess, each solution checked by a rollout; keeps
  // the solutions in previous_ for the next call's warm starts.
  mpc::SolveOutcome SolveGaps(const mpc::CallSetup& call, const PlanningBudget& budget,
                              const std::vector<mpc::PredictedVehicle>& vehicles,
                              const std::vector<mpc::MpcGap>& gaps, mpc::MpcProblem* problem);
  // The gap's previous solution (key as in previous_) shifted to this call's knot start times,
  // if there is one.
  std::optional<std::pair<std::vector<double>, std::vector<double>>> WarmStart(
      const std::pair<int, int>& key, const std::vector<double>& knot_start, int num_knots) const;
  // The candidate whose first knot is the control; remembers its gap in chosen_key_.
  const mpc::Candidate& ChooseCandidate(const std::vector<mpc::Candidate>& candidates,
                                        const std::vector<mpc::PredictedVehicle>& vehicles);

  MpcParams params_;
  ScenarioContext context_;
  // Previous solution per gap, keyed by (leader track id, follower track id), -1 for none.
  std::map<std::pair<int, int>, Solution> previous_;
  // The static corridor tables per (road, target lane, source lane or -1 in the target lane,
  // source on the right).
  std::map<std::tuple<const Road*, int, int, bool>, mpc::Corridor> corridors_;
  // The gap chosen at the previous call.
  std::optional<std::pair<int, int>> chosen_key_;
};

/// Registry factory: reads `params` strictly into MpcParams (yaml::YamlError on an unknown key or
/// a bad value).
std::unique_ptr<Planner> MakeMpcPlanner(const yaml::RawNode& params);

}  // namespace merge
