// The road and the others as the MPC sees them: the corridor tables of the target lane (and the
// source lane mapped into its frame), the prediction of the measured vehicles along their lanes,
// their samples in the merge frame and the obstacle samples of the cost.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>
#include <vector>

#include "models/idm.h"
#include "models/vehicle_models.h"
#include "planners/mpc/mpc_plan_steps.h"
#include "planners/mpc/mpc_problem.h"

namespace merge::mpc {
namespace {

constexpr double kTableStep = 1.0;         // corridor tables [m]
constexpr double kRelevantLateral = 12.0;  // others further than this from the target lane's
                                           // centre (merge frame) are ignored [m]
constexpr double kSuperEllipseShape = 1.189207115002721;  // 2^(1/4), see mpc_problem.h

double WrapAngle(double angle) { return std::remainder(angle, 2.0 * std::numbers::pi); }

// ---------------------------------------------------------------- the corridor

// Width of the neighbour of `lane` on `side` at p (0 if none).
double NeighbourWidth(const Road& road, int lane, Side side, double p) {
  const std::optional<int> neighbour = road.NeighborAt(lane, side, p);
  if (!neighbour) return 0.0;
  const LanePoint mapped = road.MapToLane(lane, p, 0.0, *neighbour);
  return road.lane(*neighbour).WidthFast(mapped.p);
}

}  // namespace

// The static part of the corridor (tables over the whole target lane) for a source lane
// (-1: the ego is in the target lane), with `side` as in mpc_problem.h.
Corridor BuildCorridorTables(const Road& road, int target_index, int source_index, double side) {
  const Lane& target = road.lane(target_index);
  const Side source_side = side > 0.0 ? Side::kRight : Side::kLeft;
  const Side far_side = side > 0.0 ? Side::kLeft : Side::kRight;
  const int n = static_cast<int>(std::ceil(target.length() / kTableStep)) + 1;
  Corridor c;
  for (LinearTable* table : {&c.kappa, &c.half_width, &c.right_bound, &c.left_bound,
                             &c.source_centre, &c.dpsi, &c.source_p}) {
    table->p0 = 0.0;
    table->step = kTableStep;
    table->values.assign(n, 0.0);
  }
  for (int i = 0; i < n; ++i) {
    const double p = std::min(i * kTableStep, target.length());
    const double hw = 0.5 * target.WidthFast(p);
    c.kappa.values[i] = side * target.CurvatureFast(p);
    c.half_width.values[i] = hw;
    // Road edges in the merge frame beside the target lane: the outer edge of its neighbour on
    // each side if there is one (the ego may use that lane), else its own boundary.
    c.right_bound.values[i] = -(hw + NeighbourWidth(road, target_index, source_side, p));
    c.left_bound.values[i] = hw + NeighbourWidth(road, target_index, far_side, p);
    c.source_centre.values[i] = -2.0 * hw;
    c.source_p.values[i] = 0.0;
  }
  if (source_index < 0) return c;

  // Source lane sampled along its own p, mapped into the merge frame, then resampled on the
  // target's grid (robust where the source diverges from the target, e.g. the ramp's start).
  c.has_source = true;
  const Lane& source = road.lane(source_index);
  c.source_length = source.length();
  // The road edge beyond the source: its outer boundary, or its outer neighbour's if it has one.
  const Side outer = source_side;
  const double outer_sign = outer == Side::kRight ? -1.0 : 1.0;  // in the source's frame
  struct Sample {
    double p_target, centre, edge, dpsi, p_source;
  };
  std::vector<Sample> samples;
  double hint_centre = target.Project(source.Position(0.0)).p;
  for (double ps = 0.0;; ps += kTableStep) {
    ps = std::min(ps, source.length());
    const double ws = source.WidthFast(ps);
    const double beyond = NeighbourWidth(road, source_index, outer, ps);
    const LanePoint centre = target.ProjectNear(source.PositionFast(ps), hint_centre, 30.0);
    hint_centre = centre.p;
    const LanePoint edge = target.ProjectNear(
        source.ToGlobalFast(ps, outer_sign * (0.5 * ws + beyond)), centre.p, 30.0);
    const Vec2 hs = source.HeadingFast(ps), ht = target.HeadingFast(centre.p);
    const double dpsi = WrapAngle(std::atan2(hs.y(), hs.x()) - std::atan2(ht.y(), ht.x()));
    if (centre.p > 0.0 && centre.p < target.length()) {
      samples.push_back(Sample{centre.p, side * centre.d, side * edge.d, side * dpsi, ps});
    }
    if (ps >= source.length()) break;
  }
  // Resample where the samples' p_target increase.
  std::size_t j = 0;
  const auto valid_range = [&](double p) {
    return !samples.empty() && p >= samples.front().p_target && p <= samples.back().p_target;
  };
  for (int i = 0; i < n; ++i) {
    const double p = i * kTableStep;
    if (!valid_range(p)) continue;
    while (j + 1 < samples.size() && samples[j + 1].p_target < p) ++j;
    const Sample& s0 = samples[j];
    const Sample& s1 = samples[std::min(j + 1, samples.size() - 1)];
    const double span = s1.p_target - s0.p_target;
    const double f = span > 1e-9 ? std::clamp((p - s0.p_target) / span, 0.0, 1.0) : 0.0;
    c.source_centre.values[i] = (1 - f) * s0.centre + f * s1.centre;
    c.right_bound.values[i] = std::min(c.right_bound.values[i], (1 - f) * s0.edge + f * s1.edge);
    c.dpsi.values[i] = (1 - f) * s0.dpsi + f * s1.dpsi;
    c.source_p.values[i] = (1 - f) * s0.p_source + f * s1.p_source;
  }
  // Beyond the source's ends its centre, heading offset and p continue with the end values.
  if (!samples.empty()) {
    for (int i = 0; i < n; ++i) {
      const double p = i * kTableStep;
      if (p < samples.front().p_target) {
        c.source_centre.values[i] = samples.front().centre;
        c.dpsi.values[i] = samples.front().dpsi;
        c.source_p.values[i] = samples.front().p_source;
      } else if (p > samples.back().p_target) {
        c.source_centre.values[i] = samples.back().centre;
        c.dpsi.values[i] = 0.0;
        c.source_p.values[i] = samples.back().p_source;
      }
    }
  }
  return c;
}

// ---------------------------------------------------------------- prediction of the others

namespace {

// The paper's Table 1 IDM for predicting the others (desired speed raised to their current
// speed, so a fast vehicle is not predicted to brake on a free road; desired gap clipped).
IdmParams PredictionIdm(double v_des, double v) {
  IdmParams idm;  // a_max 1, a_min -1, tau 1.5, delta 4, d_min 1
  idm.v_des = std::max(v_des, v);
  idm.clip_desired_gap = true;
  return idm;
}

std::vector<PredictedVehicle> PredictOthers(const Road& road, const Observation& observation,
                                            const MpcParams& params, double horizon) {
  const Lane& target = road.lane(observation.target_lane);
  std::vector<PredictedVehicle> vehicles;
  for (const VehicleMeasurement& m : observation.others) {
    PredictedVehicle vehicle;
    vehicle.track_id = m.track_id;
    const LanePoint on_lane = road.ProjectToNearestLane(m.position, &vehicle.lane);
    vehicle.d_lane = on_lane.d;
    vehicle.length = m.length;
    vehicle.width = m.width;
    const LanePoint in_target = target.Project(m.position);
    vehicle.in_target = in_target.p > 0.0 && in_target.p < target.length() &&
                        std::abs(in_target.d) - 0.5 * m.width <
                            0.5 * target.WidthFast(in_target.p) - params.lane_overlap;
    const double v = std::max(0.0, m.velocity.dot(road.lane(vehicle.lane).HeadingFast(on_lane.p)));
    vehicle.p.push_back(on_lane.p);
    vehicle.v.push_back(v);
    vehicles.push_back(std::move(vehicle));
  }
  const int samples = static_cast<int>(std::ceil(horizon / kPredictionStep - 1e-9)) + 1;
  for (int k = 1; k < samples; ++k) {
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      PredictedVehicle& vehicle = vehicles[i];
      const double p = vehicle.p.back(), v = vehicle.v.back();
      double a = 0.0;
      if (params.prediction == MpcPrediction::kIdm) {
        // Leader: the nearest vehicle ahead on the same lane (at the previous sample).
        double gap = kIdmFreeRoadGap, v_lead = 0.0, best = kInf;
        for (std::size_t j = 0; j < vehicles.size(); ++j) {
          if (j == i || vehicles[j].lane != vehicle.lane) continue;
          const double ahead = vehicles[j].p[k - 1] - p;
          if (ahead > 0.0 && ahead < best) {
            best = ahead;
            gap = ahead - 0.5 * (vehicle.length + vehicles[j].length);
            v_lead = vehicles[j].v[k - 1];
          }
        }
        a = IdmAcceleration(v, v_lead, gap, PredictionIdm(params.v_des, v));
      }
      const NonEgoState next = StepNonEgo(NonEgoState{p, v, vehicle.lane}, a, kPredictionStep);
      vehicle.p.push_back(next.p);
      vehicle.v.push_back(next.v);
    }
  }
  return vehicles;
}

}  // namespace

