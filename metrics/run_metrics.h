#pragma once
// Per-run metrics of a closed-loop run (issue 3, "Metrics"), computed from the SimulationTrace
// alone (simulation/trace.h), the same way for every planner and for the recorded human.
//
// Conventions (all SI; names carry the unit):
// - NaN means "not defined for this run" (e.g. merge_time_s when the ego never merged, timing
//   when there were no planning calls); +inf means "no such event within reach" (e.g. min_ttc_s
//   when no projected overlap occurs within the horizon, min_gap_m with no leader ever).
// - Comfort quantities are derived from the ego samples by Savitzky-Golay differentiation
//   (metrics/derivatives.h) over time spans matching nuPlan's, whose comfort bounds we use. The
//   scheme, per simulation step k at the trace's dt (samples assumed uniform; checked):
//     V_k      = v_k (cos psi_k, sin psi_k)           global velocity from the sample's speed and
//                                                     heading (the Frenet model moves along psi)
//     A        = d/dt V                 (window accel_window_s)   global acceleration
//     a_lon_k  = A_k . (cos psi_k, sin psi_k)          longitudinal acceleration
//     a_lat_k  = A_k . (-sin psi_k, cos psi_k)         lateral acceleration: the normal component
//                                                     of the global acceleration (= v psi' in
//                                                     continuous time)
//     jerk_k   = |d/dt A|_k             (window jerk_window_s)    magnitude of the jerk vector
//     lon jerk = d/dt a_lon             (window jerk_window_s)
//     yaw rate = d/dt unwrap(psi)       (window yaw_rate_window_s)
//   EgoSample::a (the applied control) is not used: the metric measures the motion, so the
//   speed clamp at v = 0 and any replayed (human) motion are treated like planned motion.
//   nuPlan's ego_jerk differentiates the acceleration magnitude, d|A|/dt; |dA/dt| >= |d|A|/dt|,
//   so our jerk is the stricter of the two.
//   Note the paper's control is held for a whole control period (zero-order hold), so the ego's
//   acceleration and heading change in steps at each planning call; unfiltered 25 Hz differences
//   would turn every step into a spike of size (change) / dt. The windows make the result
//   comparable with nuPlan's bounds; set a window to 0 for three-point central differences.
// - Outcome priority: planner_error > collision > off_road > merged > not_merged. A run in which
//   the planner failed is reported as such even if it also collided; a collision or leaving the
//   road outranks having merged (the episode continues after the merge, so a later crash counts).
//   A run that ends because the ego drove past the map's edge (termination kLeftMap: a lane that
//   the recorded area cuts at full width) is judged as one that ran its whole duration.

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "simulation/trace.h"

namespace merge {

/// Settings of the metric computation. Defaults: the bounds of nuPlan's ego comfort metrics
/// (nuplan-devkit, nuplan/planning/metrics/evaluation_metrics/common/ego_*.py), the spans of
/// nuPlan's derivative windows, TTC 5 s at 0.1 s.
struct MetricsSettings {
  // Comfort bounds (nuPlan).
  double min_lon_accel_mps2 = -4.05;     ///< lowest comfortable longitudinal acceleration
  double max_lon_accel_mps2 = 2.40;      ///< highest comfortable longitudinal acceleration
  double max_abs_lat_accel_mps2 = 4.89;  ///< bound on |lateral acceleration|
  double max_abs_jerk_mps3 = 8.37;       ///< bound on |jerk| (magnitude of the jerk vector)
  double max_abs_lon_jerk_mps3 = 4.13;   ///< bound on |longitudinal jerk|
  double max_abs_yaw_rate_radps = 0.95;  ///< bound on |yaw rate|

  // Derivative windows [s]: the time spanned by the 2h + 1 samples of the Savitzky-Golay fit
  // (h = round(span / (2 dt))). Defaults are the spans of nuPlan's windows at its 0.1 s step:
  // acceleration smoothed over 8 samples (0.7 s), jerk 15 samples (1.4 s), yaw rate 5 samples
  // (0.4 s). 0 gives three-point central differences.
  double accel_window_s = 0.7;
  double jerk_window_s = 1.4;
  double yaw_rate_window_s = 0.4;
  int derivative_poly_order = 2;  ///< degree of the local polynomial (nuPlan: 2), in [1, 4]

