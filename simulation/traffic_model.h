#pragma once
// Reactive traffic beside log replay (issue 9). The paper evaluates on replayed data and names its
// own limit (a recorded vehicle cannot react to the ego); this model lets the other vehicles
// respond to the ego:
//
//   replay    every other vehicle follows its recorded track (the simulator's default, issue 3);
//   reactive  every other vehicle starts from its recorded state at start_frame (vehicles entering
//             later from their recorded entry state) and is driven by IDM towards its leader --
//             the ego included once it is ahead in the same lane -- and by MOBIL for
//             discretionary lane changes, so a driver can make room for a merging vehicle;
//   hybrid    a vehicle replays its track until the ego's presence changes what it would do:
//             the ego, no longer where the recording has the vehicle it replaced (more than
//             `cascade_deviation` from that vehicle's recorded position, or that vehicle absent),
//             comes within `interaction_distance` of it in its lane or a neighbour lane, or
//             becomes its leader; the vehicle then switches to IDM/MOBIL from its state at that
//             moment. An ego on the recorded path changes nothing (issue 33): with the recorded
//             human as the ego, hybrid traffic is the replay, vehicle by vehicle. A replayed
//             vehicle also switches when its leader in its lane is model-driven, within the
//             interaction distance, and no longer where its recording puts it (more than
//             `cascade_deviation` away): without this cascade a replayed follower runs into a
//             model-driven leader that slowed down for the ego. The cascade only runs upstream (to
//             followers), so vehicles far ahead of the ego keep replaying. For a leader in the
//             vehicle's own lane (the ego or a model-driven vehicle) the distance is extended to
//             IDM's desired gap s*(v, v_lead) when that is longer: a switch inside s* would begin
//             with an emergency braking (a fast vehicle closing in on a slow leader), which no
//             driver who saw the leader coming would need.
//
// The model, per simulation step (the recording's frame period), from the state at step k to k+1
// (the ego and the traffic move simultaneously):
//  1. Lane membership. Every vehicle is a member of the lane its centre is in; a model-driven
//     vehicle changing lanes is a member of the target lane from the manoeuvre's start and of the
//     old lane while its rectangle still reaches `lane_overlap` into it; a replayed vehicle
//     or the ego whose rectangle reaches more than `lane_overlap` into a neighbour lane is a member
//     of that lane too, and so is the ego when its lateral motion would make it reach there
//     within `cut_in_anticipation` (a driver reacts to a car that starts to cut in). Members are
//     kept per lane sorted by arc length (Lane p); leaders and followers are found by binary
//     search.
//  2. Longitudinal: IDM (models/idm.h, clipped desired gap) towards the nearest member ahead in
//     each lane the vehicle is a member of, the minimum taken; on a lane that ends beside a lane
//     that continues (an on-ramp's acceleration lane) also towards a virtual stopped obstacle at
//     the merge deadline (the end of the change-allowed interval or where the lane gets narrower
//     than a car, whichever comes first), and (issue 22, key yielding) towards the nearest merger
//     on an adjacent acceleration lane that signals, when the driver yields to it
//     (models/yielding.h: zipper merging). The result is clamped to [-max_decel, a_max].
//     AgentSample::follows_ego is set when the binding term was the ego.
//  3. Lane changes: MOBIL (models/mobil.h) every `decision_period` per vehicle (staggered by track
//     id), towards each neighbour lane into which a change is allowed, never into a hard shoulder
//     or a lane that ends (the on-ramp). Safety a~_n >= -b_safe, our additions: the driver's own
//     a~_c >= -b_safe and bumper gaps >= min_change_gap to the new leader and follower. On a lane
//     that ends the change towards the continuing lane is mandatory (bias `mandatory_bias`
//     towards it plus the obstacle); elsewhere an optional keep-right bias. A driver next to an
//     on-ramp counts a vehicle on the ramp ahead of it as a leader it will soon have
//     (`anticipate_mergers`): the incentive to make room by moving left (the idea of the
//     synthetic generator's traffic, scenarios/synthetic/traffic_core.cc). Decisions are taken one
//     vehicle after the other, each new manoeuvre visible to the next decision. A manoeuvre's
//     lateral profile is the minimum-jerk quintic from the current lateral offset and speed to the
//     target lane's centre (zero lateral speed and acceleration at the end) over the driver's
//     lane_change_duration; while the vehicle's centre is still in the old lane, a manoeuvre is
//     aborted (back to the old lane's centre) if a member of the target lane comes within 1 m.
//  4. Kinematics: the paper's non-ego model (models/vehicle_models.h StepNonEgo: no reversing) in
//     the Frenet frame of the manoeuvre's target lane, p advancing at v / (1 - d kappa), heading =
//     lane heading + atan2(d', max(v, 1 m/s)). Below 1 m/s a lane change's lateral profile runs
//     at v / (1 m/s) of its pace: a car at a standstill neither slides sideways nor turns. A
//     vehicle leaves when its lane ends (the map's end).
//  5. The overlap guard (issue 33; traffic_overlaps.cc), after every vehicle has moved and the
//     replayed ones and the entries have taken their recorded samples: no model-driven vehicle
//     may overlap another vehicle (the ego aside: what happens between the ego and the traffic is
//     the ego's metrics). For each overlapping pair, an entry of this step is held back (it
//     waits for room at its entry state); else the vehicle behind (then the other) takes the
//     largest part of its step, longitudinal and lateral alike, at which it overlaps no one
//     (bisection; its speed and acceleration become those of the shortened step); a replayed
//     vehicle that would still drive into a model-driven one is handed to its model from its
//     state at the step's start. Pairs are scanned again until none is left (at most 8 rounds).
//     A vehicle replayed in every mode (off every lane, or not located where it is) cannot be
//     handed over: such an overlap remains and is counted in traffic_collisions (none on the
//     suite). Every change is counted (guard_interventions: how often IDM/MOBIL alone would have
//     let vehicles overlap). At a
//     take-over or a change of reference lane the vehicle keeps its heading on the map, so that
//     a step of length 0 leaves it exactly where and how it was.
// The state taken over from a recorded sample: lane, p, d by projection, speed along the lane and
// lateral speed from the recorded velocity. A vehicle caught mid lane change continues into the
// neighbour lane (remaining duration from its lateral speed), else it is steered back to its lane
// centre. A recorded vehicle more than 1.5 m outside every lane is replayed in every mode; so is a
// replayed vehicle that hybrid would switch (or the overlap guard hand over) while its located
// lane position is more than 1 m from where it is (a projection clamped to a lane's end).
// Vehicles entering later appear at their recorded entry state once their bumper gaps in their
// lane are at least d_min, and the gap ahead also lets them shed their speed towards the vehicle
// there at comfortable_decel (else they wait at the entry: a queue that has backed up to the
// map's start would otherwise be run into).
//
// Drivers (key drivers, issue 33). calibrated (the default): each vehicle's IDM parameters and
// reaction delay are fitted to its own recording (simulation/driver_calibration.h); its
// acceleration is the fitted model's -- the one it perceived `reaction_delay` ago unless what it
// perceives now asks for more than kEmergencyDecel -- plus the record's residual (what the fit
// does not explain), so that a vehicle whose situation is the recorded one drives as recorded;
// its recorded lane changes are its plan: each starts at its recorded time (over its recorded
// duration) once ChangeIsSafe, and after kPlanPatience of waiting, an aborted change or a lane
// the plan does not fit, MOBIL decides for the rest of the run. A driver with its residual yields
// (yielding.h) only to an ego off its record: its record already holds how it yielded to the
// recorded mergers. With record_tracking (TrafficSettings), a calibrated driver is also pulled
// towards its recorded position and speed, bounded by IDM behind its leaders, until the ego (off
// its record) becomes its leader or a merger it yields to; a driver taken over while its record
// is in a planned change continues that change, and a planned change whose driver, new leader
// and new follower are all on their records is the recorded one and starts without
// ChangeIsSafe's margins. fitted: the same without the residual. drawn: parameters drawn per
// vehicle from the settings' distributions with a generator seeded by (traffic seed, track id)
// alone -- a vehicle gets the same driver whatever the mode, the planner or the other vehicles
// (paired comparisons), and the runs of an experiment differ the way drivers do; desired speed =
// the vehicle's recorded mean speed (over its whole track) times a drawn factor; time headway and
// politeness drawn; the rest shared. A vehicle without a usable fit gets a drawn driver in every
// case (counted: drawn_drivers). Politeness, yield deceleration and MOBIL's change duration are
// always the drawn ones.
//
// Cost: O(n log n) per step for n vehicles plus a few lane projections per lane change (Lane
// *Fast tables elsewhere); see benchmarks/traffic_benchmark.cc.

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "models/idm.h"
#include "models/mobil.h"
#include "models/road.h"
#include "scenarios/traffic_settings.h"
#include "simulation/driver_calibration.h"
#include "simulation/trace.h"
#include "utilities/yaml_fields.h"

