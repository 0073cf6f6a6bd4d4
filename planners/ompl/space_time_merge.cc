#include "planners/ompl/space_time_merge.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace merge {
namespace {

// Two lanes share a boundary where the target lane's edge lies within this of the merge lane's
// edge [m] (a gore area or a gap between them is not drivable).
constexpr double kBoundaryTolerance = 0.5;

Side Opposite(Side side) { return side == Side::kLeft ? Side::kRight : Side::kLeft; }

double Angle(const Vec2& v) { return std::atan2(v.y(), v.x()); }

Vec2 LeftNormal(const Vec2& heading) { return Vec2(-heading.y(), heading.x()); }

// A heading offset to a lane of heading `from` [rad] as one to a lane of heading `to` (the same
// global heading), wrapped to (-pi, pi].
double Reframe(double dtheta, double from, double to) {
  return std::remainder(from + dtheta - to, 2.0 * M_PI);
}

// Position on `lane` at (p, d) with p possibly before its start or past its end: the straight
// extension along the end's heading.
Vec2 ExtendedPosition(const Lane& lane, double p, double d) {
  if (p < 0.0) return lane.ToGlobalFast(0.0, d) + lane.HeadingFast(0.0) * p;
  if (p > lane.length()) {
    return lane.ToGlobalFast(lane.length(), d) +
           lane.HeadingFast(lane.length()) * (p - lane.length());
  }
  return lane.ToGlobalFast(p, d);
}

// One measured vehicle in its lane's frame.
struct Track {
  int lane = 0;
  double p = 0.0;         // [m], may lie beyond the lane's ends
  double d = 0.0;         // [m]
  double v = 0.0;         // speed along the lane [m/s], >= 0
  double v_lat = 0.0;     // lateral speed [m/s]
  double dheading = 0.0;  // heading minus lane heading [rad]
  double length = 0.0;
  double width = 0.0;
};

Track ToTrack(const Road& road, const VehicleMeasurement& m) {
  Track track;
  const LanePoint point = road.ProjectToNearestLane(m.position, &track.lane);
  const Lane& lane = road.lane(track.lane);
  const Vec2 heading = lane.HeadingFast(point.p);
  const Vec2 offset = m.position - lane.PositionFast(point.p);
  track.p = point.p + offset.dot(heading);  // beyond the lane's ends: along the extension
  track.d = offset.dot(LeftNormal(heading));
  track.v = std::max(0.0, m.velocity.dot(heading));
  track.v_lat = m.velocity.dot(LeftNormal(heading));
  track.dheading = std::remainder(Angle(m.heading) - Angle(heading), 2.0 * M_PI);
  track.length = m.length;
  track.width = m.width;
  return track;
}

}  // namespace

// ---- MergeCorridor ------------------------------------------------------------------------------

MergeCorridor::MergeCorridor(const Road& road, int target_lane, int merge_lane, Side ramp_side,
                             double ego_width, double usable_width_margin)
    : target_(&road.lane(target_lane)),
      target_lane_(target_lane),
      merge_lane_(merge_lane),
      ramp_side_(ramp_side),
      sign_(ramp_side == Side::kLeft ? 1.0 : -1.0) {
  const Lane& target = *target_;
  const int n = static_cast<int>(std::floor(target.length() / Lane::kTableStep)) + 2;
  slices_.resize(n);
  if (merge_lane < 0) return;
  if (merge_lane == target_lane || merge_lane >= road.num_lanes()) {
    throw std::invalid_argument("MergeCorridor: the merge lane must be another lane of the road");
  }
  const Lane& merge = road.lane(merge_lane);
  const Side toward_target = Opposite(ramp_side);
  for (int i = 0; i < n; ++i) {
    const double p = std::min(i * Lane::kTableStep, target.length());
    const double half_target = 0.5 * target.Width(p);
    // The target lane's edge on the ramp side, in the merge lane's frame.
    const LanePoint point = merge.Project(target.ToGlobal(p, sign_ * half_target));
    if (!(point.p > 0.0 && point.p < merge.length())) continue;
    const double w_merge = merge.Width(point.p);
    const double towards = -sign_ * point.d;  // offset towards the target lane in the merge frame
    if (std::abs(towards - 0.5 * w_merge) > kBoundaryTolerance) continue;
    if (road.NeighborAt(merge_lane, toward_target, point.p) != target_lane) continue;
    Slice& slice = slices_[i];
    slice.ramp = true;
    slice.usable = w_merge >= ego_width + usable_width_margin;
    slice.change_allowed = road.ChangeTargetAt(merge_lane, toward_target, point.p) == target_lane;
    slice.outer = half_target + towards + 0.5 * w_merge;
  }
}

