#pragma once
// The record of one closed-loop run, from which every metric is computed the same way for every
// planner (metrics/). One EgoSample per simulation step (the recording's frame period), one
// PlanCall per planning call, the other vehicles at every step.

#include <cstdint>
#include <array>
#include <map>
#include <string>
#include <vector>

namespace merge {

/// The ego at one simulation step (after integrating that step).
struct EgoSample {
  double t = 0.0;        ///< since scenario start [s]
  double x = 0.0;        ///< [m]
  double y = 0.0;        ///< [m]
  double heading = 0.0;  ///< yaw [rad]
  double v = 0.0;        ///< longitudinal speed [m/s]
  double a = 0.0;        ///< applied (clamped) acceleration [m/s^2]
  double dtheta = 0.0;   ///< applied (clamped) heading offset [rad]
  int lane = -1;         ///< lane index
  double p = 0.0;        ///< [m] along `lane`
  double d = 0.0;        ///< [m] from its centreline, left positive
  double length = 4.5;   ///< [m]
  double width = 2.0;    ///< [m]
};

/// Another vehicle at one simulation step (ground truth, not the noisy measurement).
struct AgentSample {
  int track_id = -1;
  double x = 0.0, y = 0.0, heading = 0.0;  ///< [m], [rad]
  double vx = 0.0, vy = 0.0;               ///< [m/s]
  double ax = 0.0, ay = 0.0;               ///< [m/s^2]
  double length = 0.0, width = 0.0;        ///< [m]
  int lane = -1;                           ///< lane index by projection, -1 if off every lane
  double p = 0.0;                          ///< [m] along `lane`
  double d = 0.0;                          ///< [m]
  bool reactive = false;                   ///< driven by a model rather than replayed
  double lon_accel = 0.0;                  ///< acceleration along the heading [m/s^2]: the
                                           ///< recording's lonAcceleration, or the model's
  /// The traffic model's binding leader at this step was the ego (reactive vehicles only).
  bool follows_ego = false;
};

enum class PlanCallStatus { kOk, kTimeout, kError };

/// One planning call.
struct PlanCall {
  double t = 0.0;             ///< simulation time of the call [s]
  double plan_ms = 0.0;       ///< wall-clock duration of the call [ms]
  double budget_ms = 0.0;     ///< the budget it was given [ms]
  PlanCallStatus status = PlanCallStatus::kOk;
  bool deadline_miss = false; ///< plan_ms > budget_ms
  bool clamped = false;       ///< the returned control was outside the vehicle limits
  /// The simulator's lane-end check replaced the acceleration (simulation/lane_end_guard.h).
  bool safety_override = false;
  double requested_a = 0.0, requested_dtheta = 0.0;  ///< as returned by the planner
  std::map<std::string, double> stats;  ///< planner diagnostics (tree size, episodes, ...)
  std::string message;                  ///< error text for kError
  /// The planner's predicted ego trajectory, where it gives one: {t after the call [s], x, y}.
  std::vector<std::array<double, 3>> predicted;
};

/// How a run ended.
/// kLeftMap: the ego drove past the end of a lane that ends at the edge of the map at full width
/// (the road goes on beyond the recorded area; a lane that ends in a taper is kOffRoad). The run
/// ends there as it would at the scenario's end.
enum class TerminationReason { kDuration, kCollision, kOffRoad, kPlannerError, kLeftMap };
const char* ToString(TerminationReason reason);

struct CollisionEvent {
  double t = 0.0;
  int track_id = -1;
  bool at_fault = false;  ///< ego hit a vehicle ahead, or laterally while changing lanes
  /// "stopped_ego", "rear_end_by_other", "ego_front", "lateral_ego_lane_change",
  /// "lateral_by_other" (simulation/simulator.cc, Classify)
  std::string kind;
  /// The other vehicle was replayed (not model-driven) at the contact: it could not react.
  bool other_replayed = false;
  double ego_speed_mps = 0.0;  ///< the ego's speed at the contact [m/s]
};

/// Two non-ego vehicles overlapping (reactive / hybrid traffic; simulation/traffic_model.h), at
/// the first step of their contact. track_a < track_b.
struct TrafficCollisionEvent {
  double t = 0.0;
  int track_a = -1;
  int track_b = -1;
};

struct SimulationTrace {
  std::string scenario;
  double dt = 0.04;                          ///< simulation step [s]
  int target_lane = -1;
  int start_lane = -1;                       ///< the merge lane the ego starts on
  double start_lane_length = 0.0;            ///< its length [m]
  double v_des = 27.8;                       ///< reference speed for efficiency metrics [m/s]
  std::vector<EgoSample> ego;                ///< ego[0] is the initial state at t = 0
  std::vector<std::vector<AgentSample>> others;  ///< others[k]: vehicles present at ego[k].t
  std::vector<PlanCall> plan_calls;
  std::vector<CollisionEvent> collisions;    ///< the first collision ends the run
  TerminationReason termination = TerminationReason::kDuration;
  std::string error_message;                 ///< for kPlannerError
  /// Traffic mode of the run: "replay", "reactive" or "hybrid" (simulation/traffic_model.h).
  std::string traffic = "replay";
  /// False for a run without an ego (SimulationSettings::ego_absent): the ego samples then carry
  /// only their time (lane -1) and no ego metric is meaningful.
  bool ego_present = true;
  /// Each pair of non-ego vehicles that overlapped, at least one of them model-driven (the
  /// first contact per pair; the run goes on).
  std::vector<TrafficCollisionEvent> traffic_collisions;
  /// Each pair of vehicles (the ego's replaced human aside) that overlap in the recording itself
  /// up to the run's end, at their first contact (LoadedScenario::recorded_overlaps; in every
  /// mode): counted apart from traffic_collisions, never a traffic-model defect.
  std::vector<TrafficCollisionEvent> recorded_overlaps;
  /// Vehicle-steps in which the traffic model's overlap guard changed a vehicle's motion (a
  /// shortened step, a replayed vehicle handed to its model, an entry held back;
  /// TrafficModel::SeparateOverlaps). 0 in replay.
  int traffic_guard_interventions = 0;
  /// With calibrated or fitted drivers: the model-driven vehicles that got a drawn driver (no
  /// usable fit), the recorded lane changes started as planned, and plans given up for MOBIL.
  int traffic_drawn_drivers = 0;
  int traffic_planned_changes = 0;
  int traffic_abandoned_plans = 0;
  /// How far the other vehicles are from their records [m]: the sum of the distances between
  /// each vehicle and its recorded position at the same frame, over every vehicle and frame
  /// where both exist (replayed vehicles count with 0), and the number of such vehicle-frames;
  /// over the whole run, its first 5 s and its first 10 s. ADE = sum / count (0 in replay).
  std::array<double, 3> displacement_sum{};
  std::array<long, 3> displacement_count{};
};

}  // namespace merge
