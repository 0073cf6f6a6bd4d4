#pragma once
// Vehicle dynamics of the reference paper (Dynamics Model section):
//  - non-ego vehicles: single-mass model along their lane (eqs. modelNonEgoFirst..Last);
//  - ego vehicle: discretised Frenet-frame point model with lane change (eqs. for p_hat, d_hat and
//    modelEgoFirst..Last).
// Positions p are arc lengths along a lane's centreline [m], d is the signed lateral offset from it
// (left of the driving direction positive) [m], v the longitudinal speed [m/s]. Global poses are in
// the road's local metric frame (see models/lane.h).

#include "models/road.h"

namespace merge {

/// s_i = [p_i, v_i, mu_i] of a non-ego vehicle (paper, Topology Discretization).
struct NonEgoState {
  double p = 0.0;  ///< position along the lane [m]
  double v = 0.0;  ///< longitudinal speed [m/s], >= 0
  int lane = 0;    ///< mu_i: index into Road::lanes()
};

/// Paper eqs. (modelNonEgoFirst..Last): p += v dt + a dt^2 / 2 + nu1, v += a dt + nu2, lane kept.
/// a [m/s^2] is the vehicle's acceleration (e.g. IdmAcceleration), [nu1 [m], nu2 [m/s]] ~ N(0, Q)
/// is drawn by the caller (paper Table 1: Q = 0).
/// Vehicles do not reverse (not in the paper, which never reaches v < 0 with its parameters): if
/// the deceleration would stop the vehicle within the step (v + a dt < 0), it stops at
/// p + v^2 / (2 |a|) (+ nu1) with v = 0; the speed after adding nu2 is clamped at 0.
/// Inline: the POMDP model calls it for every vehicle of every simulated step.
inline NonEgoState StepNonEgo(const NonEgoState& state, double a, double dt, double nu1 = 0.0,
                              double nu2 = 0.0) {
  NonEgoState next = state;
  if (a < 0.0 && state.v + a * dt < 0.0) {
    // Stops within the step: travel v^2 / (2 |a|), then stand still.
    next.p = state.p + 0.5 * state.v * state.v / -a + nu1;
    next.v = nu2;
  } else {
    // Paper eqs. (modelNonEgoFirst..Last).
    next.p = state.p + state.v * dt + 0.5 * a * dt * dt + nu1;
    next.v = state.v + a * dt + nu2;
  }
  next.v = next.v > 0.0 ? next.v : 0.0;
  return next;
}

/// s_0 = [p_0, d_0, v_0, mu_0] of the ego vehicle (paper, Topology Discretization).
struct EgoState {
  double p = 0.0;  ///< position along lane `lane` [m]
  double d = 0.0;  ///< signed distance from the lane's centreline, left positive [m]
  double v = 0.0;  ///< longitudinal speed [m/s], >= 0
  int lane = 0;    ///< mu_0: index into Road::lanes()
};

/// The ego's control input (paper, Formal Problem Definition).
struct EgoControl {
  double a = 0.0;       ///< longitudinal acceleration a_0 [m/s^2]
  double dtheta = 0.0;  ///< heading minus lane direction Delta theta [rad], left (CCW) positive
};

/// Frenet scale 1 - d kappa is clamped from below to this value, so a state with d beyond the
/// lane's radius of curvature (|d| >= 0.9 R; impossible on highway geometry) cannot divide by zero
/// or run backwards.
inline constexpr double kMinFrenetScale = 0.1;

/// One step of the paper's ego model:
///   p_hat = p + v cos(dtheta) / (1 - d kappa(p)) dt,   d_hat = d + v sin(dtheta) dt,
///   v'    = max(0, v + a dt)   (the paper's v + a dt; we clamp at 0: the ego does not reverse).
/// Lane change (paper eqs. modelEgoFirst..Last): if d_hat > w(p_hat) / 2 and Road::ChangeTargetAt
/// gives a left neighbour at p_hat (resp. -d_hat > w(p_hat) / 2 and a right one), the state is
/// re-projected into the neighbour, (p', d') = epsilon/d_neighbour(lambda_lane(p_hat, d_hat)) via
/// Road::MapToLane, and the lane becomes the neighbour; otherwise (p', d') = (p_hat, d_hat).
/// Half width, not the paper's literal w: the paper compares d_hat with w(p_hat), but d is
/// measured from the centreline, so the shared boundary lies at w/2 -- switching there keeps the
/// re-projected d' inside the new lane (|d'| <= w'/2) and makes the global position continuous
/// (issue 2). Turning back right after a switch at the boundary switches back within a step.
/// If no change target exists, d may grow past w/2 (the reward's bound test handles that).
/// Uses the exact spline evaluations of models/lane.h.
EgoState StepEgo(const Road& road, const EgoState& state, const EgoControl& control, double dt);

/// As StepEgo, with the lane's *Fast table lookups for curvature and width (the planner's hot
/// loop). The rare re-projection at a lane change still uses Road::MapToLane.
EgoState StepEgoFast(const Road& road, const EgoState& state, const EgoControl& control, double dt);

/// A global pose in the road's local frame.
struct VehiclePose {
  Vec2 position = Vec2::Zero();  ///< [m]
  double heading = 0.0;          ///< yaw, CCW from the x axis [rad]
};

/// The ego's global pose: position lambda_lane(p, d), heading = lane heading at p + dtheta.
VehiclePose EgoGlobalPose(const Road& road, const EgoState& state, double dtheta);
/// As EgoGlobalPose with table lookups (ToGlobalFast, HeadingFast).
VehiclePose EgoGlobalPoseFast(const Road& road, const EgoState& state, double dtheta);

/// A non-ego vehicle's global pose: on its lane's centreline, along the lane heading.
VehiclePose NonEgoGlobalPose(const Road& road, const NonEgoState& state);
/// As NonEgoGlobalPose with table lookups.
VehiclePose NonEgoGlobalPoseFast(const Road& road, const NonEgoState& state);

}  // namespace merge