const MergeCorridor::Slice& MergeCorridor::SliceAt(double p) const {
  const long index = std::lround(p / Lane::kTableStep);
  return slices_[std::clamp<long>(index, 0, static_cast<long>(slices_.size()) - 1)];
}

bool MergeCorridor::Inside(double p, double d, double dtheta, double length, double width) const {
  const double c = std::abs(std::cos(dtheta));
  const double s = std::abs(std::sin(dtheta));
  const double lat_half = 0.5 * (width * c + length * s);
  const double lon_half = 0.5 * (length * c + width * s);
  const double e = sign_ * d;  // towards the ramp
  const double half = 0.5 * target_->WidthFast(p);
  if (e - lat_half < -half) return false;  // past the target lane's far edge
  if (e + lat_half <= half) return true;   // within the target lane
  for (const double q : {p - lon_half, p, p + lon_half}) {
    const Slice& slice = SliceAt(q);
    if (!slice.ramp || !slice.usable || e + lat_half > slice.outer) return false;
  }
  if (e - lat_half < half && !SliceAt(p).change_allowed) return false;  // straddles a solid line
  return true;
}

std::optional<double> MergeCorridor::RampEnd(double from_p) const {
  long index = std::clamp<long>(std::lround(from_p / Lane::kTableStep), 0,
                                static_cast<long>(slices_.size()) - 1);
  if (!slices_[index].ramp || !slices_[index].usable) return std::nullopt;
  while (index + 1 < static_cast<long>(slices_.size()) && slices_[index + 1].ramp &&
         slices_[index + 1].usable) {
    ++index;
  }
  return std::min(index * Lane::kTableStep, target_->length());
}

double MergeCorridor::OuterEdge(double from_p, double to_p) const {
  double outer = 0.5 * target_->WidthFast(from_p);
  for (double p = from_p; p <= to_p; p += Lane::kTableStep) {
    const Slice& slice = SliceAt(p);
    outer = std::max(outer, slice.ramp ? slice.outer : 0.5 * target_->WidthFast(p));
  }
  return sign_ * outer;
}

// ---- PredictedTraffic ---------------------------------------------------------------------------