namespace merge {

/// One driver's parameters.
struct TrafficDriver {
  IdmParams idm;
  MobilParams mobil;                  ///< preferred side / bias set per decision
  double lane_change_duration = 4.5;  ///< [s]
  double desired_speed_factor = 1.0;  ///< idm.v_des / recorded mean speed
  double yield_decel = 1.5;           ///< accepted to let a merger in [m/s^2] (yielding.h)
  /// Calibrated to its recording (driver_calibration.h): idm and reaction_delay fitted, and its
  /// recorded lane changes as its plan (owned by the calibration, which outlives the model).
  bool calibrated = false;
  double reaction_delay = 0.0;  ///< [s]
  const std::vector<RecordedLaneChange>* plan = nullptr;
  /// drivers: calibrated: the fit's residual (CalibratedDriver::residual) is added to the
  /// model's acceleration; nullptr otherwise.
  const CalibratedDriver* residual = nullptr;
};

/// The driver of track `track_id` in the run with `traffic_seed`: a generator seeded by
/// std::seed_seq{seed (2 words), track_id} draws, in this order, desired_speed_factor,
/// time_headway, politeness, lane_change_duration, yield_decel. recorded_mean_speed [m/s] (clamped
/// to >= 1).
TrafficDriver DrawTrafficDriver(const TrafficSettings& settings, double recorded_mean_speed,
                                std::uint64_t traffic_seed, int track_id);

/// The calibrated driver of track `track_id`: DrawTrafficDriver's (politeness, yield_decel, the
/// duration of a change MOBIL starts: the same draws) with the fitted IDM, reaction delay and
/// lane-change plan of `fit` (which must outlive the driver), and its residual with_residual.
TrafficDriver CalibratedTrafficDriver(const TrafficSettings& settings, const CalibratedDriver& fit,
                                      double recorded_mean_speed, std::uint64_t traffic_seed,
                                      int track_id, bool with_residual);

/// Pairs of vehicles that overlap in `agents` (BoxesOverlap of their rectangles), at least one of
/// them model-driven (AgentSample::reactive): two replayed vehicles overlapping is a property of
/// the recording, not a traffic-model defect. Pairs as (smaller id, larger id).
std::vector<std::pair<int, int>> OverlappingTrafficPairs(const std::vector<AgentSample>& agents);
/// The rectangles of two vehicles overlap (BoxesOverlap, after a test of their circumcircles).
bool SamplesOverlap(const AgentSample& a, const AgentSample& b);
/// Pairs of replayed vehicles that overlap in `agents`: the recording's own overlaps.
std::vector<std::pair<int, int>> OverlappingRecordedPairs(const std::vector<AgentSample>& agents);

/// The reactive / hybrid traffic of one run. Usage (the simulator's): Start with the recorded
/// vehicles at the first frame, then one Step per simulation step with the recorded vehicles of
/// the next frame and the ego at the current step (nullptr without an ego).
class TrafficModel {
 public:
  /// `mean_speeds` maps a track id to its recorded mean speed [m/s] (a track missing from it uses
  /// its speed when it is taken over); the road and the map must outlive the model. Throws
  /// std::invalid_argument if settings are invalid or the mode is replay.
  /// With drivers: calibrated, `calibration` holds the recording's fits (nullptr: every driver
  /// drawn) and `start_frame` is the recording frame of the first step (the plans' clock).
  TrafficModel(const Road& road, double dt, const TrafficSettings& settings,
               std::uint64_t traffic_seed, const std::unordered_map<int, double>* mean_speeds,
               const DriverCalibration* calibration = nullptr, int start_frame = 0);
  ~TrafficModel();
  TrafficModel(const TrafficModel&) = delete;
  TrafficModel& operator=(const TrafficModel&) = delete;

