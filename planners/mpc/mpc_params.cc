// MpcParams' validation (the constraints of MpcParams::Serialize, for params built in code) and
// the registry factory that reads the params from YAML.

#include <cmath>
#include <memory>
#include <string>
#include <utility>

#include "planners/mpc/mpc_planner.h"
#include "planners/registry.h"

namespace merge {
namespace {

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

}  // namespace

bool MpcParams::IsValid(std::string* error) const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!positive(horizon_s)) return Fail(error, "MpcParams: horizon_s must be > 0");
  if (!positive(knot_s)) return Fail(error, "MpcParams: knot_s must be > 0");
  if (knot_s > horizon_s) return Fail(error, "MpcParams: knot_s must not exceed horizon_s");
  if (substeps < 1 || substeps > 20) {
    return Fail(error, "MpcParams: integration_substeps must be in [1, 20]");
  }
  if (!positive(v_des)) return Fail(error, "MpcParams: v_des_mps must be > 0");
  for (const auto& [name, value] : {std::pair<const char*, double>{"r_acc", r_acc},
                                    {"r_steer_per_deg2", r_steer_per_deg2},
                                    {"r_vel", r_vel},
                                    {"r_center", r_center},
                                    {"r_cst", r_cst},
                                    {"r_end", r_end},
                                    {"r_dist", r_dist},
                                    {"r_collision", r_collision},
                                    {"r_bounds", r_bounds},
                                    {"r_gap", r_gap},
                                    {"r_acc_rate", r_acc_rate},
                                    {"r_steer_rate_per_deg2", r_steer_rate_per_deg2},
                                    {"collision_lon_margin_m", collision_lon_margin},
                                    {"collision_lat_margin_m", collision_lat_margin},
                                    {"collision_time_gap_s", collision_time_gap},
                                    {"gap_min_m", gap_min},
                                    {"gap_time_front_s", gap_time_front},
                                    {"gap_time_rear_s", gap_time_rear},
                                    {"gap_urgency_shrink", gap_urgency_shrink},
                                    {"lane_overlap_m", lane_overlap},
                                    {"usable_width_margin_m", usable_width_margin}}) {
    if (!non_negative(value)) {
      return Fail(error, std::string("MpcParams: ") + name + " must be >= 0");
    }
  }
  if (!positive(in_lane_softness)) return Fail(error, "MpcParams: in_lane_softness_m must be > 0");
  if (!(gap_hysteresis >= 0.0 && gap_hysteresis <= 0.9)) {
    return Fail(error, "MpcParams: gap_hysteresis must be in [0, 0.9]");
  }
  if (max_gaps < 1 || max_gaps > 20) return Fail(error, "MpcParams: max_gaps must be in [1, 20]");
  if (!(dtheta_max >= 0.1 * yaml::kRadiansPerDegree &&
        dtheta_max <= 45.0 * yaml::kRadiansPerDegree)) {
    return Fail(error, "MpcParams: dtheta_max must be in [0.1, 45] deg");
  }
  if (!positive(dtheta_rate_max)) {
    return Fail(error, "MpcParams: dtheta_rate_max_deg_per_s must be > 0");
  }
  if (max_iterations < 1 || max_iterations > 1000) {
    return Fail(error, "MpcParams: max_iterations must be in [1, 1000]");
  }
  if (!positive(max_solve_ms)) return Fail(error, "MpcParams: max_solve_ms must be > 0");
  return true;
}

std::unique_ptr<Planner> MakeMpcPlanner(const yaml::RawNode& params) {
  return std::make_unique<MpcPlanner>(ReadPlannerParams<MpcParams>(params));
}

}  // namespace merge
