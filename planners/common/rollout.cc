#include "planners/common/rollout.h"

#include <algorithm>
#include <cmath>

#include "models/collision.h"
#include "models/vehicle_models.h"

namespace merge {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Vehicles further than this (centre to centre) cannot overlap the ego [m].
constexpr double kNearDistance = 15.0;
// A lane counts for the ego's TTC while its rectangle reaches this far into it [m].
constexpr double kTtcOverlap = 0.3;

// Time to collision with a vehicle ahead closing in (gap / closing speed), or infinity.
double Ttc(double gap, double closing) {
  if (closing <= 1e-6) return kInf;
  return std::max(gap, 0.0) / closing;
}
}  // namespace

RolloutResult RolloutMerge(const MergeScene& scene, const MergePolicyParams& params,
                           const MergeProposal& proposal, MergePolicyState state,
                           const PolicyEgo& start, const VehicleLimits& limits,
                           const RolloutParams& rollout) {
  RolloutResult result;
  const Road& road = scene.road();
  const int steps = std::max(1, static_cast<int>(std::lround(rollout.horizon / rollout.step)));
  const int per_decision =
      std::max(1, static_cast<int>(std::lround(rollout.decision_period / rollout.step)));
  const double decision_period = per_decision * rollout.step;
  PolicyEgo ego = start;
  result.states.reserve(steps + 1);
  result.controls.reserve(steps);
  result.trajectory.reserve(steps + 1);
  result.states.push_back(ego.state);
  {
    const VehiclePose pose = EgoGlobalPoseFast(road, ego.state, ego.dtheta);
    result.trajectory.push_back(
        PlannedPoint{0.0, pose.position.x(), pose.position.y(), ego.state.v});
  }
  const bool starts_merged = !scene.needs_change() || start.state.lane == scene.next_lane();
  result.merged = starts_merged;
  if (starts_merged) result.merge_time = 0.0;
  const auto next_p = [&](const EgoState& s) {
    if (s.lane == scene.next_lane()) return s.p;
    if (s.lane == scene.source_lane()) return scene.ToNext(s.p, s.d).p;
    return s.p;
  };
  const double p_start = next_p(start.state);
  EgoControl control{start.a, start.dtheta};
  // Vehicles that ran into the ego from behind: the constant-speed prediction drives them on
  // through it, and they are not judged again once their centre passes the ego's.
  std::vector<int> hit_from_behind;
  double previous_a = start.a;
  for (int k = 0; k < steps; ++k) {
    const double t = k * rollout.step;
    if (k % per_decision == 0) {
      control = DecideMerge(scene, params, proposal, ego, t, decision_period, limits, &state);
      control.a = std::clamp(control.a, limits.a_min, limits.a_max);
      control.dtheta = std::clamp(control.dtheta, -limits.dtheta_max, limits.dtheta_max);
    }
    const int lane_before = ego.state.lane;
    ego.state = StepEgoFast(road, ego.state, control, rollout.step);
    ego.a = control.a;
    ego.dtheta = control.dtheta;
    const double t_end = t + rollout.step;
    result.controls.push_back(control);
    result.states.push_back(ego.state);
    const VehiclePose pose = EgoGlobalPoseFast(road, ego.state, control.dtheta);
    result.trajectory.push_back(
        PlannedPoint{t_end, pose.position.x(), pose.position.y(), ego.state.v});
    result.max_abs_accel = std::max(result.max_abs_accel, std::abs(control.a));
    result.max_abs_jerk =
        std::max(result.max_abs_jerk, std::abs(control.a - previous_a) / rollout.step);
    previous_a = control.a;
    if (!result.merged && ego.state.lane == scene.next_lane() && lane_before != ego.state.lane) {
      result.merged = true;
      result.merge_time = t_end;
    }
    if (result.collision_at_fault || result.off_road || result.past_end) continue;

    // ---- Road and the lane's end.
    if (CheckRoadBounds(road, ego.state, control.dtheta, ego.length, ego.width) !=
        RoadBound::kInside) {
      result.off_road = true;
      result.failure_time = std::min(result.failure_time, t_end);
    }
    if (scene.needs_change() && ego.state.lane == scene.source_lane() && scene.source_ends() &&
        ego.state.p > scene.deadline()) {
      result.past_end = true;
      result.failure_time = std::min(result.failure_time, t_end);
    }
    // ---- Collisions. One from behind while keeping the lane is not the ego's doing (and the
    // constant-speed prediction does not let anyone brake): it is recorded, the check goes on.
    const OrientedBox ego_box = BoxAt(pose, ego.length, ego.width);
    const Vec2 forward(std::cos(pose.heading), std::sin(pose.heading));
    for (const PredictedObstacle& obstacle : scene.obstacles()) {
      const Lane& lane = road.lane(obstacle.lane);
      const double p = obstacle.p + obstacle.v * t_end;
      const Vec2 centre = lane.ToGlobalFast(p, obstacle.d);
      if ((centre - pose.position).squaredNorm() > kNearDistance * kNearDistance) continue;
      const Vec2 heading = lane.HeadingFast(p);
      const OrientedBox box{centre, std::atan2(heading.y(), heading.x()), obstacle.length,
                            obstacle.width};
      if (!BoxesOverlap(ego_box, box)) continue;
      if (std::find(hit_from_behind.begin(), hit_from_behind.end(), obstacle.track_id) !=
          hit_from_behind.end()) {
        continue;
      }
      if (!result.collision) {
        result.collision = true;
        result.collision_time = t_end;
      }
      const bool ahead = (centre - pose.position).dot(forward) > 0.0;
      if (ahead || state.Changing()) {
        result.collision_at_fault = true;
        result.failure_time = std::min(result.failure_time, t_end);
        break;
      }
      hit_from_behind.push_back(obstacle.track_id);
    }
    // ---- TTC in each lane the ego's rectangle reaches into.
    for (const int lane_index : {scene.source_lane(), scene.next_lane()}) {
      const Lane& lane = road.lane(lane_index);
      double p = ego.state.p, d = ego.state.d;
      if (lane_index != ego.state.lane) {
        // The other lane only while the ego's rectangle crosses its own lane's boundary (the
        // projection is the expensive part of a step).
        const double own_half = 0.5 * road.lane(ego.state.lane).WidthFast(ego.state.p);
        if (std::abs(ego.state.d) + 0.5 * ego.width < own_half + kTtcOverlap) continue;
        const LanePoint mapped = road.MapToLane(ego.state.lane, ego.state.p, ego.state.d,
                                                lane_index);
        p = mapped.p;
        d = mapped.d;
      }
      if (std::abs(d) - 0.5 * ego.width >= 0.5 * lane.WidthFast(p) - kTtcOverlap) continue;
      const LaneNeighbours around = NeighboursAt(scene.VehiclesOf(lane_index), p, t_end);
      if (around.leader != nullptr) {
        const double gap = BumperGap(p, ego.length, around.leader->PAt(t_end),
                                     around.leader->length);
        result.min_ttc_front =
            std::min(result.min_ttc_front, Ttc(gap, ego.state.v - around.leader->v));
      }
      if (around.follower != nullptr) {
        const double gap = BumperGap(around.follower->PAt(t_end), around.follower->length, p,
                                     ego.length);
        result.min_ttc_rear =
            std::min(result.min_ttc_rear, Ttc(gap, around.follower->v - ego.state.v));
      }
      if (scene.next_lane() == scene.source_lane()) break;
    }
  }
  result.progress = next_p(ego.state) - p_start;
  result.end_speed = ego.state.v;
  return result;
}

}  // namespace merge