PredictedTraffic::PredictedTraffic(const Road& road, const std::vector<VehicleMeasurement>& others,
                                   const SpaceTimeMergeParams& params, double step, int num_steps,
                                   const OrientedBox* ego_now,
                                   const std::vector<double>& headway_scale)
    : step_(step) {
  if (!(step > 0.0) || num_steps < 0) {
    throw std::invalid_argument("PredictedTraffic: step must be > 0 and num_steps >= 0");
  }
  std::vector<Track> tracks;
  tracks.reserve(others.size());
  for (const VehicleMeasurement& m : others) tracks.push_back(ToTrack(road, m));

  // IDM: the order within each lane (by p) is fixed over the horizon (no overtaking within a
  // lane); vehicles do not react to the ego (the recorded traffic does not either).
  std::vector<int> leader(tracks.size(), -1);
  if (params.prediction == TrafficPrediction::kIdm) {
    std::vector<int> order(tracks.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return tracks[a].lane != tracks[b].lane ? tracks[a].lane < tracks[b].lane
                                              : tracks[a].p < tracks[b].p;
    });
    for (std::size_t i = 0; i + 1 < order.size(); ++i) {
      if (tracks[order[i]].lane == tracks[order[i + 1]].lane) leader[order[i]] = order[i + 1];
    }
  }
  IdmParams idm;  // a typical driver: 1.5 m/s^2, comfortable -2 m/s^2, 1.5 s headway, 2 m gap
  idm.a_max = 1.5;
  idm.a_min = -2.0;
  idm.tau = 1.5;
  idm.d_min = 2.0;
  idm.clip_desired_gap = true;
  std::vector<double> desired(tracks.size());
  // Desired speed: the current one (a free vehicle keeps its speed, a standing one stands).
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    desired[i] = std::max(tracks[i].v, kIdmMinDesiredVelocity);
  }

  // The box of track i at time t with speed v and headway factor h (0..1).
  const auto box_of = [&](std::size_t i, double t, double pk, double vk, double h) {
    const Track& track = tracks[i];
    const Lane& lane = road.lane(track.lane);
    const double lateral_time = std::min(t, params.lateral_prediction);
    const double dk = track.d + track.v_lat * lateral_time;
    const double heading = Angle(lane.HeadingFast(std::clamp(pk, 0.0, lane.length()))) +
                           (t < params.lateral_prediction ? track.dheading : 0.0);
    const double lon_margin =
        params.margin_lon + params.margin_lon_growth * t + h * params.time_headway * vk;
    return OrientedBox{ExtendedPosition(lane, pk, dk), heading, track.length + 2.0 * lon_margin,
                       track.width + 2.0 * params.margin_lat};
  };
  // Vehicles whose full headway the ego violates now get the ramp.
  std::vector<bool> ramp(tracks.size(), false);
  if (ego_now != nullptr) {
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      ramp[i] = BoxesOverlap(*ego_now, box_of(i, 0.0, tracks[i].p, tracks[i].v, 1.0));
    }
  }

  std::vector<double> p(tracks.size()), v(tracks.size()), accel(tracks.size(), 0.0);
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    p[i] = tracks[i].p;
    v[i] = tracks[i].v;
  }
  boxes_.resize(num_steps + 1);
  for (int k = 0; k <= num_steps; ++k) {
    const double t = k * step;
    std::vector<OrientedBox>& boxes = boxes_[k];
    boxes.reserve(tracks.size());
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      const bool idm_model = params.prediction == TrafficPrediction::kIdm;
      const double pk = idm_model ? p[i] : tracks[i].p + tracks[i].v * t;
      const double vk = idm_model ? v[i] : tracks[i].v;
      double h = ramp[i] ? std::min(1.0, t / params.headway_ramp) : 1.0;
      if (static_cast<std::size_t>(k) < headway_scale.size()) h *= headway_scale[k];
      boxes.push_back(box_of(i, t, pk, vk, h));
    }
    if (params.prediction != TrafficPrediction::kIdm) continue;
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      IdmParams own = idm;
      own.v_des = desired[i];
      const int j = leader[i];
      const double gap =
          j < 0 ? kIdmFreeRoadGap : p[j] - p[i] - 0.5 * (tracks[i].length + tracks[j].length);
      // Not past the desired speed within a step (IDM's free-road term would overshoot it at a
      // coarse step, e.g. make a standing vehicle creep).
      const double a_free = (desired[i] - v[i]) / step;
      accel[i] = std::clamp(IdmAcceleration(v[i], j < 0 ? 0.0 : v[j], gap, own), -9.0,
                            std::max(0.0, std::min(idm.a_max, a_free)));
    }
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      const NonEgoState next = StepNonEgo(NonEgoState{p[i], v[i], tracks[i].lane}, accel[i], step);
      p[i] = next.p;
      v[i] = next.v;
    }
  }
}

