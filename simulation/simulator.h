#pragma once
// The closed-loop simulator (issue 3): a scenario's recording with the human merging vehicle
// replaced by the ego, the other vehicles replayed from their recorded tracks (linear
// interpolation between frames) or driven by the reactive / hybrid traffic model (issue 9,
// simulation/traffic_model.h), stepped at the recording's frame period; every control period a
// controller (the planner, wrapped by the runner) is called with an Observation and its control is
// held (zero-order hold). The ego is integrated with the paper's Frenet model (models/
// vehicle_models.h). Collisions are checked at every step on the oriented rectangles.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <unordered_map>

#include "models/road.h"
#include "recordings/exid/exid_recording.h"
#include "scenarios/scenario.h"
#include "simulation/driver_calibration.h"
#include "simulation/lane_end_guard.h"
#include "simulation/observation.h"
#include "simulation/trace.h"
#include "simulation/traffic_model.h"

namespace merge {

/// The paper's observation noise covariance R = diag(position, velocity, heading) variances, each
/// applied independently to both components of the measured vector (paper default
/// diag(0.01, 0.01, 0)). A noisy heading vector is renormalised.
struct ObservationNoise {
  double position_variance = 0.01;  ///< [m^2]
  double velocity_variance = 0.01;  ///< [(m/s)^2]
  double heading_variance = 0.0;    ///< [-] on the unit heading vector's components
};

struct SimulationSettings {
  double control_period = 1.0;   ///< [s] between planning calls (zero-order hold)
  double sensing_range = 200.0;  ///< [m] centre-to-centre distance for a vehicle to be observed
  ObservationNoise noise;
  VehicleLimits limits;
  double v_des = 27.8;           ///< reference speed written into the trace [m/s]
  /// The `human` reference row: the ego follows the replaced vehicle's recorded track instead of
  /// a controller (its lane, p, d by projection), through the same collision checks and trace.
  bool replay_recorded_ego = false;
  /// End the run at the first collision / when the ego leaves the road (issue 3: yes).
  bool stop_at_collision = true;
  bool stop_off_road = true;
  /// The last-resort check of simulation/lane_end_guard.h: a control that cannot stop before the
  /// end of a lane the ego is not leaving is replaced by the braking that can
  /// (PlanCall::safety_override). Off: the control is held as returned (and clamped).
  bool lane_end_guard = true;
  LaneEndGuardParams lane_end_guard_params;
  /// The other vehicles: replay (default), reactive or hybrid (simulation/traffic_model.h). A
  /// scenario's `traffic` mapping (ScenarioSpec::traffic) is applied on top of this.
  TrafficSettings traffic;
  /// Seed of the traffic model's drivers: TrafficSeed(experiment seed, scenario, run)
  /// (utilities/seeds.h), the same for every planner (paired runs). Unused in replay mode.
  std::uint64_t traffic_seed = 0;
  /// Run the traffic alone: no ego and no controller; the replaced human's track is one of the
  /// traffic's vehicles (replayed, or model-driven in reactive / hybrid mode). The trace's ego
  /// samples then carry only their time (lane -1, SimulationTrace::ego_present false).
  bool ego_absent = false;
};

/// The recordings that scenarios are built from, read once while consecutive scenarios use the
/// same one (a suite's scenarios come in recording order; a recording of a dense location is
/// hundreds of megabytes). Holds the last recording read.
class RecordingCache {
 public:
  std::shared_ptr<const Recording> Get(const RecordingFiles& files);
  /// The calibrated drivers of the recording (LoadOrCalibrateDrivers: from its cache file, else
  /// fitted), kept while consecutive scenarios use the same recording.
  std::shared_ptr<const DriverCalibration> Calibration(const RecordingFiles& files,
                                                       const std::filesystem::path& map,
                                                       const Road& road);