OthersInFrame PredictOthersInFrame(const CallSetup& call, const MpcParams& params,
                                   const MpcProblem& problem) {
  const Road& road = call.road;
  const int target_index = call.target_index;
  const Lane& target = call.target;
  const double side = call.side;
  const double horizon = problem.steps.back().t_end;
  const int num_steps = static_cast<int>(problem.steps.size());
  std::vector<PredictedVehicle> vehicles = PredictOthers(road, call.observation, params, horizon);
  std::vector<std::vector<FramePoint>> frame(vehicles.size(),
                                             std::vector<FramePoint>(num_steps + 1));
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const PredictedVehicle& vehicle = vehicles[i];
    const Lane& lane = road.lane(vehicle.lane);
    double hint = -1.0;
    for (int k = 0; k <= num_steps; ++k) {  // k = 0: now; k >= 1: end of step k - 1
      const double t = k == 0 ? 0.0 : problem.steps[k - 1].t_end;
      const double p = vehicle.PAt(t);
      FramePoint& point = frame[i][k];
      point.v = vehicle.VAt(t);
      LanePoint mapped;
      if (vehicle.lane == target_index) {
        mapped = LanePoint{std::clamp(p, 0.0, target.length()), vehicle.d_lane};
      } else {
        const Vec2 xy = lane.ToGlobalFast(p, vehicle.d_lane);
        mapped = hint < 0.0 ? target.Project(xy) : target.ProjectNear(xy, hint, 30.0);
        hint = mapped.p;
      }
      point.valid =
          mapped.p > 0.0 && mapped.p < target.length() && std::abs(mapped.d) < kRelevantLateral;
      point.p = mapped.p;
      point.d = side * mapped.d;
    }
  }
  return OthersInFrame{std::move(vehicles), std::move(frame)};
}