  /// The first frame: `recorded` are the recorded vehicles there (located on the road), `ego` the
  /// ego at t = 0. Writes the vehicles at the first frame (sorted by track id) into *out.
  /// `recorded_ego` is the vehicle the ego replaced as recorded at the same frame (nullptr if
  /// absent there or without an ego): hybrid's triggers ignore an ego that is on its record.
  void Start(const std::vector<AgentSample>& recorded, const EgoSample* ego,
             std::vector<AgentSample>* out, const AgentSample* recorded_ego = nullptr);
  /// One step from the current frame to the next: `recorded_next` are the recorded vehicles of the
  /// next frame (replayed vehicles take their samples from it, new tracks enter from it), `ego`
  /// the ego at the current step, `recorded_ego` as in Start at the current step. Writes the
  /// vehicles at the next frame (sorted by track id).
  void Step(const std::vector<AgentSample>& recorded_next, const EgoSample* ego,
            std::vector<AgentSample>* out, const AgentSample* recorded_ego = nullptr);

  /// Model-driven vehicles now.
  int num_model_driven() const;
  /// The driver of a model-driven (or once model-driven) track; nullptr otherwise.
  const TrafficDriver* driver(int track_id) const;
  /// Lane changes started so far (aborted ones included) and aborted.
  int lane_changes_started() const { return lane_changes_started_; }
  int lane_changes_aborted() const { return lane_changes_aborted_; }
  /// The overlap guard so far: vehicle-steps it changed (a shortened step, a hand-over, an entry
  /// held back), replayed vehicles it handed to their model, entries it held back, and overlaps
  /// it could not resolve (summed over steps; see SeparateOverlaps).
  int guard_interventions() const { return guard_interventions_; }
  int guard_takeovers() const { return guard_takeovers_; }
  int guard_held_entries() const { return guard_held_entries_; }
  int unresolved_overlaps() const { return unresolved_overlaps_; }
  /// With drivers: calibrated, the vehicles that got a drawn driver (no usable fit).
  int drawn_drivers() const { return drawn_drivers_; }
  /// Planned (recorded) lane changes started, and plans given up for MOBIL (the recorded change
  /// was unsafe for longer than kPlanPatience, or no longer fitted the vehicle's lane).
  int planned_changes() const { return planned_changes_; }
  int abandoned_plans() const { return abandoned_plans_; }