 private:
  std::filesystem::path tracks_;
  std::shared_ptr<const Recording> recording_;
  std::filesystem::path calibrated_tracks_;
  std::shared_ptr<const DriverCalibration> calibration_;
};

/// A scenario loaded once and shared read-only by all its runs. It keeps what the runs need
/// (the road, the located replay, the recorded ego), not the recording.
class LoadedScenario {
 public:
  LoadedScenario() = default;
  /// Loads the map and recording named by `spec` and resolves the ego track and the target lane.
  /// Throws std::runtime_error naming the file and what is wrong (missing ego track, the ego
  /// track absent at start_frame, target lanelet not in the map, ...).
  static std::shared_ptr<const LoadedScenario> Load(const ScenarioSpec& spec);
  /// As Load, taking the recording from `cache`.
  static std::shared_ptr<const LoadedScenario> Load(const ScenarioSpec& spec,
                                                    RecordingCache* cache);
  /// As Load, for runs in `traffic` (the experiment's, before the scenario's override): when the
  /// effective traffic is model-driven with calibrated drivers (TrafficSettings::
  /// NeedsCalibration), the recording's driver calibration comes with the scenario.
  static std::shared_ptr<const LoadedScenario> Load(const ScenarioSpec& spec, RecordingCache* cache,
                                                    const TrafficSettings& traffic);

  const ScenarioSpec& spec() const { return spec_; }
  const Road& road() const { return road_; }
  int target_lane() const { return target_lane_; }
  int start_lane() const { return start_lane_; }
  double frame_period() const { return 1.0 / frame_rate_; }
  /// The ego's initial state (by projection of the ego track at start_frame).
  const EgoState& initial_ego_state() const { return initial_ego_; }
  double ego_length() const { return ego_length_; }
  double ego_width() const { return ego_width_; }

  /// The replayed vehicles (every track but the ego's) at each simulated frame, located on the
  /// road once at load: replay()[k] is frame start_frame + k. Replay is exact at the recording's
  /// frame period, which is also the simulation step, so no interpolation is needed.
  const std::vector<std::vector<AgentSample>>& replay() const { return replay_; }

  /// The replaced human vehicle at each simulated frame (for the `human` reference row).
  struct RecordedEgo {
    bool present = false;
    EgoState state;                ///< projected on the lane of its recorded lanelet
    double heading = 0.0;          ///< [rad]
    double x = 0.0, y = 0.0;       ///< [m]
    double lon_acceleration = 0.0; ///< [m/s^2]
    AgentSample agent;             ///< the same vehicle as a traffic sample (for ego_absent)
  };
  const std::vector<RecordedEgo>& recorded_ego() const { return recorded_ego_; }

  /// Mean recorded speed [m/s] of every track over its whole track (the traffic model's desired
  /// speeds are drawn around it).
  const std::unordered_map<int, double>& track_mean_speed() const { return track_mean_speed_; }

  /// The drivers calibrated to the recording (nullptr unless loaded for calibrated traffic).
  const DriverCalibration* calibration() const { return calibration_.get(); }
  std::shared_ptr<const DriverCalibration> shared_calibration() const { return calibration_; }

  /// Pairs of replayed vehicles that overlap in the recording itself (each pair at its first
  /// contact, t = frames since the start frame x the frame period): a property of the recording,
  /// reported in every mode as trace.recorded_overlaps up to the run's end.
  const std::vector<TrafficCollisionEvent>& recorded_overlaps() const { return recorded_overlaps_; }

 private:
  ScenarioSpec spec_;
  Road road_;
  double frame_rate_ = 25.0;
  int target_lane_ = -1;
  int start_lane_ = -1;
  EgoState initial_ego_;
  double ego_length_ = 4.5;
  double ego_width_ = 2.0;
  std::vector<std::vector<AgentSample>> replay_;
  std::vector<RecordedEgo> recorded_ego_;
  std::unordered_map<int, double> track_mean_speed_;
  std::vector<TrafficCollisionEvent> recorded_overlaps_;
  std::shared_ptr<const DriverCalibration> calibration_;
  friend class LoadedScenarioBuilder;
};

/// What the controller returns for one planning call: the control to hold, and the call's record
/// (timing, status, stats) to store in the trace. A record with status kError ends the run as
/// planner_error without integrating the control.
struct ControlDecision {
  EgoControl control;
  PlanCall record;
};
using Controller = std::function<ControlDecision(const Observation&)>;

/// One closed-loop episode stepped from outside, frame by frame (RunClosedLoop drives it with a
/// Controller; the Python environment, issue 21, one control period per env step). At every
/// planning call -- AwaitsControl() -- Observe() gives the call's observation and Apply() holds
/// the decision's control; StepFrame() advances one frame otherwise. The same scenario, settings
/// and seeds give the same trace whoever drives it.
class ClosedLoopSimulation {
 public:
  /// Starts the episode at the scenario's start frame. `scenario` must outlive this object.
  ClosedLoopSimulation(const LoadedScenario& scenario, const SimulationSettings& settings,
                       std::uint64_t observation_seed);