  // Time to collision.
  double ttc_horizon_s = 5.0;  ///< projection horizon [s]
  double ttc_step_s = 0.1;     ///< projection step [s]

  /// A vehicle "braked hard because of the ego" (vehicles_braked_hard) when its acceleration was
  /// below -hard_brake_threshold_mps2 [m/s^2] while the ego was its binding leader.
  double hard_brake_threshold_mps2 = 2.0;

  /// Post-merge gaps are measured at the steps in the target lane with
  /// t - merge_time_s <= post_merge_window_s [s]; +inf measures to the end of the run.
  double post_merge_window_s = 5.0;

  /// True if the settings are usable; otherwise false, and *error (if non-null) names the field.
  bool IsValid(std::string* error) const;
};

/// How a run ended, by priority (see the file comment).
/// kPlannerCrash / kPlannerHang are never computed from a trace: run_experiment --isolate writes
/// them for a run whose child process crashed or hung (experiments/runner.h); they read back.
enum class RunOutcome {
  kMerged,
  kCollision,
  kOffRoad,
  kNotMerged,
  kPlannerError,
  kPlannerCrash,
  kPlannerHang
};

/// "merged", "collision", "off_road", "not_merged", "planner_error", "planner_crash",
/// "planner_hang".
const char* ToString(RunOutcome outcome);
/// Inverse of ToString; nullopt for any other text.
std::optional<RunOutcome> ParseRunOutcome(std::string_view text);

/// Every per-run metric. See ComputeRunMetrics for the definitions.
struct RunMetrics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  // --- Outcome ---
  RunOutcome outcome = RunOutcome::kNotMerged;
  /// outcome == kMerged and the change happened before the end of the start lane
  /// (remaining_lane_m >= 0, or not computable because the ego was never on the start lane).
  bool success = false;
  bool merged = false;              ///< some ego sample is in trace.target_lane
  bool collision = false;           ///< a collision event (or termination kCollision)
  bool at_fault_collision = false;  ///< some collision event with at_fault
  bool off_road = false;            ///< termination kOffRoad
  bool planner_error = false;       ///< termination kPlannerError or a plan call with kError
  double collision_t_s = kNaN;      ///< time of the first collision event
  std::string collision_kind;       ///< CollisionEvent::kind of the first collision; "" if none
  /// The first collision was the non-reacting log's doing (nuPlan's rule for log replay): the
  /// other vehicle was replayed, not model-driven, and it ran into the ego from behind
  /// (rear_end_by_other) or touched it while the ego stood (stopped_ego), and no collision of
  /// the run was at fault. Reported, not counted as the ego's failure (ego_failure).
  bool excused_collision = false;
  /// The run failed by the ego's doing: !success && !excused_collision. In reactive traffic a
  /// model-driven vehicle can react, so only collisions with replayed vehicles are excused there.
  bool ego_failure = false;
  /// ego[k].t - ego[0].t of the first sample k with ego[k].lane == target_lane; NaN if never.
  double merge_time_s = kNaN;
  /// p [m] on the start lane of the last start-lane sample before that first target-lane sample
  /// (the position at the change, to within one step); NaN if not merged or never on the start
  /// lane before merging.
  double merge_position_m = kNaN;
  /// start_lane_length - merge_position_m [m]: lane left at the change; negative if past its end.
  double remaining_lane_m = kNaN;
  /// (v at the merge sample - v at the first sample) / merge_time_s [m/s^2]: the ego's mean
  /// longitudinal acceleration before the merge (the time average of dv/dt); NaN if not merged
  /// or merged at the first sample.
  double mean_accel_before_merge_mps2 = kNaN;
  /// Track ids of the leader and the follower in the target lane at the merge sample
  /// (NeighborsInLane); -1 if not merged or no such vehicle.
  int merge_leader_track_id = -1;
  int merge_follower_track_id = -1;
  /// The leader at the merge was behind the ego at the first sample (its centre's offset along
  /// the ego's heading was negative): the ego let it pass and merged behind it. False if not
  /// merged, no leader, or the leader was not yet in the trace at the first sample.
  bool merged_behind_passing_vehicle = false;
  double duration_s = 0.0;  ///< ego.back().t - ego.front().t

