#include "metrics/run_metrics.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "metrics/derivatives.h"
#include "metrics/safety.h"
#include "metrics/statistics.h"
#include "models/collision.h"

namespace merge {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// The runs.csv columns, listed once for writing and reading: visit(name, member, is_timing).
template <typename Metrics, typename Visitor>
void VisitColumns(Metrics& m, Visitor&& visit) {
  // Outcome.
  visit("outcome", m.outcome, false);
  visit("success", m.success, false);
  visit("merged", m.merged, false);
  visit("collision", m.collision, false);
  visit("at_fault_collision", m.at_fault_collision, false);
  visit("off_road", m.off_road, false);
  visit("planner_error", m.planner_error, false);
  visit("collision_t_s", m.collision_t_s, false);
  visit("collision_kind", m.collision_kind, false);
  visit("excused_collision", m.excused_collision, false);
  visit("ego_failure", m.ego_failure, false);
  visit("merge_time_s", m.merge_time_s, false);
  visit("merge_position_m", m.merge_position_m, false);
  visit("remaining_lane_m", m.remaining_lane_m, false);
  visit("mean_accel_before_merge_mps2", m.mean_accel_before_merge_mps2, false);
  visit("merge_leader_track_id", m.merge_leader_track_id, false);
  visit("merge_follower_track_id", m.merge_follower_track_id, false);
  visit("merged_behind_passing_vehicle", m.merged_behind_passing_vehicle, false);
  visit("duration_s", m.duration_s, false);
  // Safety.
  visit("min_ttc_s", m.min_ttc_s, false);
  visit("min_ttc_t_s", m.min_ttc_t_s, false);
  visit("min_thw_s", m.min_thw_s, false);
  visit("min_gap_m", m.min_gap_m, false);
  visit("post_merge_min_gap_follower_m", m.post_merge_min_gap_follower_m, false);
  visit("post_merge_min_gap_leader_m", m.post_merge_min_gap_leader_m, false);
  // Comfort.
  visit("min_lon_accel_mps2", m.min_lon_accel_mps2, false);
  visit("max_lon_accel_mps2", m.max_lon_accel_mps2, false);
  visit("max_abs_lon_accel_mps2", m.max_abs_lon_accel_mps2, false);
  visit("max_abs_lat_accel_mps2", m.max_abs_lat_accel_mps2, false);
  visit("max_abs_jerk_mps3", m.max_abs_jerk_mps3, false);
  visit("max_abs_lon_jerk_mps3", m.max_abs_lon_jerk_mps3, false);
  visit("rms_jerk_mps3", m.rms_jerk_mps3, false);
  visit("max_abs_yaw_rate_radps", m.max_abs_yaw_rate_radps, false);
  visit("comfortable", m.comfortable, false);
  // Efficiency.
  visit("mean_speed_mps", m.mean_speed_mps, false);
  visit("speed_rms_error_mps", m.speed_rms_error_mps, false);
  // Reactive traffic.
  visit("traffic", m.traffic, false);
  visit("max_imposed_decel_mps2", m.max_imposed_decel_mps2, false);
  visit("vehicles_braked_hard", m.vehicles_braked_hard, false);
  visit("traffic_collisions", m.traffic_collisions, false);
  visit("recorded_overlaps", m.recorded_overlaps, false);
  visit("traffic_guard_interventions", m.traffic_guard_interventions, false);
  visit("traffic_ade_m", m.traffic_ade_m, false);
  visit("traffic_ade_5s_m", m.traffic_ade_5s_m, false);
  visit("traffic_ade_10s_m", m.traffic_ade_10s_m, false);
  visit("traffic_drawn_drivers", m.traffic_drawn_drivers, false);
  visit("traffic_planned_changes", m.traffic_planned_changes, false);
  visit("traffic_abandoned_plans", m.traffic_abandoned_plans, false);
  // Planning calls.
  visit("steps", m.steps, false);
  visit("sim_steps", m.sim_steps, false);
  visit("clamped_controls", m.clamped_controls, false);
  visit("safety_overrides", m.safety_overrides, false);
  visit("plan_errors", m.plan_errors, false);
  // Wall-clock dependent.
  visit("plan_timeouts", m.plan_timeouts, true);
  visit("deadline_misses", m.deadline_misses, true);
  visit("plan_ms_mean", m.plan_ms_mean, true);
  visit("plan_ms_p50", m.plan_ms_p50, true);
  visit("plan_ms_p95", m.plan_ms_p95, true);
  visit("plan_ms_max", m.plan_ms_max, true);
}

std::string FormatValue(double value) { return FormatMetricNumber(value); }
std::string FormatValue(int value) { return std::to_string(value); }
std::string FormatValue(bool value) { return value ? "1" : "0"; }
std::string FormatValue(RunOutcome value) { return ToString(value); }
std::string FormatValue(const std::string& value) { return value; }

[[noreturn]] void ThrowParse(std::string_view column, std::string_view text, const char* what) {
  throw std::invalid_argument("runs.csv column '" + std::string(column) + "': cannot read '" +
                              std::string(text) + "' as " + what);
}

void ParseValue(std::string_view column, const std::string& text, double* out) {
  const std::optional<double> value = ParseMetricNumber(text);
  if (!value) ThrowParse(column, text, "a number");
  *out = *value;
}
void ParseValue(std::string_view column, const std::string& text, int* out) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) {
    ThrowParse(column, text, "an integer");
  }
  *out = value;
}
void ParseValue(std::string_view column, const std::string& text, bool* out) {
  if (text == "1") {
    *out = true;
  } else if (text == "0") {
    *out = false;
  } else {
    ThrowParse(column, text, "a boolean (1 or 0)");
  }
}
void ParseValue(std::string_view column, const std::string& text, RunOutcome* out) {
  const std::optional<RunOutcome> value = ParseRunOutcome(text);
  if (!value) {
    ThrowParse(column, text,
               "an outcome (merged, collision, off_road, not_merged, planner_error, "
               "planner_crash, planner_hang)");
  }
  *out = *value;
}
void ParseValue(std::string_view, const std::string& text, std::string* out) { *out = text; }