bool PredictedTraffic::Overlaps(const OrientedBox& ego, int k) const {
  for (const OrientedBox& box : boxes_.at(k)) {
    if (BoxesOverlap(ego, box)) return true;
  }
  return false;
}

// ---- SpaceTimeMergeProblem ----------------------------------------------------------------------

SpaceTimeMergeProblem::SpaceTimeMergeProblem(const Road& road, const MergeCorridor& corridor,
                                             const PredictedTraffic& traffic,
                                             const SpaceTimeMergeParams& params,
                                             const VehicleLimits& limits, double ego_length,
                                             double ego_width)
    : road_(&road),
      target_(&road.lane(corridor.target_lane())),
      corridor_(&corridor),
      traffic_(&traffic),
      params_(params),
      limits_(limits),
      ego_length_(ego_length),
      ego_width_(ego_width) {}

SpaceTimeState SpaceTimeMergeProblem::StartState(const Observation& observation) const {
  const EgoState& ego = observation.ego.state;
  const LanePoint point = ego.lane == corridor_->target_lane()
                              ? LanePoint{ego.p, ego.d}
                              : road_->MapToLane(ego.lane, ego.p, ego.d, corridor_->target_lane());
  SpaceTimeState state;
  state.p = point.p;
  state.d = point.d;
  state.v = ego.v;
  state.t = 0.0;
  state.a = observation.ego.a;
  state.dtheta =
      std::remainder(observation.ego.heading - target_->HeadingAngle(point.p), 2.0 * M_PI);
  return state;
}

SpaceTimeState SpaceTimeMergeProblem::Propagate(const SpaceTimeState& state,
                                                const EgoControl& control, double duration) const {
  const int n =
      std::max(1, static_cast<int>(std::ceil(duration / params_.integration_step - 1e-9)));
  const double h = duration / n;
  const double c = std::cos(control.dtheta);
  const double s = std::sin(control.dtheta);
  SpaceTimeState next = state;
  for (int i = 0; i < n; ++i) {
    const double scale = std::max(kMinFrenetScale, 1.0 - next.d * target_->CurvatureFast(next.p));
    next.p += next.v * c / scale * h;
    next.d += next.v * s * h;
    next.v = std::max(0.0, next.v + control.a * h);
  }
  next.t = state.t + duration;
  next.a = control.a;
  next.dtheta = control.dtheta;
  return next;
}

std::optional<SpaceTimeState> SpaceTimeMergeProblem::Advance(const SpaceTimeState& state,
                                                             const EgoControl& control,
                                                             double duration) const {
  const int steps = static_cast<int>(std::lround(duration / traffic_->step()));
  SpaceTimeState s = state;
  for (int j = 0; j < steps; ++j) {
    s = Propagate(s, control, traffic_->step());
    if (!IsValid(s)) return std::nullopt;
  }
  return s;
}

int SpaceTimeMergeProblem::StepIndex(double t) const {
  return static_cast<int>(std::lround(t / traffic_->step()));
}

bool SpaceTimeMergeProblem::Collides(const SpaceTimeState& state, int k) const {
  if (k > traffic_->num_steps()) return true;  // beyond the prediction: unknown, not safe
  return traffic_->Overlaps(EgoBox(state), k);
}

bool SpaceTimeMergeProblem::IsValid(const SpaceTimeState& state) const {
  if (!(state.t <= params_.horizon_s + 1e-6)) return false;  // also rejects NaN and inf
  const int k = StepIndex(state.t);
  if (k <= 0) return true;
  if (!corridor_->Inside(state.p, state.d, state.dtheta, ego_length_, ego_width_)) return false;
  return !Collides(state, k);
}

