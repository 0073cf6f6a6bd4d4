#include "planners/mpc/mpc_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "models/collision.h"
#include "models/idm.h"
#include "models/vehicle_models.h"
#include "planners/common/gap_acceptance.h"
#include "planners/common/gaps.h"
#include "planners/common/merge_scene.h"
#include "planners/mpc/mpc_problem.h"
#include "planners/registry.h"

namespace merge {
namespace {

using mpc::Corridor;
using mpc::LinearTable;
using mpc::MpcProblem;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kUnbounded = 1e9;        // slot bound "none" [m]
constexpr double kTableStep = 1.0;        // corridor tables [m]
constexpr double kPredictionStep = 0.05;  // grid of the others' prediction [s]
constexpr double kCheckStep = 0.1;        // rollout check with the simulator's model [s]
constexpr double kMinMergeTime = 1.0;     // gap ranking looks at t >= this [s]
constexpr double kInitAccelTime = 3.0;    // initial guesses hold their acceleration this long [s]
constexpr double kRelevantLateral = 12.0; // others further than this from the target lane's
                                          // centre (merge frame) are ignored [m]
constexpr double kSuperEllipseShape = 1.189207115002721;  // 2^(1/4), see mpc_problem.h

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

double WrapAngle(double angle) {
  return std::remainder(angle, 2.0 * std::numbers::pi);
}

// ---------------------------------------------------------------- prediction of the others

struct PredictedVehicle {
  int track_id = -1;
  int lane = 0;          // lane it is predicted along
  double d_lane = 0.0;   // constant offset from that lane's centre [m]
  double length = 4.5;
  double width = 1.8;
  bool in_target = false;  // counts as a target-lane vehicle for the gaps
  std::vector<double> p, v;  // on its lane at t = i * kPredictionStep

  double PAt(double t) const { return Interpolate(p, t); }
  double VAt(double t) const { return Interpolate(v, t); }