// ---------------------------------------------------------------------------------------------

std::string SampleContext(const SimulationTrace& trace, std::size_t k) {
  std::ostringstream out;
  out << "trace of scenario '" << trace.scenario << "': ego sample " << k;
  return out.str();
}

double MaxAbs(const std::vector<double>& values) {
  double result = 0.0;
  for (double value : values) result = std::max(result, std::abs(value));
  return result;
}

}  // namespace

// -------------------------------------------------------------------------------------------------

bool MetricsSettings::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error != nullptr) *error = "MetricsSettings: " + message;
    return false;
  };
  auto positive = [](double value) { return value > 0.0 && std::isfinite(value); };
  if (!std::isfinite(min_lon_accel_mps2) || !std::isfinite(max_lon_accel_mps2) ||
      !(min_lon_accel_mps2 < max_lon_accel_mps2)) {
    return fail("min_lon_accel_mps2 must be finite and below max_lon_accel_mps2");
  }
  if (!positive(max_abs_lat_accel_mps2)) return fail("max_abs_lat_accel_mps2 must be > 0");
  if (!positive(max_abs_jerk_mps3)) return fail("max_abs_jerk_mps3 must be > 0");
  if (!positive(max_abs_lon_jerk_mps3)) return fail("max_abs_lon_jerk_mps3 must be > 0");
  if (!positive(max_abs_yaw_rate_radps)) return fail("max_abs_yaw_rate_radps must be > 0");
  auto window_ok = [](double value) { return value >= 0.0 && std::isfinite(value); };
  if (!window_ok(accel_window_s)) return fail("accel_window_s must be finite and >= 0");
  if (!window_ok(jerk_window_s)) return fail("jerk_window_s must be finite and >= 0");
  if (!window_ok(yaw_rate_window_s)) return fail("yaw_rate_window_s must be finite and >= 0");
  if (derivative_poly_order < 1 || derivative_poly_order > 4) {
    return fail("derivative_poly_order must be in [1, 4]");
  }
  if (!positive(ttc_horizon_s)) return fail("ttc_horizon_s must be > 0");
  if (!positive(ttc_step_s) || ttc_step_s > ttc_horizon_s) {
    return fail("ttc_step_s must be > 0 and <= ttc_horizon_s");
  }
  if (!(post_merge_window_s >= 0.0)) return fail("post_merge_window_s must be >= 0 (inf allowed)");
  if (!positive(hard_brake_threshold_mps2)) return fail("hard_brake_threshold_mps2 must be > 0");
  return true;
}

