#include "planners/pomdp_abt/pomdp_abt_params.h"

#include <cmath>
#include <limits>

#include "models/idm.h"

namespace merge {
namespace {

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = "PomdpAbtParams: " + message;
  return false;
}

bool NonNegative(double v) { return std::isfinite(v) && v >= 0.0; }
bool Positive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

abt::SolverParams PomdpAbtParams::Solver() const {
  abt::SolverParams p;
  // Root-parallel: each of the trees runs its share of n_ep.
  p.episodes = solver.threads > 1 ? (solver.episodes + solver.threads - 1) / solver.threads
                                  : solver.episodes;
  p.time_budget_ms = solver.time_budget_ms;
  p.max_depth = solver.depth;
  p.ucb_c = solver.ucb_c;
  p.discount = solver.discount;
  p.num_particles = solver.particles;
  // .inf: every search observation matches (distance 0), and +inf, the distance that never
  // matches (the real observation against a search edge), must stay above the threshold.
  p.observation_threshold = std::isinf(observation.threshold) ? std::numeric_limits<double>::max()
                                                              : observation.threshold;
  p.replenish_attempts_per_particle = solver.replenish_attempts_per_particle;
  p.episode_end = solver.episode_end;
  p.episodes_include_reused = solver.episodes_include_reused;
  p.deadline_from_caller = true;  // every planning call has a budget (PlanningBudget)
  return p;
}

bool PomdpAbtParams::IsValid(std::string* error) const {
  std::string why;
  if (!(solver.threads >= 1 && solver.threads <= 64)) {
    return Fail(error, "solver.threads must be in [1, 64]");
  }
  if (!Solver().IsValid(&why)) return Fail(error, "solver: " + why);
  if (!(observation.threshold >= 0.0)) return Fail(error, "observation.threshold_m must be >= 0");
  if (!(observation.update_threshold >= 0.0) || !std::isfinite(observation.update_threshold)) {
    return Fail(error, "observation.update_threshold_m must be finite and >= 0");
  }
  if (!(reward.collision_margin >= 0.0 && reward.collision_margin <= 5.0)) {
    return Fail(error, "reward.collision_margin_m must be in [0, 5]");
  }
  if (!NonNegative(observation.velocity_weight)) {
    return Fail(error, "observation.velocity_weight_s must be >= 0");
  }
  if (actions.accelerations.empty() || actions.dthetas.empty()) {
    return Fail(error, "actions.a_mps2 and actions.dtheta_deg must not be empty");
  }
  bool steering = false;
  for (double a : actions.accelerations) {
    if (!std::isfinite(a)) return Fail(error, "actions.a_mps2 must be finite");
  }
  for (double dtheta : actions.dthetas) {
    if (!(std::isfinite(dtheta) && std::abs(dtheta) <= 45.0 * yaml::kRadiansPerDegree)) {
      return Fail(error, "actions.dtheta_deg must be in [-45, 45]");
    }
    steering = steering || dtheta != 0.0;
  }
  if (!steering) return Fail(error, "actions.dtheta_deg needs a non-zero heading offset");
  const PomdpAbtRewardSettings& w = reward;
  for (double value : {w.R_crash, w.R_acc, w.R_steer_per_deg2, w.R_vel, w.R_center, w.R_cst,
                       w.R_end, w.R_dist, w.R_h}) {
    if (!NonNegative(value)) return Fail(error, "reward coefficients must be >= 0");
  }
  if (!Positive(w.v_des)) return Fail(error, "reward.v_des_mps must be > 0");
  if (!Positive(w.min_time_left)) return Fail(error, "reward.min_time_left_s must be > 0");
  if (w.crash_substeps < 1 || w.crash_substeps > 100) {
    return Fail(error, "reward.crash_substeps must be in [1, 100]");
  }
  IdmParams idm_params;
  idm_params.a_max = idm.a_max;
  idm_params.a_min = idm.a_min;
  idm_params.tau = idm.tau;
  idm_params.delta = idm.delta;
  idm_params.d_min = idm.d_min;
  idm_params.v_des = idm.v_des;
  if (!idm_params.IsValid(&why)) return Fail(error, "idm: " + why);
  if (!(yielding.probability >= 0.0 && yielding.probability <= 1.0)) {
    return Fail(error, "yielding.probability must be in [0, 1]");
  }
  if (!yielding.decel.IsValid(&why)) return Fail(error, "yielding.yield_decel_mps2: " + why);
  if (yielding.enabled && !(yielding.decel.min > 0.0 && yielding.decel.max <= 12.0)) {
    return Fail(error, "yielding.yield_decel_mps2 must have min > 0 and max <= 12");
  }
  for (double value :
       {sigma.v_des_variance, sigma.accel_variance, q.position_variance, q.velocity_variance,
        r.position_variance, r.velocity_variance, r.heading_variance}) {
    if (!NonNegative(value)) return Fail(error, "variances (Sigma, Q, R) must be >= 0");
  }
  if (!Positive(lane_probability.distance_exponent)) {
    return Fail(error, "lane_probability.distance_exponent must be > 0");
  }
  if (!NonNegative(lane_probability.heading_gain)) {
    return Fail(error, "lane_probability.heading_gain must be >= 0");
  }
  if (!(lane_probability.min_probability >= 0.0 && lane_probability.min_probability <= 0.5)) {
    return Fail(error, "lane_probability.min_probability must be in [0, 0.5]");
  }
  if (belief.max_vehicles < 0 || belief.max_vehicles > 24) {
    return Fail(error, "belief.max_vehicles must be in [0, 24]");
  }
  if (!Positive(belief.rebuild_ego_error))
    return Fail(error, "belief.rebuild_ego_error_m must be > 0");
  return true;
}

}  // namespace merge
