#pragma once
// The space-time merge problem the OMPL planner searches (issue 7), without any OMPL type: the
// ego's Frenet model in the target lane's frame, the road corridor (target lane plus the merge
// lane beside it), the predicted traffic, the goal region and the motion cost. Kept apart from
// OMPL so that it can be unit-tested on its own and reused by other sampling-based planners.
//
// Frames and units: p, d are the arc length along and the signed offset from the target lane's
// centreline (left positive) [m]; v the ego's speed [m/s]; t the time since the planning call [s];
// a [m/s^2] and dtheta [rad] the control held over the motion that reached a state, dtheta being
// the heading minus the *target lane's* heading at p. Global positions are in the road's local
// metric frame (models/lane.h).

#include <cstdint>
#include <optional>
#include <vector>

#include "models/collision.h"
#include "models/idm.h"
#include "models/road.h"
#include "models/vehicle_models.h"
#include "simulation/observation.h"

namespace merge {

/// A state of the space-time search. The last two members are the control that was held to reach
/// the state (the start state holds the control being executed now): they make the goal's
/// "heading offset near zero" and the smoothness cost functions of the state.
struct SpaceTimeState {
  double p = 0.0;       ///< along the target lane [m]
  double d = 0.0;       ///< offset from the target lane's centreline, left positive [m]
  double v = 0.0;       ///< speed [m/s], >= 0
  double t = 0.0;       ///< since the planning call [s]
  double a = 0.0;       ///< acceleration held over the last motion [m/s^2]
  double dtheta = 0.0;  ///< heading offset to the target lane held over the last motion [rad]
};

/// How the other vehicles are predicted over the planning horizon.
enum class TrafficPrediction {
  kConstantVelocity,  ///< constant speed along the vehicle's lane (paper: "constant velocity")
  kIdm,               ///< IDM car following within each lane (vehicles do not react to the ego)
};

/// Parameters of the problem (the planner's YAML exposes them, see ompl_sst_planner.h).
struct SpaceTimeMergeParams {
  double horizon_s = 10.0;              ///< longest plan [s], key horizon_s
  double min_plan_duration = 3.0;       ///< a plan reaches the goal no earlier than this [s]
  double check_step = 0.2;              ///< validity checks along a motion every this long [s]
  double integration_step = 0.04;       ///< Euler step of the ego model (the simulator's 25 Hz) [s]
  double v_des = 27.8;                  ///< desired speed of the cost [m/s]
  double v_max = 33.3;                  ///< speed bound of the search [m/s]
  double goal_lateral_tolerance = 0.5;  ///< goal: |d| <= this [m]
  double goal_dtheta_tolerance = 0.026;  ///< goal: |dtheta| <= this [rad] (1.5 deg)
  /// Goal: from the goal state, holding its speed with dtheta = 0 for this long collides with no
  /// predicted vehicle (so a plan never ends just before an unavoidable collision) [s].
  double terminal_check = 3.0;
  double margin_lon = 0.5;         ///< predicted boxes grow by this at each end [m] ...
  double margin_lon_growth = 0.3;  ///< ... plus this per second of prediction [m/s]
  double margin_lat = 0.2;         ///< predicted boxes grow by this at each side [m]
  /// ... and longitudinally by time_headway * (the vehicle's speed) at each end: a time gap to
  /// the leader and for the follower, not only no overlap [s]. For a vehicle whose headway box
  /// the ego already overlaps now, the headway grows linearly from 0 over headway_ramp seconds
  /// instead (so the ego can plan to restore the gap rather than find no valid motion).
  double time_headway = 0.8;
  double headway_ramp = 3.0;  ///< [s], > 0
  /// The heading offset may change by at most this from one control period to the next (the
  /// first: from the one held now), so the 1 s holds stay within the comfort bounds on jerk; the
  /// planner samples the change within these bounds [rad] (2 deg).
  double max_dtheta_change = 0.035;
  double usable_width_margin = 0.3;  ///< the merge lane is usable where w >= ego width + this [m]
  double lateral_prediction = 1.0;   ///< a measured lateral speed is extrapolated this long [s]
  TrafficPrediction prediction = TrafficPrediction::kConstantVelocity;
  // Motion cost weights (see MotionCost).
  double w_lateral = 1.0;        ///< per m of |d| per s
  double w_speed = 0.05;         ///< per (m/s)^2 of (v - v_des)^2 per s
  double w_accel = 0.1;          ///< per (m/s^2)^2 of a^2 per s
  double w_jerk = 0.2;           ///< per (m/s^2)^2 of the change of a between motions, per 1/s
  double w_dtheta = 10.0;        ///< per rad^2 of dtheta^2 per s
  double w_dtheta_rate = 100.0;  ///< per rad^2 of the change of dtheta between motions, per 1/s
};

/// The road as the search sees it, in the target lane's frame: the target lane, and beside it the
/// merge lane where it runs alongside. Built once per (target, merge) lane pair from a table at
/// Lane::kTableStep along the target lane.
class MergeCorridor {
 public:
  /// `merge_lane` < 0: the target lane alone. `ramp_side`: the side of the target lane on which
  /// the merge lane lies. ego_width [m] and usable_width_margin [m] decide where the merge lane is
  /// wide enough to drive.
  MergeCorridor(const Road& road, int target_lane, int merge_lane, Side ramp_side, double ego_width,
                double usable_width_margin);