const char* ToString(RunOutcome outcome) {
  switch (outcome) {
    case RunOutcome::kMerged:
      return "merged";
    case RunOutcome::kCollision:
      return "collision";
    case RunOutcome::kOffRoad:
      return "off_road";
    case RunOutcome::kNotMerged:
      return "not_merged";
    case RunOutcome::kPlannerError:
      return "planner_error";
    case RunOutcome::kPlannerCrash:
      return "planner_crash";
    case RunOutcome::kPlannerHang:
      return "planner_hang";
  }
  return "unknown";
}

std::optional<RunOutcome> ParseRunOutcome(std::string_view text) {
  for (RunOutcome outcome : {RunOutcome::kMerged, RunOutcome::kCollision, RunOutcome::kOffRoad,
                             RunOutcome::kNotMerged, RunOutcome::kPlannerError,
                             RunOutcome::kPlannerCrash, RunOutcome::kPlannerHang}) {
    if (text == ToString(outcome)) return outcome;
  }
  return std::nullopt;
}

void ValidateTrace(const SimulationTrace& trace) {
  const std::string where = "trace of scenario '" + trace.scenario + "'";
  if (trace.ego.empty()) throw std::invalid_argument(where + ": no ego samples");
  if (!(trace.dt > 0.0) || !std::isfinite(trace.dt)) {
    throw std::invalid_argument(where + ": dt must be positive, got " + std::to_string(trace.dt));
  }
  if (trace.others.size() != trace.ego.size()) {
    throw std::invalid_argument(where + ": others has " + std::to_string(trace.others.size()) +
                                " steps, ego has " + std::to_string(trace.ego.size()));
  }
  if (trace.target_lane < 0) throw std::invalid_argument(where + ": target_lane not set");
  if (trace.start_lane >= 0 && !(trace.start_lane_length > 0.0)) {
    throw std::invalid_argument(where + ": start_lane_length must be > 0 when start_lane is set");
  }
  if (!std::isfinite(trace.v_des)) throw std::invalid_argument(where + ": v_des is not finite");
  const double t0 = trace.ego.front().t;
  for (std::size_t k = 0; k < trace.ego.size(); ++k) {
    const EgoSample& s = trace.ego[k];
    for (double value : {s.t, s.x, s.y, s.heading, s.v, s.p, s.d, s.length, s.width}) {
      if (!std::isfinite(value)) {
        throw std::invalid_argument(SampleContext(trace, k) + " has a non-finite value");
      }
    }
    const double expected = t0 + static_cast<double>(k) * trace.dt;
    if (std::abs(s.t - expected) > 1e-6 + 1e-9 * std::abs(expected)) {
      throw std::invalid_argument(SampleContext(trace, k) + " at t = " + std::to_string(s.t) +
                                  " s, expected " + std::to_string(expected) +
                                  " s (samples must be dt apart)");
    }
  }
  for (std::size_t k = 0; k < trace.others.size(); ++k) {
    for (const AgentSample& a : trace.others[k]) {
      for (double value : {a.x, a.y, a.heading, a.vx, a.vy, a.length, a.width, a.p}) {
        if (!std::isfinite(value)) {
          throw std::invalid_argument(where + ": vehicle " + std::to_string(a.track_id) +
                                      " at step " + std::to_string(k) + " has a non-finite value");
        }
      }
    }
  }
  if (trace.termination == TerminationReason::kCollision && trace.collisions.empty()) {
    throw std::invalid_argument(where + ": terminated by a collision but has no collision event");
  }
}