 private:
  struct Vehicle;
  struct Entry;
  struct Neighbour;

  void EnsureDriver(Vehicle* vehicle);
  void TakeOver(Vehicle* vehicle);
  void BuildMembership(const EgoSample* ego);
  void AddEntry(int lane, double p, double v, double length, int vehicle);
  void SortLanes();
  Neighbour Ahead(int lane, double p, int self) const;
  Neighbour Behind(int lane, double p, int self) const;
  double IdmOf(int vehicle, double v, double v_lead, double gap) const;
  double Accelerate(Vehicle* vehicle);
  void Decide(Vehicle* vehicle);
  /// A calibrated driver's recorded lane changes: starts the one that is due when it is safe.
  /// Returns false when MOBIL decides instead (a drawn driver, or a plan given up).
  bool FollowPlan(Vehicle* vehicle);
  /// Whether a change of `vehicle` (index self) into `target` at `point` keeps bumper gaps of
  /// min_change_gap and asks neither the new follower nor the driver for more than b_safe.
  bool ChangeIsSafe(const Vehicle& vehicle, int self, int target, const LanePoint& point) const;
  /// Starts a lane change into `target` (MapNear's point) over T seconds.
  void StartLaneChange(Vehicle* vehicle, int target, double T);
  /// The recording frame of the current step.
  int CurrentFrame() const;
  void CheckAbort(Vehicle* vehicle);
  /// One step of the kinematics; `fraction` < 1: the overlap guard's shortened step (the vehicle
  /// covers that fraction of its distance and of its lane change's progress).
  void Integrate(Vehicle* vehicle, double fraction = 1.0);
  /// The overlap guard, after every vehicle has moved (see the class comment): shortens the step
  /// of a model-driven vehicle that would overlap another, hands a replayed vehicle that would
  /// drive into a model-driven one to its model, holds back an entry that would overlap.
  /// `before` are the vehicles before the step's motion. Returns the overlaps it could not
  /// resolve (a vehicle replayed in every mode driving into a model-driven one).
  int SeparateOverlaps(std::vector<Vehicle>* before);
  void HybridTriggers(const EgoSample* ego, const AgentSample* recorded_ego);
  /// A recorded sample within kOffLaneMargin of its lane (else replayed in every mode).
  bool NearItsLane(const AgentSample& s) const;
  /// A replayed vehicle's recorded sample that the model can take over mid-run: NearItsLane and
  /// located where it is (within kLocatedTolerance).
  bool OnItsLane(const AgentSample& s) const;
  /// The ego is not where the recording has the vehicle it replaced (hybrid's triggers).
  bool EgoOffRecord(const EgoSample* ego, const AgentSample* recorded_ego) const;
  /// The ego of this step is off its record (set by Start and Step).
  bool ego_off_record_ = false;
  /// The acceleration with which the driver lets the nearest signalling merger on an adjacent
  /// acceleration lane in (yielding.h), +inf if none; *merger: the merger's vehicle index.
  double YieldToMerger(const Vehicle& vehicle, int self, int* merger) const;
  /// A calibrated driver's acceleration `a` with the pull towards its record of this frame
  /// (TrafficSettings::record_tracking), a positive pull at most up to max(a, bound) (IDM behind
  /// its leaders without a desired speed).
  double TrackRecord(const Vehicle& vehicle, double a, double bound) const;
  /// Whether vehicle index `vehicle` (or kEgo) is within cascade_deviation of its record of this
  /// frame (replayed vehicles, and no vehicle at all, are; with record tracking off, no
  /// model-driven vehicle is: there are no records to compare with).
  bool OnRecord(int vehicle) const;
  /// The lane of the vehicle's recorded sample of this frame, -1 without one.
  int RecordLane(const Vehicle& vehicle) const;
  void Admit(const std::vector<AgentSample>& recorded);
  /// Whether a vehicle may enter at its recorded entry state: bumper gaps >= d_min in its lane
  /// and, ahead, room to shed its speed at comfortable_decel (model_only: only model-driven
  /// vehicles count).
  bool RoomAtEntry(const Vehicle& vehicle, bool model_only) const;
  /// The vehicles now into *out; samples_current: the model-driven vehicles' samples are already
  /// those of their state (SeparateOverlaps wrote them).
  void Emit(std::vector<AgentSample>* out, bool samples_current = false);
  AgentSample SampleOf(const Vehicle& vehicle) const;
  bool Reaches(int lane, double p, double d, double extent, Side side) const;
  /// Arc-length offset [m] from `lane` at p to the neighbour lane `other` (cached table).
  double Offset(int lane, double p, int other) const;
  /// Road::MapToLane by a local search (ProjectNear) around the cached offset.
  LanePoint MapNear(int lane, double p, double d, int other) const;
  /// A vehicle changing lanes still reaches into the lane it leaves (member of it, attends to it).
  bool InOldLane(const Vehicle& vehicle) const;