  int target_lane() const { return target_lane_; }
  int merge_lane() const { return merge_lane_; }
  Side ramp_side() const { return ramp_side_; }

  /// True if the ego's rectangle (full length/width [m]) at (p, d, dtheta) lies on the road: inside
  /// the target lane, or reaching into the merge lane only where it runs alongside, is usable
  /// under the whole rectangle, and (if the rectangle straddles the boundary) a change is allowed
  /// at p; never past the merge lane's outer edge or the target lane's far edge.
  bool Inside(double p, double d, double dtheta, double length, double width) const;

  /// The last p (target frame) at which the merge lane is usable and runs alongside, scanning
  /// forwards from `from_p`; nullopt if it is not alongside at from_p.
  std::optional<double> RampEnd(double from_p) const;

  /// Lowest (ramp on the right) or highest (ramp on the left) d of the merge lane's outer edge
  /// over [from_p, to_p]; the target lane's own edge if the merge lane is not alongside there.
  double OuterEdge(double from_p, double to_p) const;

 private:
  struct Slice {
    bool ramp = false;            // the merge lane runs alongside here
    bool usable = false;          // ... and is wide enough
    bool change_allowed = false;  // a change between the two lanes is allowed here
    double outer = 0.0;           // lateral offset of its outer edge towards the ramp [m], > 0
  };
  const Slice& SliceAt(double p) const;

  const Lane* target_ = nullptr;
  int target_lane_ = -1;
  int merge_lane_ = -1;
  Side ramp_side_ = Side::kRight;
  double sign_ = -1.0;  // +1 if the ramp is on the left: e = sign_ * d points into the ramp
  std::vector<Slice> slices_;
};

/// The other vehicles' predicted rectangles at t = k * step, k = 0..num_steps, inflated by the
/// margins and the headway of SpaceTimeMergeParams.
class PredictedTraffic {
 public:
  /// `ego_now`: the ego's rectangle at t = 0, to find the vehicles whose headway it already
  /// violates (see SpaceTimeMergeParams::time_headway); null: none does. `headway_scale`
  /// (optional, one value per step k = 0..num_steps) multiplies time_headway at step k (forced
  /// merging: shorter headways where the ego will be near the lane's end); empty: 1.
  PredictedTraffic(const Road& road, const std::vector<VehicleMeasurement>& others,
                   const SpaceTimeMergeParams& params, double step, int num_steps,
                   const OrientedBox* ego_now = nullptr,
                   const std::vector<double>& headway_scale = {});

  double step() const { return step_; }
  int num_steps() const { return static_cast<int>(boxes_.size()) - 1; }
  /// The inflated rectangles at step k (0 <= k <= num_steps()).
  const std::vector<OrientedBox>& BoxesAt(int k) const { return boxes_.at(k); }
  /// True if `ego` overlaps a predicted rectangle at step k.
  bool Overlaps(const OrientedBox& ego, int k) const;

 private:
  double step_ = 0.1;
  std::vector<std::vector<OrientedBox>> boxes_;
};

/// One planning problem: start state, dynamics, validity, goal and cost.
class SpaceTimeMergeProblem {
 public:
  /// `corridor` and `traffic` must outlive the problem; traffic must cover
  /// horizon + terminal_check (+ the longest motion) at steps of `check_step`.
  SpaceTimeMergeProblem(const Road& road, const MergeCorridor& corridor,
                        const PredictedTraffic& traffic, const SpaceTimeMergeParams& params,
                        const VehicleLimits& limits, double ego_length, double ego_width);