EgoKinematics ComputeEgoKinematics(const SimulationTrace& trace, const MetricsSettings& settings) {
  std::string error;
  if (!settings.IsValid(&error)) throw std::invalid_argument(error);
  ValidateTrace(trace);
  EgoKinematics out;
  const std::size_t n = trace.ego.size();
  if (n < 3) return out;
  const double dt = trace.dt;
  const int q = settings.derivative_poly_order;
  const int h_accel = HalfWindowForSpan(settings.accel_window_s, dt, q);
  const int h_jerk = HalfWindowForSpan(settings.jerk_window_s, dt, q);
  const int h_yaw = HalfWindowForSpan(settings.yaw_rate_window_s, dt, q);

  std::vector<double> heading(n), vel_x(n), vel_y(n);
  out.t_s.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const EgoSample& s = trace.ego[k];
    out.t_s[k] = s.t;
    heading[k] = s.heading;
    vel_x[k] = s.v * std::cos(s.heading);
    vel_y[k] = s.v * std::sin(s.heading);
  }
  const std::vector<double> acc_x = SavitzkyGolayDerivative(vel_x, dt, h_accel, q);
  const std::vector<double> acc_y = SavitzkyGolayDerivative(vel_y, dt, h_accel, q);
  out.lon_accel_mps2.resize(n);
  out.lat_accel_mps2.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double c = std::cos(heading[k]);
    const double s = std::sin(heading[k]);
    out.lon_accel_mps2[k] = acc_x[k] * c + acc_y[k] * s;
    out.lat_accel_mps2[k] = -acc_x[k] * s + acc_y[k] * c;
  }
  const std::vector<double> jerk_x = SavitzkyGolayDerivative(acc_x, dt, h_jerk, q);
  const std::vector<double> jerk_y = SavitzkyGolayDerivative(acc_y, dt, h_jerk, q);
  out.jerk_mps3.resize(n);
  for (std::size_t k = 0; k < n; ++k) out.jerk_mps3[k] = std::hypot(jerk_x[k], jerk_y[k]);
  out.lon_jerk_mps3 = SavitzkyGolayDerivative(out.lon_accel_mps2, dt, h_jerk, q);
  out.yaw_rate_radps = SavitzkyGolayDerivative(UnwrapAngles(heading), dt, h_yaw, q);
  return out;
}