  /// The run has ended: its duration, a collision, off the road, a planner error, the recorded
  /// track's end (trace().termination says which).
  bool done() const { return done_; }
  /// A planning call is due before the next frame (Observe, then Apply).
  bool AwaitsControl() const;
  /// The observation of the planning call due now. Throws std::logic_error if none is due.
  Observation Observe();
  /// The observation a planning call would get at the current frame, due or not (the Python
  /// environment's final observation); the same noise as Observe() at that frame.
  Observation ObservationNow();
  /// Holds `decision.control` from now on (clamped to the limits, then the lane-end guard) and
  /// records the call; a kError record or a non-finite control ends the run as planner_error.
  /// Throws std::logic_error if no call is due.
  void Apply(const ControlDecision& decision);
  /// Advances one frame. Throws std::logic_error when done or a call is due.
  void StepFrame();
  /// Advances frames until the next planning call or the end of the run.
  void AdvanceToNextCall();

  double time() const { return k_ * dt_; }
  int frame() const { return k_; }  ///< frames since the start frame
  const EgoState& ego_state() const { return ego_; }
  const EgoControl& held_control() const { return hold_; }
  const SimulationTrace& trace() const { return trace_; }
  /// Moves the trace out; the simulation is unusable afterwards.
  SimulationTrace TakeTrace() { done_ = true; return std::move(trace_); }
  const LoadedScenario& scenario() const { return *scenario_; }
  /// The traffic settings in effect (the settings' with the scenario's override).
  const TrafficSettings& traffic() const { return traffic_; }

 private:
  EgoSample SampleOf(double t, const EgoState& state, const EgoControl& control) const;
  EgoSample RecordedSample(double t, const LoadedScenario::RecordedEgo& recorded) const;
  EgoSample AbsentSample(double t) const;
  const std::vector<AgentSample>& RecordedAt(int k);
  /// The replaced human's recorded sample at frame k (nullptr without an ego or when absent).
  const AgentSample* RecordedHumanAt(int k) const;
  void CheckTraffic(double t);

  const LoadedScenario* scenario_;
  SimulationSettings settings_;
  TrafficSettings traffic_;
  std::uint64_t observation_seed_;
  double dt_;
  int frames_;
  double length_;
  double width_;
  bool with_ego_;
  EgoState ego_;
  EgoControl hold_;
  SimulationTrace trace_;
  std::vector<AgentSample> recorded_buffer_;
  std::optional<TrafficModel> model_;
  std::vector<AgentSample> agents_;
  std::set<std::pair<int, int>> colliding_pairs_;
  std::size_t recorded_overlaps_reported_ = 0;  // scenario_->recorded_overlaps() in the trace
  int steps_per_call_ = 1;
  std::vector<double> stop_station_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  int k_ = 0;
  int applied_frame_ = -1;  // the frame whose planning call has been applied
  bool done_ = false;
};

/// Runs one closed-loop episode from the scenario's start frame for its duration, or until a
/// collision / leaving the road / a planner error. Observation noise comes only from
/// `observation_seed`, the traffic model's drivers only from settings.traffic_seed. Controls are
/// clamped to settings.limits (a clamp is flagged in the record). In reactive / hybrid mode every
/// step also records pairs of overlapping non-ego vehicles (trace.traffic_collisions; the run goes
/// on). The effective traffic settings are settings.traffic with the scenario's override.
SimulationTrace RunClosedLoop(const LoadedScenario& scenario, const SimulationSettings& settings,
                              const Controller& controller, std::uint64_t observation_seed);

/// The ego's first contact with `other` at time t [s], classified nuPlan-style from the ego's
/// motion and the relative geometry: "stopped_ego" (the ego stood, |v| < 0.05 m/s: not at
/// fault), "ego_front" (the other ahead of it: at fault), "rear_end_by_other" (behind it),
/// "lateral_ego_lane_change" (a side contact towards where the ego steers: at fault),
/// "lateral_by_other". Records whether the other was replayed and the ego's speed.
CollisionEvent ClassifyCollision(double t, const AgentSample& other, const EgoSample& ego);

}  // namespace merge