void AddObstacleSamples(const CallSetup& call, const MpcParams& params, const ReachableSet& reach,
                        const OthersInFrame& others, MpcProblem* problem_out) {
  MpcProblem& problem = *problem_out;
  const EgoObservation& ego = call.ego;
  const double a_max = call.a_max;
  const int num_steps = static_cast<int>(problem.steps.size());
  const std::vector<PredictedVehicle>& vehicles = others.vehicles;
  const std::vector<std::vector<FramePoint>>& frame = others.frame;
  const double shape = kSuperEllipseShape;
  for (int k = 0; k < num_steps; ++k) {
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      const FramePoint& point = frame[i][k + 1];
      if (!point.valid) continue;
      const double v_max = problem.v0 + std::max(a_max, 0.0) * problem.steps[k].t_end;
      const double semi_lon = (0.5 * (ego.length + vehicles[i].length)) * shape +
                              params.collision_lon_margin +
                              params.collision_time_gap * std::max(point.v, v_max) + 1.0;
      const double semi_lat =
          (0.5 * (ego.width + vehicles[i].width)) * shape + params.collision_lat_margin + 0.5;
      if (point.p < reach.lo[k] - semi_lon || point.p > reach.hi[k] + semi_lon ||
          point.d < reach.dlo[k] - semi_lat || point.d > reach.dhi[k] + semi_lat) {
        continue;
      }
      problem.obstacles.push_back(mpc::ObstacleSample{k, static_cast<int>(i), point.p, point.d,
                                                      point.v, vehicles[i].length,
                                                      vehicles[i].width});
    }
  }
}

}  // namespace merge::mpc