namespace {

// ---- The parts of ComputeRunMetrics, in the order they are computed ------------------------

// Planner error, collisions (the first one's time and kind), off the road.
void ComputeOutcomeFlags(const SimulationTrace& trace, RunMetrics& m) {
  m.planner_error = trace.termination == TerminationReason::kPlannerError;
  for (const PlanCall& call : trace.plan_calls) {
    if (call.status == PlanCallStatus::kError) m.planner_error = true;
  }
  m.collision = !trace.collisions.empty() || trace.termination == TerminationReason::kCollision;
  const CollisionEvent* first_collision = nullptr;
  for (const CollisionEvent& event : trace.collisions) {
    if (event.at_fault) m.at_fault_collision = true;
    if (first_collision == nullptr || event.t < first_collision->t) first_collision = &event;
  }
  if (first_collision != nullptr) {
    m.collision_t_s = first_collision->t;
    m.collision_kind = first_collision->kind;
    m.excused_collision =
        first_collision->other_replayed && !m.at_fault_collision &&
        (first_collision->kind == "rear_end_by_other" || first_collision->kind == "stopped_ego");
  }
  m.off_road = trace.termination == TerminationReason::kOffRoad;
}

// The merge: the first step in the target lane, where on the start lane it left, the ego's mean
// acceleration until then, its leader and follower there. Returns the merge's step (ego.size()
// if the ego never merged).
std::size_t ComputeMerge(const SimulationTrace& trace, RunMetrics& m) {
  const std::vector<EgoSample>& ego = trace.ego;
  const std::size_t n = ego.size();
  std::size_t merge_index = n;
  for (std::size_t k = 0; k < n; ++k) {
    if (ego[k].lane == trace.target_lane) {
      merge_index = k;
      break;
    }
  }
  m.merged = merge_index < n;
  if (m.merged) {
    m.merge_time_s = ego[merge_index].t - ego.front().t;
    if (trace.start_lane >= 0) {
      for (std::size_t k = merge_index; k-- > 0;) {
        if (ego[k].lane == trace.start_lane) {
          m.merge_position_m = ego[k].p;
          m.remaining_lane_m = trace.start_lane_length - ego[k].p;
          break;
        }
      }
    }
    if (m.merge_time_s > 0.0) {
      m.mean_accel_before_merge_mps2 = (ego[merge_index].v - ego.front().v) / m.merge_time_s;
    }
    const EgoSample& at_merge = ego[merge_index];
    const LaneNeighbors neighbors =
        NeighborsInLane(at_merge.lane, at_merge.p, at_merge.length, trace.others[merge_index]);
    m.merge_leader_track_id = neighbors.leader_track_id;
    m.merge_follower_track_id = neighbors.follower_track_id;
    if (neighbors.leader_track_id >= 0) {
      const EgoSample& first = ego.front();
      const Vec2 forward(std::cos(first.heading), std::sin(first.heading));
      for (const AgentSample& other : trace.others.front()) {
        if (other.track_id != neighbors.leader_track_id) continue;
        m.merged_behind_passing_vehicle =
            (Vec2(other.x, other.y) - Vec2(first.x, first.y)).dot(forward) < 0.0;
      }
    }
  }
  return merge_index;
}

// The outcome from the flags (planner error before collision before off-road before merged),
// and success.
void ClassifyOutcome(RunMetrics& m) {
  if (m.planner_error) {
    m.outcome = RunOutcome::kPlannerError;
  } else if (m.collision) {
    m.outcome = RunOutcome::kCollision;
  } else if (m.off_road) {
    m.outcome = RunOutcome::kOffRoad;
  } else if (m.merged) {
    m.outcome = RunOutcome::kMerged;
  } else {
    m.outcome = RunOutcome::kNotMerged;
  }
  // NaN remaining lane (never on the start lane before the merge) cannot contradict success.
  m.success = m.outcome == RunOutcome::kMerged && !(m.remaining_lane_m < 0.0);
  // A planner error outranks the collision: the ego's failure whatever the log did.
  if (m.outcome != RunOutcome::kCollision) m.excused_collision = false;
  m.ego_failure = !m.success && !m.excused_collision;
}

// Time to collision, gaps and time headway over the run; the gaps after the merge.
void ComputeSafety(const SimulationTrace& trace, const MetricsSettings& settings,
                   std::size_t merge_index, RunMetrics& m) {
  const std::vector<EgoSample>& ego = trace.ego;
  const std::size_t n = ego.size();
  if (m.merged) {
    m.post_merge_min_gap_follower_m = kInf;
    m.post_merge_min_gap_leader_m = kInf;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const EgoSample& s = ego[k];
    const OrientedBox ego_box{Vec2(s.x, s.y), s.heading, s.length, s.width};
    const Vec2 ego_velocity = s.v * Vec2(std::cos(s.heading), std::sin(s.heading));
    for (const AgentSample& other : trace.others[k]) {
      const OrientedBox other_box{Vec2(other.x, other.y), other.heading, other.length, other.width};
      const double ttc = TimeToCollision(ego_box, ego_velocity, other_box,
                                         Vec2(other.vx, other.vy), settings.ttc_horizon_s,
                                         settings.ttc_step_s);
      if (ttc < m.min_ttc_s) {
        m.min_ttc_s = ttc;
        m.min_ttc_t_s = s.t;
      }
    }
    const LaneNeighbors neighbors = NeighborsInLane(s.lane, s.p, s.length, trace.others[k]);
    if (std::isfinite(neighbors.leader_gap_m)) {
      m.min_gap_m = std::min(m.min_gap_m, neighbors.leader_gap_m);
      if (s.v > 0.0) {
        m.min_thw_s = std::min(m.min_thw_s, std::max(neighbors.leader_gap_m, 0.0) / s.v);
      }
    }
    if (m.merged && k >= merge_index && s.lane == trace.target_lane &&
        s.t - ego[merge_index].t <= settings.post_merge_window_s + 1e-9) {
      m.post_merge_min_gap_follower_m =
          std::min(m.post_merge_min_gap_follower_m, neighbors.follower_gap_m);
      m.post_merge_min_gap_leader_m =
          std::min(m.post_merge_min_gap_leader_m, neighbors.leader_gap_m);
    }
  }
}

// Accelerations, jerk and yaw rate against the comfort limits.
void ComputeComfort(const EgoKinematics& kinematics, const MetricsSettings& settings,
                    RunMetrics& m) {
  if (!kinematics.t_s.empty()) {
    const auto [min_lon, max_lon] =
        std::minmax_element(kinematics.lon_accel_mps2.begin(), kinematics.lon_accel_mps2.end());
    m.min_lon_accel_mps2 = *min_lon;
    m.max_lon_accel_mps2 = *max_lon;
    m.max_abs_lon_accel_mps2 = MaxAbs(kinematics.lon_accel_mps2);
    m.max_abs_lat_accel_mps2 = MaxAbs(kinematics.lat_accel_mps2);
    m.max_abs_jerk_mps3 = MaxAbs(kinematics.jerk_mps3);
    m.max_abs_lon_jerk_mps3 = MaxAbs(kinematics.lon_jerk_mps3);
    double sum_sq = 0.0;
    for (double jerk : kinematics.jerk_mps3) sum_sq += jerk * jerk;
    m.rms_jerk_mps3 = std::sqrt(sum_sq / static_cast<double>(kinematics.jerk_mps3.size()));
    m.max_abs_yaw_rate_radps = MaxAbs(kinematics.yaw_rate_radps);
  }
  m.comfortable = m.min_lon_accel_mps2 >= settings.min_lon_accel_mps2 &&
                  m.max_lon_accel_mps2 <= settings.max_lon_accel_mps2 &&
                  m.max_abs_lat_accel_mps2 <= settings.max_abs_lat_accel_mps2 &&
                  m.max_abs_jerk_mps3 <= settings.max_abs_jerk_mps3 &&
                  m.max_abs_lon_jerk_mps3 <= settings.max_abs_lon_jerk_mps3 &&
                  m.max_abs_yaw_rate_radps <= settings.max_abs_yaw_rate_radps;
}

// Mean speed and its RMS error to the desired speed.
void ComputeEfficiency(const SimulationTrace& trace, RunMetrics& m) {
  const std::vector<EgoSample>& ego = trace.ego;
  const std::size_t n = ego.size();
  double speed_sum = 0.0;
  double error_sq_sum = 0.0;
  for (const EgoSample& s : ego) {
    speed_sum += s.v;
    error_sq_sum += (s.v - trace.v_des) * (s.v - trace.v_des);
  }
  m.mean_speed_mps = speed_sum / static_cast<double>(n);
  m.speed_rms_error_mps = std::sqrt(error_sq_sum / static_cast<double>(n));
}

// What the ego did to model-driven traffic, and the traffic's own overlaps.
void ComputeTrafficMetrics(const SimulationTrace& trace, const MetricsSettings& settings,
                           RunMetrics& m) {
  m.traffic = trace.traffic;
  {
    bool any_model_driven = false;
    double imposed = 0.0;
    std::set<int> braked;
    for (const std::vector<AgentSample>& frame : trace.others) {
      for (const AgentSample& a : frame) {
        if (!a.reactive) continue;
        any_model_driven = true;
        if (!a.follows_ego) continue;
        if (a.lon_accel < -settings.hard_brake_threshold_mps2) braked.insert(a.track_id);
        if (a.lane == trace.target_lane) imposed = std::max(imposed, -a.lon_accel);
      }
    }
    m.vehicles_braked_hard = static_cast<int>(braked.size());
    if (any_model_driven && m.merged) m.max_imposed_decel_mps2 = imposed;
    std::set<std::pair<int, int>> pairs;
    for (const TrafficCollisionEvent& event : trace.traffic_collisions) {
      pairs.insert(
          {std::min(event.track_a, event.track_b), std::max(event.track_a, event.track_b)});
    }
    m.traffic_collisions = static_cast<int>(pairs.size());
  }
  {
    std::set<std::pair<int, int>> pairs;
    for (const TrafficCollisionEvent& event : trace.recorded_overlaps) {
      pairs.insert(
          {std::min(event.track_a, event.track_b), std::max(event.track_a, event.track_b)});
    }
    m.recorded_overlaps = static_cast<int>(pairs.size());
  }
  m.traffic_guard_interventions = trace.traffic_guard_interventions;
  double* ade[3] = {&m.traffic_ade_m, &m.traffic_ade_5s_m, &m.traffic_ade_10s_m};
  for (int h = 0; h < 3; ++h) {
    *ade[h] = trace.displacement_count[h] > 0
                  ? trace.displacement_sum[h] / static_cast<double>(trace.displacement_count[h])
                  : 0.0;
  }
  m.traffic_drawn_drivers = trace.traffic_drawn_drivers;
  m.traffic_planned_changes = trace.traffic_planned_changes;
  m.traffic_abandoned_plans = trace.traffic_abandoned_plans;
}

// The planning calls: counts of clamped, overridden, failed and late calls; planning times.
void ComputePlanningCalls(const SimulationTrace& trace, RunMetrics& m) {
  m.steps = static_cast<int>(trace.plan_calls.size());
  std::vector<double> plan_ms;
  plan_ms.reserve(trace.plan_calls.size());
  for (const PlanCall& call : trace.plan_calls) {
    plan_ms.push_back(call.plan_ms);
    if (call.clamped) ++m.clamped_controls;
    if (call.safety_override) ++m.safety_overrides;
    if (call.status == PlanCallStatus::kError) ++m.plan_errors;
    if (call.status == PlanCallStatus::kTimeout) ++m.plan_timeouts;
    if (call.deadline_miss) ++m.deadline_misses;
  }
  if (!plan_ms.empty()) {
    m.plan_ms_mean = Mean(plan_ms);
    m.plan_ms_p50 = Percentile(plan_ms, 0.5);
    m.plan_ms_p95 = Percentile(plan_ms, 0.95);
    m.plan_ms_max = *std::max_element(plan_ms.begin(), plan_ms.end());
  }
}

}  // namespace