  // --- Safety ---
  /// Min over every step and every other vehicle of TimeToCollision (metrics/safety.h) of the
  /// boxes at the samples' poses, the ego moving at v along its heading and the other at
  /// (vx, vy); +inf if no projected overlap within ttc_horizon_s. Vehicles closing from behind
  /// count too.
  double min_ttc_s = kInf;
  /// Time of the step where min_ttc_s occurred [s]; NaN when min_ttc_s is +inf.
  double min_ttc_t_s = std::numeric_limits<double>::quiet_NaN();
  /// Min over steps of the time headway max(gap, 0) / v_ego to the leader in the ego's lane
  /// (steps with v_ego > 0 and a leader); +inf if none.
  double min_thw_s = kInf;
  /// Min over steps of the bumper-to-bumper gap to the leader in the ego's lane [m] (negative
  /// when overlapping); +inf if there never was a leader.
  double min_gap_m = kInf;
  /// Min gap to the follower / leader in the target lane over the post-merge window [m]; NaN if
  /// not merged, +inf if merged but no such vehicle was present.
  double post_merge_min_gap_follower_m = kNaN;
  double post_merge_min_gap_leader_m = kNaN;

  // --- Comfort (NaN if fewer than 3 samples) ---
  double min_lon_accel_mps2 = kNaN;
  double max_lon_accel_mps2 = kNaN;
  double max_abs_lon_accel_mps2 = kNaN;
  double max_abs_lat_accel_mps2 = kNaN;
  double max_abs_jerk_mps3 = kNaN;
  double max_abs_lon_jerk_mps3 = kNaN;
  double rms_jerk_mps3 = kNaN;  ///< sqrt(mean over samples of jerk^2)
  double max_abs_yaw_rate_radps = kNaN;
  /// Every comfort quantity within MetricsSettings' bounds (false if they are NaN).
  bool comfortable = false;

  // --- Efficiency (over all samples) ---
  double mean_speed_mps = kNaN;
  double speed_rms_error_mps = kNaN;  ///< sqrt(mean (v - trace.v_des)^2)

  // --- Reactive traffic (simulation/traffic_model.h; from the trace's model-driven vehicles) ---
  std::string traffic = "replay";  ///< trace.traffic: replay, reactive or hybrid
  /// The hardest deceleration the ego imposed on its new follower [m/s^2, >= 0]: max over steps
  /// and model-driven vehicles in the target lane whose binding IDM leader was the ego
  /// (AgentSample::follows_ego: behind the merged ego, or braking for it as it cuts in) of
  /// max(0, -lon_accel) -- MOBIL's measure of disruption, measured. 0 if no such vehicle braked;
  /// NaN if the ego never merged or no vehicle was model-driven (replay).
  double max_imposed_decel_mps2 = kNaN;
  /// Distinct model-driven vehicles that at some step decelerated harder than
  /// hard_brake_threshold_mps2 while their binding IDM leader was the ego (directly because of the
  /// ego; a vehicle braking for a vehicle that braked for the ego is not counted). 0 in replay.
  int vehicles_braked_hard = 0;
  /// Distinct pairs of non-ego vehicles that overlapped (trace.traffic_collisions: at least one of
  /// them model-driven); a traffic-model defect, expected 0.
  int traffic_collisions = 0;
  /// Distinct pairs of vehicles that overlap in the recording itself during the run
  /// (trace.recorded_overlaps), in every mode, counted apart from traffic_collisions.
  int recorded_overlaps = 0;
  /// Vehicle-steps in which the traffic model's overlap guard changed a vehicle's motion
  /// (trace.traffic_guard_interventions): how often IDM/MOBIL alone would have let vehicles
  /// overlap. 0 in replay.
  int traffic_guard_interventions = 0;
  /// Average displacement of the other vehicles from their records [m] (trace.
  /// displacement_sum / displacement_count: every vehicle and frame where the record has it,
  /// replayed vehicles counting 0) over the run, its first 5 s and its first 10 s. 0 in replay.
  double traffic_ade_m = 0.0;
  double traffic_ade_5s_m = 0.0;
  double traffic_ade_10s_m = 0.0;
  /// Calibrated / fitted drivers (traffic key drivers): model-driven vehicles that got a drawn
  /// driver (no usable fit), recorded lane changes started as planned, plans given up for MOBIL.
  int traffic_drawn_drivers = 0;
  int traffic_planned_changes = 0;
  int traffic_abandoned_plans = 0;