 private:
  static double Interpolate(const std::vector<double>& values, double t) {
    const double x = std::max(0.0, t / kPredictionStep);
    const std::size_t i = static_cast<std::size_t>(x);
    if (i + 1 >= values.size()) return values.back();
    const double f = x - static_cast<double>(i);
    return (1.0 - f) * values[i] + f * values[i + 1];
  }
};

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

// ---------------------------------------------------------------- the corridor

// Width of the neighbour of `lane` on `side` at p (0 if none).
double NeighbourWidth(const Road& road, int lane, Side side, double p) {
  const std::optional<int> neighbour = road.NeighborAt(lane, side, p);
  if (!neighbour) return 0.0;
  const LanePoint mapped = road.MapToLane(lane, p, 0.0, *neighbour);
  return road.lane(*neighbour).WidthFast(mapped.p);
}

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

// ---------------------------------------------------------------- gaps

struct MpcGap {
  int leader = -1;    // index into the predicted vehicles, -1 for none
  int follower = -1;
  int index = 0;      // position counted from the rear of the sorted target-lane vehicles
  std::vector<double> lo, hi;  // per step [m]
  double rank = kInf;
};

// ---------------------------------------------------------------- the rollout check

struct CheckResult {
  bool collision_free = true;
  double first_conflict = kInf;  // [s]
  std::vector<PlannedPoint> trajectory;
};

CheckResult CheckSolution(const Road& road, const EgoObservation& ego,
                          const std::vector<PredictedVehicle>& vehicles,
                          const std::vector<double>& knot_durations,
                          const std::vector<double>& a, const std::vector<double>& dtheta) {
  CheckResult result;
  EgoState s = ego.state;
  double t = 0.0;
  const VehiclePose start = EgoGlobalPoseFast(road, s, ego.dtheta);
  result.trajectory.push_back(PlannedPoint{0.0, start.position.x(), start.position.y(), s.v});
  for (std::size_t j = 0; j < knot_durations.size(); ++j) {
    const EgoControl control{a[j], dtheta[j]};
    const int n = std::max(1, static_cast<int>(std::ceil(knot_durations[j] / kCheckStep - 1e-9)));
    const double dt = knot_durations[j] / n;
    for (int k = 0; k < n; ++k) {
      s = StepEgoFast(road, s, control, dt);
      t += dt;
      if (!result.collision_free) continue;
      const OrientedBox ego_box =
          BoxAt(EgoGlobalPoseFast(road, s, control.dtheta), ego.length, ego.width);
      bool conflict = CheckRoadBounds(road, s, control.dtheta, ego.length, ego.width) !=
                      RoadBound::kInside;
      for (const PredictedVehicle& vehicle : vehicles) {
        if (conflict) break;
        const Lane& lane = road.lane(vehicle.lane);
        const double p = vehicle.PAt(t);
        const Vec2 heading = lane.HeadingFast(p);
        const OrientedBox box{lane.ToGlobalFast(p, vehicle.d_lane),
                              std::atan2(heading.y(), heading.x()), vehicle.length,
                              vehicle.width};
        conflict = BoxesOverlap(ego_box, box);
      }
      if (conflict) {
        result.collision_free = false;
        result.first_conflict = t;
      }
    }
    const VehiclePose pose = EgoGlobalPoseFast(road, s, control.dtheta);
    result.trajectory.push_back(PlannedPoint{t, pose.position.x(), pose.position.y(), s.v});
  }
  return result;
}

// A family of merge manoeuvres as initial guesses: hold a0 for the first kInitAccelTime seconds
// (then 0) and from t_enter on steer towards the target lane's centre, the heading offset ramped
// at the rate limit up to dtheta_max and back to 0 when the predicted d reaches the centre
// (kinematics in the merge frame, straight lanes). In the target lane only t_enter = 0.
std::vector<std::pair<std::vector<double>, std::vector<double>>> InitialGuesses(
    const MpcProblem& problem, double a_min, double a_max, double dtheta_max) {
  static constexpr double kAccelerations[] = {-3.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0};
  static constexpr double kEnterTimes[] = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0};
  std::vector<std::pair<std::vector<double>, std::vector<double>>> guesses;
  const int n = problem.num_knots();
  const double rate = problem.dtheta_rate_max;
  for (double a0 : kAccelerations) {
    a0 = std::clamp(a0, a_min, a_max);
    for (double t_enter : kEnterTimes) {
      if (!problem.corridor.has_source && t_enter > 0.0) break;
      std::vector<double> a(n, 0.0), dtheta(n, 0.0);
      double t = 0.0, v = problem.v0, d = problem.d0;
      double th = 0.0;  // merge-frame heading offset towards the centre (>= 0)
      for (int j = 0; j < n; ++j) {
        const double tau = problem.knot_durations[j];
        a[j] = t < kInitAccelTime - 1e-9 ? a0 : 0.0;
        const double v_next = std::max(0.0, v + a[j] * tau);
        const double v_mean = 0.5 * (v + v_next);
        const double remaining = std::abs(d);
        if (t >= t_enter - 1e-9 && v_mean > 0.1) {
          const double step = rate * tau;
          // Lateral distance still covered while ramping down from th + step to 0.
          const double up = std::min(th + step, dtheta_max);
          const double stop = v_mean * up * up / (2.0 * rate);
          th = remaining > stop + v_mean * std::sin(up) * tau ? up : std::max(0.0, th - step);
          th = std::min(th, std::asin(std::min(1.0, remaining / (v_mean * tau))));
          const double direction = d < 0.0 ? 1.0 : -1.0;
          dtheta[j] = problem.side * direction * th;
          d += direction * v_mean * std::sin(th) * tau;
        }
        v = v_next;
        t += tau;
      }
      guesses.emplace_back(std::move(a), std::move(dtheta));
    }
  }
  return guesses;
}

}  // namespace

// ---------------------------------------------------------------- params