RunMetrics ComputeRunMetrics(const SimulationTrace& trace, const MetricsSettings& settings) {
  const EgoKinematics kinematics = ComputeEgoKinematics(trace, settings);  // validates
  const std::vector<EgoSample>& ego = trace.ego;
  RunMetrics m;
  m.sim_steps = static_cast<int>(ego.size()) - 1;
  m.duration_s = ego.back().t - ego.front().t;
  ComputeOutcomeFlags(trace, m);
  const std::size_t merge_index = ComputeMerge(trace, m);
  ClassifyOutcome(m);
  ComputeSafety(trace, settings, merge_index, m);
  ComputeComfort(kinematics, settings, m);
  ComputeEfficiency(trace, m);
  ComputeTrafficMetrics(trace, settings, m);
  ComputePlanningCalls(trace, m);
  return m;
}

// -------------------------------------------------------------------------------------------------

std::string FormatMetricNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0.0 ? "inf" : "-inf";
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  if (ec != std::errc()) throw std::logic_error("FormatMetricNumber: to_chars failed");
  return std::string(buffer, end);
}

std::optional<double> ParseMetricNumber(std::string_view text) {
  if (text == "nan") return kNaN;
  if (text == "inf") return kInf;
  if (text == "-inf") return -kInf;
  if (text.empty()) return std::nullopt;
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::vector<std::pair<std::string, std::string>> MetricsColumns(const RunMetrics& metrics) {
  std::vector<std::pair<std::string, std::string>> columns;
  VisitColumns(metrics, [&columns](const char* name, const auto& value, bool) {
    columns.emplace_back(name, FormatValue(value));
  });
  return columns;
}

const std::vector<std::string>& MetricsColumnNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    const RunMetrics metrics;
    VisitColumns(metrics, [&out](const char* name, const auto&, bool) { out.emplace_back(name); });
    return out;
  }();
  return names;
}

const std::vector<std::string>& MetricsTimingColumns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    const RunMetrics metrics;
    VisitColumns(metrics, [&out](const char* name, const auto&, bool is_timing) {
      if (is_timing) out.emplace_back(name);
    });
    return out;
  }();
  return names;
}

bool IsTimingColumn(std::string_view name) {
  const std::vector<std::string>& timing = MetricsTimingColumns();
  return std::find(timing.begin(), timing.end(), name) != timing.end();
}

RunMetrics MetricsFromColumns(const std::map<std::string, std::string>& row) {
  RunMetrics metrics;
  VisitColumns(metrics, [&row](const char* name, auto& value, bool) {
    const auto it = row.find(name);
    if (it == row.end()) {
      throw std::invalid_argument(std::string("runs.csv row has no column '") + name + "'");
    }
    ParseValue(name, it->second, &value);
  });
  return metrics;
}

}  // namespace merge