  // --- Planning calls and timing ---
  int steps = 0;               ///< planning calls (plan_calls.size())
  int sim_steps = 0;           ///< simulation steps (ego.size() - 1)
  int clamped_controls = 0;    ///< calls whose control was clamped
  /// Calls whose acceleration the simulator's lane-end check replaced by braking
  /// (simulation/lane_end_guard.h): the planner would have run off the end of its lane.
  int safety_overrides = 0;
  int plan_errors = 0;         ///< calls with status kError
  int plan_timeouts = 0;       ///< calls with status kTimeout (wall-clock: a timing column)
  int deadline_misses = 0;     ///< calls with deadline_miss (wall-clock: a timing column)
  double plan_ms_mean = kNaN;  ///< wall-clock per call [ms]; NaN without calls
  double plan_ms_p50 = kNaN;   ///< Percentile (metrics/statistics.h, type 7)
  double plan_ms_p95 = kNaN;
  double plan_ms_max = kNaN;
};

/// Per-sample derived ego kinematics (the scheme of the file comment), one entry per ego sample.
/// Empty vectors if the trace has fewer than 3 samples.
struct EgoKinematics {
  std::vector<double> t_s;
  std::vector<double> lon_accel_mps2;
  std::vector<double> lat_accel_mps2;
  std::vector<double> jerk_mps3;
  std::vector<double> lon_jerk_mps3;
  std::vector<double> yaw_rate_radps;
};

/// Throws std::invalid_argument naming the problem if the trace cannot be evaluated: no ego
/// samples, dt not positive, others.size() != ego.size(), sample times not ego[0].t + k dt (to
/// 1e-6 s), a non-finite ego or vehicle value, target_lane < 0, start_lane >= 0 with
/// start_lane_length <= 0, or termination kCollision without a collision event.
void ValidateTrace(const SimulationTrace& trace);

/// The derived ego kinematics (validates the trace and the settings; throws std::invalid_argument).
EgoKinematics ComputeEgoKinematics(const SimulationTrace& trace, const MetricsSettings& settings);

/// All metrics of one run. Throws std::invalid_argument if the settings are invalid or the trace
/// is malformed (ValidateTrace).
RunMetrics ComputeRunMetrics(const SimulationTrace& trace, const MetricsSettings& settings = {});

/// The runs.csv metric columns, name and formatted value, always in the same order (the order of
/// MetricsColumnNames()). Numbers: shortest text that reads back to the same double
/// (std::to_chars), "nan", "inf", "-inf"; integers in decimal; booleans "1"/"0"; outcome by
/// ToString; collision_kind verbatim (an identifier; the CSV writer quotes if it must).
std::vector<std::pair<std::string, std::string>> MetricsColumns(const RunMetrics& metrics);

/// The metric column names in runs.csv order.
const std::vector<std::string>& MetricsColumnNames();

/// The columns that depend on wall-clock time (plan_ms_*, deadline_misses, plan_timeouts):
/// excluded when comparing two invocations for determinism.
const std::vector<std::string>& MetricsTimingColumns();
bool IsTimingColumn(std::string_view name);

/// Reads metrics back from a runs.csv row given as column name -> text (other columns, e.g.
/// planner or seed, are ignored). Inverse of MetricsColumns: every metric column must be present
/// and parse; otherwise std::invalid_argument naming the column and the text.
RunMetrics MetricsFromColumns(const std::map<std::string, std::string>& row);

/// The number format of MetricsColumns: shortest round-trip text, "nan", "inf", "-inf".
std::string FormatMetricNumber(double value);
/// Inverse of FormatMetricNumber (any text std::from_chars reads completely, plus nan/inf/-inf);
/// nullopt if the text is not a number.
std::optional<double> ParseMetricNumber(std::string_view text);

}  // namespace merge