  const SpaceTimeMergeParams& params() const { return params_; }
  const VehicleLimits& limits() const { return limits_; }
  const MergeCorridor& corridor() const { return *corridor_; }
  double step() const { return traffic_->step(); }

  /// The ego of `observation` in the target lane's frame at t = 0 (MapToLane from its lane; the
  /// heading offset from its global heading), holding its current control.
  SpaceTimeState StartState(const Observation& observation) const;

  /// Holds `control` (a, dtheta in the target lane's frame) for `duration` [s]: the simulator's
  /// ego model (models/vehicle_models.h StepEgo: p += v cos(dtheta) / (1 - d kappa) h,
  /// d += v sin(dtheta) h, v = max(0, v + a h)) in the target lane's frame, integrated with Euler
  /// steps of at most integration_step; t advances by duration and (a, dtheta) are stored.
  SpaceTimeState Propagate(const SpaceTimeState& state, const EgoControl& control,
                           double duration) const;

  /// Propagate in steps of step() (the traffic's grid), checking IsValid after each; nullopt at
  /// the first invalid state. `duration` is rounded to a multiple of step().
  std::optional<SpaceTimeState> Advance(const SpaceTimeState& state, const EgoControl& control,
                                        double duration) const;

  /// Valid: t within the horizon and on the traffic's step grid, the rectangle on the road
  /// (MergeCorridor::Inside) and overlapping no predicted rectangle at t. The state at t = 0 is
  /// valid by definition (the present cannot be planned away).
  bool IsValid(const SpaceTimeState& state) const;

  /// Goal region: t >= min_plan_duration, |d| <= goal_lateral_tolerance,
  /// |dtheta| <= goal_dtheta_tolerance and the terminal check passes. `distance` (if non-null)
  /// gets a non-negative measure of how far the state is from the goal (0 inside).
  bool InGoal(const SpaceTimeState& state, double* distance = nullptr) const;

  /// How long [s], up to `duration`, the ego stays on the road and clear of the predicted vehicles
  /// after `state` when it holds acceleration `a` (a stop if a < 0) with the heading along the
  /// target lane, checked as the goal's terminal check (InGoal). A plan that misses the goal is
  /// only as safe as what can follow its end: the fallback ranks plans by their valid time plus
  /// this.
  double ClearTime(const SpaceTimeState& state, double a, double duration) const;

  /// Cost of the motion from `from` to `to` (one constant control, the one stored in `to`):
  ///   T [w_lateral mean|d| + w_speed (mean v - v_des)^2 + w_accel a^2 + w_dtheta dtheta^2]
  ///   + [w_jerk (a - a_from)^2 + w_dtheta_rate (dtheta - dtheta_from)^2] / T,  T = to.t - from.t,
  /// i.e. time spent away from the target lane's centre (fast merges), speed tracking and
  /// smoothness; >= 0 and additive, as SST requires.
  double MotionCost(const SpaceTimeState& from, const SpaceTimeState& to) const;

  /// The ego's rectangle at `state`.
  OrientedBox EgoBox(const SpaceTimeState& state) const;
  /// The global pose of `state`.
  VehiclePose Pose(const SpaceTimeState& state) const;
  /// The heading offset to the ego's own lane (what the simulator holds) that gives the same
  /// global heading as `dtheta` relative to the target lane, for the ego of `observation`.
  double ToEgoLaneDtheta(const Observation& observation, const SpaceTimeState& start,
                         double dtheta) const;
  /// The inverse for an ego at `ego` (in its lane's frame, anywhere along a plan): the heading
  /// offset to the target lane that gives the same global heading as `dtheta` relative to the
  /// ego's lane. The rule seeds' controls are held in the ego's current lane, a plan's in the
  /// target lane; at the start ToEgoLaneDtheta(ToTargetLaneDtheta(x)) == x, so a seed's first
  /// control is executed as the policy chose it.
  double ToTargetLaneDtheta(const EgoState& ego, double dtheta) const;

 private:
  int StepIndex(double t) const;
  bool Collides(const SpaceTimeState& state, int k) const;

  const Road* road_ = nullptr;
  const Lane* target_ = nullptr;
  const MergeCorridor* corridor_ = nullptr;
  const PredictedTraffic* traffic_ = nullptr;
  SpaceTimeMergeParams params_;
  VehicleLimits limits_;
  double ego_length_ = 4.5;
  double ego_width_ = 2.0;
};

}  // namespace merge