bool MpcParams::IsValid(std::string* error) const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!positive(horizon)) return Fail(error, "MpcParams: horizon_s must be > 0");
  if (!positive(knot)) return Fail(error, "MpcParams: knot_s must be > 0");
  if (knot > horizon) return Fail(error, "MpcParams: knot_s must not exceed horizon_s");
  if (substeps < 1 || substeps > 20) {
    return Fail(error, "MpcParams: integration_substeps must be in [1, 20]");
  }
  if (!positive(v_des)) return Fail(error, "MpcParams: v_des_mps must be > 0");
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"r_acc", r_acc}, {"r_steer_per_deg2", r_steer_per_deg2},
        {"r_vel", r_vel}, {"r_center", r_center}, {"r_cst", r_cst}, {"r_end", r_end},
        {"r_dist", r_dist}, {"r_collision", r_collision}, {"r_bounds", r_bounds},
        {"r_gap", r_gap}, {"r_acc_rate", r_acc_rate},
        {"r_steer_rate_per_deg2", r_steer_rate_per_deg2},
        {"collision_lon_margin_m", collision_lon_margin},
        {"collision_lat_margin_m", collision_lat_margin},
        {"collision_time_gap_s", collision_time_gap}, {"gap_min_m", gap_min},
        {"gap_time_front_s", gap_time_front}, {"gap_time_rear_s", gap_time_rear},
        {"gap_urgency_shrink", gap_urgency_shrink},
        {"lane_overlap_m", lane_overlap}, {"usable_width_margin_m", usable_width_margin}}) {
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

// ---------------------------------------------------------------- planner

MpcPlanner::MpcPlanner(MpcParams params) : params_(std::move(params)) {
  std::string error;
  if (!params_.IsValid(&error)) throw std::invalid_argument(error);
}

MpcPlanner::~MpcPlanner() = default;

void MpcPlanner::DoReset(std::uint64_t /*seed: deterministic planner*/,
                         const ScenarioContext& context) {
  context_ = context;
  previous_.clear();
  corridors_.clear();
  chosen_key_.reset();
  // The corridor tables of every lane the ego can merge from (and of the target lane itself)
  // are built here, outside the timed calls: on a new road the first call otherwise spent
  // about 3 ms on them, over a 5 ms budget. DoPlan still builds any other on demand.
  if (context.road == nullptr || context.target_lane < 0 ||
      context.target_lane >= context.road->num_lanes()) {
    return;
  }
  const Road& road = *context.road;
  const int target = context.target_lane;
  corridors_.emplace(std::make_tuple(&road, target, -1, true),
                     BuildCorridorTables(road, target, -1, 1.0));
  for (int lane = 0; lane < road.num_lanes(); ++lane) {
    if (lane == target) continue;
    for (const NeighborInterval& interval : road.neighbors(lane)) {
      if (interval.neighbor != target) continue;
      const bool left = interval.side == Side::kLeft;  // DoPlan's side > 0: toward the left
      const auto key = std::make_tuple(&road, target, lane, left);
      if (corridors_.find(key) == corridors_.end()) {
        corridors_.emplace(key, BuildCorridorTables(road, target, lane, left ? 1.0 : -1.0));
      }
    }
  }
}

PlanResult MpcPlanner::DoPlan(const Observation& observation, const PlanningBudget& budget) {
  const auto call_start = std::chrono::steady_clock::now();
  if (observation.road == nullptr) throw std::invalid_argument("observation without a road");
  const Road& road = *observation.road;
  const EgoObservation& ego = observation.ego;
  const int target_index = observation.target_lane;
  if (ego.state.lane < 0 || ego.state.lane >= road.num_lanes() || target_index < 0 ||
      target_index >= road.num_lanes()) {
    throw std::invalid_argument("ego lane or target lane is not a lane of the road");
  }
  const Lane& target = road.lane(target_index);
  const double period = observation.control_period > 0.0 ? observation.control_period
                                                         : context_.control_period;
  const double dtheta_max = std::min(params_.dtheta_max, observation.limits.dtheta_max);
  const double a_min = observation.limits.a_min, a_max = observation.limits.a_max;

  // ---- Frame.
  const bool in_target = ego.state.lane == target_index;
  const int source_index = in_target ? -1 : ego.state.lane;
  LanePoint ego_target{ego.state.p, ego.state.d};
  if (!in_target) {
    ego_target = road.MapToLane(ego.state.lane, ego.state.p, ego.state.d, target_index);
  }
  const double side = in_target || ego_target.d <= 0.0 ? 1.0 : -1.0;
  const Side toward_target = side > 0.0 ? Side::kLeft : Side::kRight;  // from the source

  // ---- Knots and steps.
  MpcProblem problem;
  {
    const double first = std::max(params_.knot, period);
    problem.knot_durations.push_back(std::min(first, params_.horizon));
    double t = problem.knot_durations.back();
    while (t < params_.horizon - 1e-9) {
      const double tau = std::min(params_.knot, params_.horizon - t);
      if (tau < 0.25 * params_.knot) {  // a sliver: lengthen the last knot instead
        problem.knot_durations.back() += tau;
      } else {
        problem.knot_durations.push_back(tau);
      }
      t += tau;
    }
    const double dt_nominal = params_.knot / params_.substeps;
    double t_end = 0.0;
    for (int j = 0; j < problem.num_knots(); ++j) {
      const double tau = problem.knot_durations[j];
      const int n = std::max(1, static_cast<int>(std::lround(tau / dt_nominal)));
      for (int k = 0; k < n; ++k) {
        t_end += tau / n;
        problem.steps.push_back(mpc::HorizonStep{j, tau / n, t_end});
      }
    }
  }
  const double horizon = problem.steps.back().t_end;
  const int num_steps = static_cast<int>(problem.steps.size());
  const int num_knots = problem.num_knots();

  // ---- Corridor (static tables cached per source lane) and this call's scalars.
  const auto corridor_key = std::make_tuple(&road, target_index, source_index, side > 0.0);
  auto cached = corridors_.find(corridor_key);
  if (cached == corridors_.end()) {
    cached = corridors_.emplace(corridor_key,
                                BuildCorridorTables(road, target_index, source_index, side))
                 .first;
  }
  problem.corridor = cached->second;
  Corridor& corridor = problem.corridor;
  if (!in_target) {
    const Lane& source = road.lane(source_index);
    const double usable = UsableLaneEnd(source, 0.0, ego.width + params_.usable_width_margin);
    double change_from = kInf, deadline = usable;
    for (const NeighborInterval& interval : road.neighbors(source_index)) {
      if (interval.side != toward_target || interval.neighbor != target_index ||
          !interval.change_allowed || interval.to_p <= ego.state.p) {
        continue;
      }
      if (interval.from_p < change_from) {
        change_from = interval.from_p;
        deadline = std::min(usable, interval.to_p);
      }
    }
    const auto to_target_p = [&](double p_source) {
      return road.MapToLane(source_index, p_source, 0.0, target_index).p;
    };
    corridor.change_from_p = std::isfinite(change_from) ? to_target_p(change_from) : kUnbounded;
    corridor.deadline_p = to_target_p(deadline);
    corridor.source_end_p = to_target_p(source.length());
  }

  // ---- The problem's constants.
  mpc::CostWeights& w = problem.weights;
  const double per_deg2 = 1.0 / (yaml::kRadiansPerDegree * yaml::kRadiansPerDegree);
  w.r_vel = params_.r_vel;
  w.r_acc = params_.r_acc;
  w.r_steer = params_.r_steer_per_deg2 * per_deg2;
  w.r_center = params_.r_center;
  w.r_cst = params_.r_cst;
  w.r_end = params_.r_end;
  w.r_dist = params_.r_dist;
  w.r_collision = params_.r_collision;
  w.r_bounds = params_.r_bounds;
  w.r_gap = params_.r_gap;
  w.r_acc_rate = params_.r_acc_rate;
  w.r_steer_rate = params_.r_steer_rate_per_deg2 * per_deg2;
  problem.v_des = params_.v_des;
  problem.ego_length = ego.length;
  problem.ego_width = ego.width;
  problem.side = side;
  problem.p0 = ego_target.p;
  problem.d0 = side * ego_target.d;
  problem.v0 = ego.state.v;
  problem.a_held = ego.a;
  problem.dtheta_held = ego.dtheta;
  problem.in_lane_softness = params_.in_lane_softness;
  problem.collision_lon_margin = params_.collision_lon_margin;
  problem.collision_lat_margin = params_.collision_lat_margin;
  problem.collision_time_gap = params_.collision_time_gap;
  problem.dtheta_rate_max = params_.dtheta_rate_max;

  // ---- The ego's reachable set (for pruning vehicle-step pairs and ranking gaps).
  std::vector<double> reach_lo(num_steps), reach_hi(num_steps), reach_dlo(num_steps),
      reach_dhi(num_steps);
  for (int k = 0; k < num_steps; ++k) {
    const double t = problem.steps[k].t_end;
    const double v0 = problem.v0;
    const double t_stop = a_min < 0.0 ? v0 / -a_min : kInf;
    const double brake = t < t_stop ? v0 * t + 0.5 * a_min * t * t : 0.5 * v0 * t_stop;
    reach_lo[k] = problem.p0 + brake;
    reach_hi[k] = problem.p0 + v0 * t + 0.5 * std::max(a_max, 0.0) * t * t;
    const double lateral = (v0 + std::max(a_max, 0.0) * t) * t * std::sin(dtheta_max) + 0.5;
    reach_dlo[k] = problem.d0 - lateral;
    reach_dhi[k] = problem.d0 + lateral;
  }

  // ---- Others: prediction, merge-frame samples per step.
  const std::vector<PredictedVehicle> vehicles = PredictOthers(road, observation, params_, horizon);
  struct FramePoint {
    bool valid = false;
    double p = 0.0, d = 0.0, v = 0.0;
  };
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
      point.valid = mapped.p > 0.0 && mapped.p < target.length() &&
                    std::abs(mapped.d) < kRelevantLateral;
      point.p = mapped.p;
      point.d = side * mapped.d;
    }
  }
  const double shape = kSuperEllipseShape;
  for (int k = 0; k < num_steps; ++k) {
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      const FramePoint& point = frame[i][k + 1];
      if (!point.valid) continue;
      const double v_max = problem.v0 + std::max(a_max, 0.0) * problem.steps[k].t_end;
      const double semi_lon = (0.5 * (ego.length + vehicles[i].length)) * shape +
                              params_.collision_lon_margin +
                              params_.collision_time_gap * std::max(point.v, v_max) + 1.0;
      const double semi_lat =
          (0.5 * (ego.width + vehicles[i].width)) * shape + params_.collision_lat_margin + 0.5;
      if (point.p < reach_lo[k] - semi_lon || point.p > reach_hi[k] + semi_lon ||
          point.d < reach_dlo[k] - semi_lat || point.d > reach_dhi[k] + semi_lat) {
        continue;
      }
      problem.obstacles.push_back(mpc::ObstacleSample{k, static_cast<int>(i), point.p, point.d,
                                                      point.v, vehicles[i].length,
                                                      vehicles[i].width});
    }
  }

  // ---- Gaps in the target lane.
  // The shared enumerator (planners/common/gaps.h) over the target-lane vehicles by their
  // merge-frame p now.
  std::vector<GapMember> members;
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    if (vehicles[i].in_target && frame[i][0].valid) {
      members.push_back(GapMember{static_cast<int>(i), frame[i][0].p});
    }
  }
  // Forced merging: the time parts of the windows shrink as the merge lane runs out (as the
  // rule planners' gap acceptance, planners/common/gap_acceptance.h), urgency u = how far the
  // ego is from where a change becomes allowed to the deadline.
  // At step k the urgency is taken where the ego would be at its current speed (a gap too
  // small now may be acceptable where the ego meets it).
  const bool forced = !in_target && corridor.deadline_p < kUnbounded &&
                      corridor.change_from_p < kUnbounded;
  const auto urgency_at = [&](double p) {
    return forced ? ForcedMergeUrgency(p, corridor.change_from_p, corridor.deadline_p) : 0.0;
  };
  const double urgency = urgency_at(problem.p0);
  std::vector<MpcGap> gaps;
  for (const Gap& enumerated : EnumerateGaps(std::move(members))) {
    MpcGap gap;
    gap.index = enumerated.rank;
    gap.follower = enumerated.follower;
    gap.leader = enumerated.leader;
    if (in_target) {  // only the ego's own gap
      const bool follower_behind = gap.follower < 0 || frame[gap.follower][0].p < problem.p0;
      const bool leader_ahead = gap.leader < 0 || frame[gap.leader][0].p >= problem.p0;
      if (!(follower_behind && leader_ahead)) continue;
    }
    gap.lo.assign(num_steps, -kUnbounded);
    gap.hi.assign(num_steps, kUnbounded);
    gap.rank = kInf;
    bool reachable = false;
    for (int k = 0; k < num_steps; ++k) {
      const double t = problem.steps[k].t_end;
      const double window_scale =
          1.0 - params_.gap_urgency_shrink * urgency_at(problem.p0 + problem.v0 * t);
      if (gap.follower >= 0 && frame[gap.follower][k + 1].valid) {
        const FramePoint& f = frame[gap.follower][k + 1];
        gap.lo[k] = f.p + 0.5 * (vehicles[gap.follower].length + ego.length) + params_.gap_min +
                    window_scale * params_.gap_time_rear * f.v;
      }
      if (gap.leader >= 0 && frame[gap.leader][k + 1].valid) {
        const FramePoint& l = frame[gap.leader][k + 1];
        gap.hi[k] = l.p - 0.5 * (vehicles[gap.leader].length + ego.length) - params_.gap_min -
                    window_scale * params_.gap_time_front * l.v;
      }
      if (gap.lo[k] > gap.hi[k]) continue;
      if (reach_hi[k] >= gap.lo[k] && reach_lo[k] <= gap.hi[k]) reachable = true;
      if (t >= kMinMergeTime) {
        const double p_cv = problem.p0 + problem.v0 * t;
        gap.rank = std::min(gap.rank, std::max({0.0, gap.lo[k] - p_cv, p_cv - gap.hi[k]}));
      }
    }
    if (!reachable && !in_target) gap.rank += 1e6;  // kept only if nothing else is reachable
    gaps.push_back(std::move(gap));
  }
  std::stable_sort(gaps.begin(), gaps.end(),
                   [](const MpcGap& x, const MpcGap& y) { return x.rank < y.rank; });
  {
    // Reachable gaps only (at most max_gaps); the best unreachable one if there is none.
    std::size_t keep = 0;
    while (keep < gaps.size() && keep < static_cast<std::size_t>(params_.max_gaps) &&
           gaps[keep].rank < 1e6) {
      ++keep;
    }
    gaps.resize(std::min(gaps.size(), std::max<std::size_t>(keep, 1)));
  }
  if (gaps.empty()) {  // in the target lane between vehicles that overlap it: no window
    MpcGap none;
    none.lo.assign(num_steps, -kUnbounded);
    none.hi.assign(num_steps, kUnbounded);
    gaps.push_back(std::move(none));
  }

  // ---- Knot start times now (absolute) for the warm start.
  std::vector<double> knot_start(num_knots);
  {
    double t = observation.time;
    for (int j = 0; j < num_knots; ++j) {
      knot_start[j] = t;
      t += problem.knot_durations[j];
    }
  }
  const auto key_of = [&](const MpcGap& gap) {
    return std::make_pair(gap.leader >= 0 ? vehicles[gap.leader].track_id : -1,
                          gap.follower >= 0 ? vehicles[gap.follower].track_id : -1);
  };

  // ---- Solve one problem per gap.
  // 70 % of the call: the rollout check of each solution and the choice come after the solves.
  const double cap_ms = std::min(params_.max_solve_ms, 0.7 * budget.time_ms);
  struct Candidate {
    const MpcGap* gap = nullptr;
    std::vector<double> a, dtheta;
    mpc::SolveReport report;
    CheckResult check;
    bool warm = false;
  };
  std::vector<Candidate> candidates;
  std::map<std::pair<int, int>, Solution> next_previous;
  bool capped = false;
  int iterations_total = 0;
  double solve_ms = 0.0, jacobian_ms = 0.0, linear_solver_ms = 0.0;
  int jacobian_evaluations = 0;
  for (std::size_t g = 0; g < gaps.size(); ++g) {
    const double elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - call_start)
            .count();
    const double remaining_ms = cap_ms - elapsed_ms;
    if (remaining_ms <= 0.0 && !candidates.empty()) {
      capped = true;
      break;
    }
    const MpcGap& gap = gaps[g];
    problem.slot_lo = gap.lo;
    problem.slot_hi = gap.hi;
    std::string why;
    if (!problem.IsConsistent(&why)) throw std::logic_error(why);

    Candidate candidate;
    candidate.gap = &gap;
    mpc::SolveOptions options;
    options.max_iterations = params_.max_iterations;
    options.max_time_s = std::max(remaining_ms, 1.0) / (gaps.size() - g) / 1000.0;
    options.a_min = a_min;
    options.a_max = a_max;
    options.dtheta_max = dtheta_max;
    // The heading-rate limit on the first knot, around the held heading offset (clipped so that
    // the interval stays non-empty inside +-dtheta_max).
    const double rate_step = params_.dtheta_rate_max * period;
    options.dtheta_0_lo = std::min(ego.dtheta - rate_step, dtheta_max);
    options.dtheta_0_hi = std::max(ego.dtheta + rate_step, -dtheta_max);
    // Initial guess: the cheapest of the warm start (this gap's previous solution shifted by
    // the time since it was computed) and a small family of merge manoeuvres (InitialGuesses).
    // Without the family the solver tends to stay in the local minimum "keep out of the target
    // lane": entering it through a gap the ego is not yet aligned with first costs more.
    double best_initial = kInf;
    const auto consider = [&](std::vector<double> a, std::vector<double> dtheta, bool warm) {
      for (int j = 0; j < num_knots; ++j) {  // into the bounds, as SolveMpcProblem would
        a[j] = std::clamp(a[j], a_min, a_max);
        const double lo = j == 0 ? std::max(-dtheta_max, options.dtheta_0_lo) : -dtheta_max;
        const double hi = j == 0 ? std::min(dtheta_max, options.dtheta_0_hi) : dtheta_max;
        dtheta[j] = std::clamp(dtheta[j], lo, hi);
      }
      const double cost = problem.Cost(a.data(), dtheta.data());
      if (cost < best_initial) {
        best_initial = cost;
        candidate.a = a;
        candidate.dtheta = dtheta;
        candidate.warm = warm;
      }
    };
    const auto previous = previous_.find(key_of(gap));
    if (previous != previous_.end() && !previous->second.a.empty()) {
      const Solution& old = previous->second;
      std::vector<double> a(num_knots), dtheta(num_knots);
      for (int j = 0; j < num_knots; ++j) {
        std::size_t i = 0;
        while (i + 1 < old.knot_start.size() && old.knot_start[i + 1] <= knot_start[j] + 1e-9) ++i;
        a[j] = old.a[i];
        dtheta[j] = old.dtheta[i];
      }
      consider(a, dtheta, true);
    }
    for (const auto& [a, dtheta] : InitialGuesses(problem, a_min, a_max, dtheta_max)) {
      consider(a, dtheta, false);
    }
    const auto solve_start = std::chrono::steady_clock::now();
    candidate.report = mpc::SolveMpcProblem(problem, options, &candidate.a, &candidate.dtheta);
    solve_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                          solve_start)
                    .count();
    iterations_total += candidate.report.iterations;
    jacobian_ms += candidate.report.jacobian_ms;
    linear_solver_ms += candidate.report.linear_solver_ms;
    jacobian_evaluations += candidate.report.jacobian_evaluations;
    if (candidate.report.message.find("time") != std::string::npos) capped = true;
    if (!candidate.report.usable) continue;
    candidate.check =
        CheckSolution(road, ego, vehicles, problem.knot_durations, candidate.a, candidate.dtheta);
    next_previous[key_of(gap)] = Solution{knot_start, candidate.a, candidate.dtheta};
    candidates.push_back(std::move(candidate));
  }
  previous_ = std::move(next_previous);
  if (candidates.empty()) throw std::runtime_error("no MPC solve gave a usable solution");

  // ---- Choice: lowest cost among collision-free rollouts (the previously chosen gap's cost
  // discounted by gap_hysteresis, so that near-ties do not flip the decision at every call),
  // else the latest first conflict.
  const auto effective_cost = [&](const Candidate& candidate) {
    const bool kept = chosen_key_ && *chosen_key_ == key_of(*candidate.gap);
    return candidate.report.final_cost * (kept ? 1.0 - params_.gap_hysteresis : 1.0);
  };
  const Candidate* best = nullptr;
  for (const Candidate& candidate : candidates) {
    if (best == nullptr) {
      best = &candidate;
      continue;
    }
    const bool free = candidate.check.collision_free, best_free = best->check.collision_free;
    if (free != best_free) {
      if (free) best = &candidate;
      continue;
    }
    if (free) {
      if (effective_cost(candidate) < effective_cost(*best)) best = &candidate;
    } else if (candidate.check.first_conflict > best->check.first_conflict ||
               (candidate.check.first_conflict == best->check.first_conflict &&
                effective_cost(candidate) < effective_cost(*best))) {
      best = &candidate;
    }
  }
  chosen_key_ = key_of(*best->gap);

  PlanResult result;
  result.control.a = std::clamp(best->a[0], a_min, a_max);
  result.control.dtheta = std::clamp(best->dtheta[0], -dtheta_max, dtheta_max);
  result.predicted_trajectory = best->check.trajectory;
  auto& stats = result.stats;
  stats["gaps"] = static_cast<double>(candidates.size());
  stats["chosen_gap"] = best->gap->index;
  stats["urgency"] = urgency;
  const auto [leader_id, follower_id] = key_of(*best->gap);
  stats["gap_leader_id"] = leader_id;
  stats["gap_follower_id"] = follower_id;
  stats["iterations"] = best->report.iterations;
  stats["iterations_total"] = iterations_total;
  stats["initial_cost"] = best->report.initial_cost;
  stats["final_cost"] = best->report.final_cost;
  stats["collision_free"] = best->check.collision_free ? 1.0 : 0.0;
  stats["first_conflict_s"] = best->check.collision_free ? horizon : best->check.first_conflict;
  stats["warm_started"] = best->warm ? 1.0 : 0.0;
  stats["obstacle_pairs"] = static_cast<double>(problem.obstacles.size());
  stats["target_d_m"] = ego_target.d;
  stats["solve_capped"] = capped ? 1.0 : 0.0;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const std::string prefix = "candidate" + std::to_string(k) + "_";
    stats[prefix + "gap"] = candidates[k].gap->index;
    stats[prefix + "cost"] = candidates[k].report.final_cost;
    stats[prefix + "free"] = candidates[k].check.collision_free ? 1.0 : 0.0;
  }
  stats["solve_ms"] = solve_ms;
  stats["evaluation_ms"] = jacobian_ms;
  stats["linear_solver_ms"] = linear_solver_ms;
  stats["jacobian_evaluations"] = jacobian_evaluations;
  return result;
}

std::unique_ptr<Planner> MakeMpcPlanner(const yaml::RawNode& params) {
  return std::make_unique<MpcPlanner>(ReadPlannerParams<MpcParams>(params));
}

}  // namespace merge