bool SpaceTimeMergeProblem::InGoal(const SpaceTimeState& state, double* distance) const {
  const double lateral = std::max(0.0, std::abs(state.d) - params_.goal_lateral_tolerance);
  const double heading = std::max(0.0, std::abs(state.dtheta) - params_.goal_dtheta_tolerance);
  const double early = std::max(0.0, params_.min_plan_duration - state.t);
  double gap = lateral / std::max(params_.goal_lateral_tolerance, 1e-3) +
               heading / std::max(params_.goal_dtheta_tolerance, 1e-4) +
               early / std::max(params_.min_plan_duration, 1.0);
  if (gap > 0.0) {
    if (distance != nullptr) *distance = 1.0 + gap;
    return false;
  }
  // Terminal check: hold the speed along the lane; no collision, still on the road.
  const int steps = static_cast<int>(std::ceil(params_.terminal_check / traffic_->step() - 1e-9));
  SpaceTimeState s = state;
  for (int j = 1; j <= steps; ++j) {
    s = Propagate(s, EgoControl{0.0, 0.0}, traffic_->step());
    if (!corridor_->Inside(s.p, s.d, s.dtheta, ego_length_, ego_width_) ||
        Collides(s, StepIndex(s.t))) {
      if (distance != nullptr) *distance = 1.0 - static_cast<double>(j - 1) / steps;
      return false;
    }
  }
  if (distance != nullptr) *distance = 0.0;
  return true;
}

double SpaceTimeMergeProblem::ClearTime(const SpaceTimeState& state, double a,
                                        double duration) const {
  const int steps = static_cast<int>(std::ceil(duration / traffic_->step() - 1e-9));
  SpaceTimeState s = state;
  for (int j = 1; j <= steps; ++j) {
    s = Propagate(s, EgoControl{a, 0.0}, traffic_->step());
    if (!corridor_->Inside(s.p, s.d, s.dtheta, ego_length_, ego_width_) ||
        Collides(s, StepIndex(s.t))) {
      return (j - 1) * traffic_->step();
    }
  }
  return duration;
}

double SpaceTimeMergeProblem::MotionCost(const SpaceTimeState& from,
                                         const SpaceTimeState& to) const {
  const double T = to.t - from.t;
  if (!(T > 0.0)) return 0.0;
  const double mean_d = 0.5 * (std::abs(from.d) + std::abs(to.d));
  const double speed_error = 0.5 * (from.v + to.v) - params_.v_des;
  const double running = params_.w_lateral * mean_d + params_.w_speed * speed_error * speed_error +
                         params_.w_accel * to.a * to.a + params_.w_dtheta * to.dtheta * to.dtheta;
  const double da = to.a - from.a;
  const double dth = to.dtheta - from.dtheta;
  return T * running + (params_.w_jerk * da * da + params_.w_dtheta_rate * dth * dth) / T;
}

VehiclePose SpaceTimeMergeProblem::Pose(const SpaceTimeState& state) const {
  VehiclePose pose;
  pose.position = target_->ToGlobalFast(state.p, state.d);
  pose.heading = Angle(target_->HeadingFast(state.p)) + state.dtheta;
  return pose;
}

OrientedBox SpaceTimeMergeProblem::EgoBox(const SpaceTimeState& state) const {
  return BoxAt(Pose(state), ego_length_, ego_width_);
}

double SpaceTimeMergeProblem::ToEgoLaneDtheta(const Observation& observation,
                                              const SpaceTimeState& start, double dtheta) const {
  const EgoState& ego = observation.ego.state;
  if (ego.lane == corridor_->target_lane()) return dtheta;
  return Reframe(dtheta, target_->HeadingAngle(start.p), road_->lane(ego.lane).HeadingAngle(ego.p));
}

double SpaceTimeMergeProblem::ToTargetLaneDtheta(const EgoState& ego, double dtheta) const {
  if (ego.lane == corridor_->target_lane()) return dtheta;
  // The same point of the target lane as StartState maps the ego to.
  const double p = road_->MapToLane(ego.lane, ego.p, ego.d, corridor_->target_lane()).p;
  return Reframe(dtheta, road_->lane(ego.lane).HeadingAngle(ego.p), target_->HeadingAngle(p));
}

}  // namespace merge