  const Road& road_;
  double dt_;
  TrafficSettings settings_;
  std::uint64_t seed_;
  const std::unordered_map<int, double>* mean_speeds_;
  const DriverCalibration* calibration_;
  int start_frame_;
  IdmParams generic_idm_;  // for replayed vehicles and the ego as followers in MOBIL

  // Per lane: whether it is a dead end beside a continuing lane, towards which side, and the
  // merge deadline [m along it].
  struct LaneInfo {
    bool dead_end = false;
    Side to_continuation = Side::kLeft;
    double deadline = 0.0;
    bool shoulder = false;
  };
  std::vector<LaneInfo> lane_info_;
  mutable std::vector<std::vector<double>> offsets_;   // Offset's tables per (lane, other)

  std::vector<Vehicle> vehicles_;
  std::unordered_map<int, int> index_of_track_;         // track id -> vehicles_ index
  std::unordered_map<int, AgentSample> recorded_now_;   // recorded samples of the current frame
  std::vector<std::vector<Entry>> lanes_;               // members per lane, sorted by p
  std::vector<int> ego_lanes_;                          // lanes the ego is a member of
  double ego_d_ = 0.0, ego_dtheta_ = 0.0;               // the ego's offset and heading offset
  double t_ = 0.0;
  int lane_changes_started_ = 0;
  int lane_changes_aborted_ = 0;
  std::vector<Vehicle> before_motion_;  // the vehicles before a step's motion (the guard's)
  int guard_interventions_ = 0;
  int guard_takeovers_ = 0;
  int guard_held_entries_ = 0;
  int unresolved_overlaps_ = 0;
  int drawn_drivers_ = 0;
  int planned_changes_ = 0;
  int abandoned_plans_ = 0;
};

}  // namespace merge
