#include "models/vehicle_models.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace merge {
namespace {

// Exact and table-lookup evaluation of the lane quantities the ego model needs.
struct ExactLookup {
  static double Curvature(const Lane& lane, double p) { return lane.Curvature(p); }
  static double Width(const Lane& lane, double p) { return lane.Width(p); }
};
struct FastLookup {
  static double Curvature(const Lane& lane, double p) { return lane.CurvatureFast(p); }
  static double Width(const Lane& lane, double p) { return lane.WidthFast(p); }
};

template <typename Lookup>
EgoState StepEgoImpl(const Road& road, const EgoState& state, const EgoControl& control,
                     double dt) {
  const Lane& lane = road.lane(state.lane);
  const double kappa = Lookup::Curvature(lane, state.p);
  const double frenet_scale = std::max(1.0 - state.d * kappa, kMinFrenetScale);
  const double p_hat = state.p + state.v * std::cos(control.dtheta) / frenet_scale * dt;
  const double d_hat = state.d + state.v * std::sin(control.dtheta) * dt;

  EgoState next;
  next.p = p_hat;
  next.d = d_hat;
  next.v = std::max(0.0, state.v + control.a * dt);
  next.lane = state.lane;

  // Paper eq. (modelEgoFirst): lane change when |d_hat| exceeds the half width (see header).
  const double half_width = 0.5 * Lookup::Width(lane, p_hat);
  std::optional<int> target;
  if (d_hat > half_width) {
    target = road.ChangeTargetAt(state.lane, Side::kLeft, p_hat);
  } else if (-d_hat > half_width) {
    target = road.ChangeTargetAt(state.lane, Side::kRight, p_hat);
  }
  if (target.has_value()) {
    const LanePoint mapped = road.MapToLane(state.lane, p_hat, d_hat, *target);
    next.p = mapped.p;
    next.d = mapped.d;
    next.lane = *target;
  }
  return next;
}

double HeadingAngleFast(const Lane& lane, double p) {
  const Vec2 heading = lane.HeadingFast(p);
  return std::atan2(heading.y(), heading.x());
}

}  // namespace

EgoState StepEgo(const Road& road, const EgoState& state, const EgoControl& control, double dt) {
  return StepEgoImpl<ExactLookup>(road, state, control, dt);
}

EgoState StepEgoFast(const Road& road, const EgoState& state, const EgoControl& control,
                     double dt) {
  return StepEgoImpl<FastLookup>(road, state, control, dt);
}

VehiclePose EgoGlobalPose(const Road& road, const EgoState& state, double dtheta) {
  const Lane& lane = road.lane(state.lane);
  return VehiclePose{lane.ToGlobal(state.p, state.d), lane.HeadingAngle(state.p) + dtheta};
}

VehiclePose EgoGlobalPoseFast(const Road& road, const EgoState& state, double dtheta) {
  const Lane& lane = road.lane(state.lane);
  return VehiclePose{lane.ToGlobalFast(state.p, state.d), HeadingAngleFast(lane, state.p) + dtheta};
}

VehiclePose NonEgoGlobalPose(const Road& road, const NonEgoState& state) {
  const Lane& lane = road.lane(state.lane);
  return VehiclePose{lane.Position(state.p), lane.HeadingAngle(state.p)};
}

VehiclePose NonEgoGlobalPoseFast(const Road& road, const NonEgoState& state) {
  const Lane& lane = road.lane(state.lane);
  return VehiclePose{lane.PositionFast(state.p), HeadingAngleFast(lane, state.p)};
}

}  // namespace merge
