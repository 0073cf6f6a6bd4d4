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
//   hybrid    a vehicle replays its track until the ego comes within `interaction_distance` of
//             it in its lane or a neighbour lane, then switches to IDM/MOBIL from its state at
//             that moment. A replayed vehicle also switches when its leader in its lane is
//             model-driven, within the interaction distance, and no longer where its recording
//             puts it (more than `cascade_deviation` away): without this cascade a replayed
//             follower runs into a model-driven leader that slowed down for the ego. The cascade
//             only runs upstream (to followers), so vehicles far ahead of the ego keep replaying.
//             For a leader in the vehicle's own lane (the ego or a model-driven vehicle) the
//             distance is extended to IDM's desired gap s*(v, v_lead) when that is longer: a switch
//             inside s* would begin with an emergency braking (a fast vehicle closing in on a slow
//             leader), which no driver who saw the leader coming would need.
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
//     (scenarios/yielding.h: zipper merging). The result is clamped to [-max_decel, a_max].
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
//     lane heading + atan2(d', max(v, 1 m/s)). A vehicle leaves when its lane ends (the map's end).
// The state taken over from a recorded sample: lane, p, d by projection, speed along the lane and
// lateral speed from the recorded velocity. A vehicle caught mid lane change continues into the
// neighbour lane (remaining duration from its lateral speed), else it is steered back to its lane
// centre. A recorded vehicle more than 1.5 m outside every lane is replayed in every mode.
// Vehicles entering later appear at their recorded entry state once their bumper gaps in their
// lane are at least d_min, and the gap ahead also lets them shed their speed towards the vehicle
// there at comfortable_decel (else they wait at the entry: a queue that has backed up to the
// map's start would otherwise be run into).
//
// Driver parameters are drawn per vehicle from the settings' distributions with a generator seeded
// by (traffic seed, track id) alone: a vehicle gets the same driver whatever the mode, the planner
// or the other vehicles (paired comparisons), and the runs of an experiment differ the way
// drivers do. Desired speed = the vehicle's recorded mean speed (over its whole track) times a
// drawn factor; time headway and politeness drawn; the rest shared.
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
#include "scenarios/trace.h"
#include "utilities/yaml_fields.h"
#include "scenarios/yielding.h"

namespace merge {

enum class TrafficMode { kReplay, kReactive, kHybrid };

/// "replay", "reactive", "hybrid".
const char* ToString(TrafficMode mode);
/// Inverse of ToString; nullopt for any other text.
std::optional<TrafficMode> ParseTrafficMode(std::string_view text);
/// The YAML name table of TrafficMode.
const std::vector<yaml::EnumName<TrafficMode>>& TrafficModeNames();

/// A normal distribution clamped to [min, max] (a draw outside is moved onto the bound). Sampled
/// portably (Box-Muller on the generator's bits, scenarios/synthetic/sampling.h), so the same seed
/// gives the same drivers with every standard library.
struct ClampedNormalDistribution {
  double mean = 0.0;
  double sd = 0.0;   ///< >= 0; 0 always gives mean
  double min = 0.0;  ///< <= mean
  double max = 0.0;  ///< >= mean

  double Sample(std::mt19937_64& rng) const;
  /// Finite values, sd >= 0, min <= mean <= max; else false with *error naming the field.
  bool IsValid(std::string* error = nullptr) const;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("mean", &mean);
    a->Visit("sd", &sd, yaml::NonNegative());
    a->Visit("min", &min);
    a->Visit("max", &max);
  }
};

/// The traffic of an experiment (config key `traffic`), overridable per scenario (the scenario
/// file's `traffic` mapping, applied on top: ApplyTrafficOverride). YAML keys carry their units.
struct TrafficSettings {
  TrafficMode mode = TrafficMode::kReplay;  ///< key mode: replay, reactive, hybrid
  /// Hybrid: the ego within this centre distance in the vehicle's lane or a neighbour lane
  /// switches it to the model [m], key interaction_distance_m.
  double interaction_distance = 50.0;
  /// Hybrid cascade: a model-driven leader further than this from its recorded position [m]
  /// switches its replayed follower within interaction_distance, key cascade_deviation_m.
  double cascade_deviation = 1.0;

  // ---- Per-vehicle distributions (drawn from the run's traffic seed and the track id).
  /// IDM desired speed / the vehicle's recorded mean speed [-], key desired_speed_factor.
  ClampedNormalDistribution desired_speed_factor{1.0, 0.05, 0.85, 1.2};
  /// IDM time headway tau [s], key time_headway_s (Treiber's typical 1.0-1.5 s, wider spread).
  ClampedNormalDistribution time_headway{1.2, 0.3, 0.6, 2.2};
  /// MOBIL politeness p [-], key politeness (realistic range 0...0.5 per Treiber).
  ClampedNormalDistribution politeness{0.3, 0.15, 0.0, 1.0};
  /// Duration of a lane change's lateral profile [s], key lane_change_duration_s.
  ClampedNormalDistribution lane_change_duration{4.5, 0.75, 3.0, 6.5};

  // ---- IDM shared by every driver (Treiber & Kesting, "Traffic Flow Dynamics", typical values).
  double a_max = 1.4;              ///< maximal acceleration [m/s^2], key a_max_mps2
  /// b [m/s^2] (IdmParams::a_min = -b), key comfortable_decel_mps2.
  double comfortable_decel = 2.0;
  double d_min = 2.0;              ///< standstill gap [m], key d_min_m
  double delta = 4.0;              ///< acceleration exponent [-], key delta
  /// Physical braking limit of every vehicle [m/s^2], key max_decel_mps2: IDM's demand is
  /// clamped to -max_decel.
  double max_decel = 8.0;

  // ---- MOBIL (Kesting, Treiber, Helbing 2007; typical values).
  double b_safe = 4.0;            ///< [m/s^2], key b_safe_mps2
  double threshold = 0.2;         ///< switching threshold [m/s^2], key threshold_mps2
  /// Bias to the right, 0: symmetric rule [m/s^2], key keep_right_bias_mps2.
  double keep_right_bias = 0.2;
  double mandatory_bias = 1.0;    ///< bias towards the continuing lane from a lane that ends
                                  ///< [m/s^2], key mandatory_bias_mps2
  /// Bumper gap to the new leader and follower [m], key min_change_gap_m.
  double min_change_gap = 2.0;
  /// [s] between a driver's MOBIL evaluations, key decision_period_s.
  double decision_period = 1.0;
  /// No new change this soon after the last one ended [s], key min_time_between_changes_s.
  double min_time_between_changes = 4.0;
  bool anticipate_mergers = true;  ///< key anticipate_mergers

  // ---- Perception.
  /// Reach into a lane that makes a member of it [m], key lane_overlap_m.
  double lane_overlap = 0.3;
  double cut_in_anticipation = 1.0;  ///< [s], key cut_in_anticipation_s
  /// A lane is usable while at least this wide [m] (the end of an on-ramp's taper), key
  /// usable_lane_width_m.
  double usable_lane_width = 2.3;

  // ---- Yielding to mergers (scenarios/yielding.h; issue 22).
  bool yielding = true;  ///< key yielding
  /// The deceleration a driver accepts to let a signalling merger in [m/s^2], drawn per driver,
  /// key yield_decel_mps2.
  ClampedNormalDistribution yield_decel{1.5, 0.5, 0.5, 3.0};
  YieldingSettings yielding_params;  ///< keys yield_range_m ... zipper_zone_m

  /// The IDM of a driver with the given desired speed [m/s] and headway [s].
  IdmParams Idm(double v_des, double tau) const;
  /// True if every field is usable; otherwise false with *error naming the key.
  bool IsValid(std::string* error = nullptr) const;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->VisitEnum("mode", &mode, TrafficModeNames());
    a->Visit("interaction_distance_m", &interaction_distance, yaml::Positive());
    a->Visit("cascade_deviation_m", &cascade_deviation, yaml::Positive());
    a->Visit("desired_speed_factor", &desired_speed_factor);
    a->Visit("time_headway_s", &time_headway);
    a->Visit("politeness", &politeness);
    a->Visit("lane_change_duration_s", &lane_change_duration);
    a->Visit("a_max_mps2", &a_max, yaml::Positive());
    a->Visit("comfortable_decel_mps2", &comfortable_decel, yaml::Positive());
    a->Visit("d_min_m", &d_min, yaml::NonNegative());
    a->Visit("delta", &delta, yaml::Positive());
    a->Visit("max_decel_mps2", &max_decel, yaml::Positive());
    a->Visit("b_safe_mps2", &b_safe, yaml::Positive());
    a->Visit("threshold_mps2", &threshold, yaml::NonNegative());
    a->Visit("keep_right_bias_mps2", &keep_right_bias, yaml::NonNegative());
    a->Visit("mandatory_bias_mps2", &mandatory_bias, yaml::NonNegative());
    a->Visit("min_change_gap_m", &min_change_gap, yaml::NonNegative());
    a->Visit("decision_period_s", &decision_period, yaml::Positive());
    a->Visit("min_time_between_changes_s", &min_time_between_changes, yaml::NonNegative());
    a->Visit("anticipate_mergers", &anticipate_mergers);
    a->Visit("lane_overlap_m", &lane_overlap, yaml::NonNegative());
    a->Visit("cut_in_anticipation_s", &cut_in_anticipation, yaml::NonNegative());
    a->Visit("usable_lane_width_m", &usable_lane_width, yaml::Positive());
    a->Visit("yielding", &yielding);
    a->Visit("yield_decel_mps2", &yield_decel);
    yielding_params.SerializeFields(a);
  }
};

/// `base` with the keys of `override_node` (a scenario's `traffic` mapping; absent: no change)
/// read on top, strictly. Throws yaml::YamlError naming the file, line and key for an unknown key
/// or a bad value, or when the result fails IsValid.
TrafficSettings ApplyTrafficOverride(const TrafficSettings& base,
                                     const yaml::RawNode& override_node);

/// One driver's parameters.
struct TrafficDriver {
  IdmParams idm;
  MobilParams mobil;                  ///< preferred side / bias set per decision
  double lane_change_duration = 4.5;  ///< [s]
  double desired_speed_factor = 1.0;  ///< the drawn factor (idm.v_des / recorded mean speed)
  double yield_decel = 1.5;           ///< accepted to let a merger in [m/s^2] (yielding.h)
};

/// The driver of track `track_id` in the run with `traffic_seed`: a generator seeded by
/// std::seed_seq{seed (2 words), track_id} draws, in this order, desired_speed_factor,
/// time_headway, politeness, lane_change_duration, yield_decel. recorded_mean_speed [m/s] (clamped to >= 1).
TrafficDriver DrawTrafficDriver(const TrafficSettings& settings, double recorded_mean_speed,
                                std::uint64_t traffic_seed, int track_id);

/// Pairs of vehicles that overlap in `agents` (BoxesOverlap of their rectangles), at least one of
/// them model-driven (AgentSample::reactive): two replayed vehicles overlapping is a property of
/// the recording, not a traffic-model defect. Pairs as (smaller id, larger id).
std::vector<std::pair<int, int>> OverlappingTrafficPairs(const std::vector<AgentSample>& agents);

/// The reactive / hybrid traffic of one run. Usage (the simulator's): Start with the recorded
/// vehicles at the first frame, then one Step per simulation step with the recorded vehicles of
/// the next frame and the ego at the current step (nullptr without an ego).
class TrafficModel {
 public:
  /// `mean_speeds` maps a track id to its recorded mean speed [m/s] (a track missing from it uses
  /// its speed when it is taken over); the road and the map must outlive the model. Throws
  /// std::invalid_argument if settings are invalid or the mode is replay.
  TrafficModel(const Road& road, double dt, const TrafficSettings& settings,
               std::uint64_t traffic_seed, const std::unordered_map<int, double>* mean_speeds);
  ~TrafficModel();
  TrafficModel(const TrafficModel&) = delete;
  TrafficModel& operator=(const TrafficModel&) = delete;

  /// The first frame: `recorded` are the recorded vehicles there (located on the road), `ego` the
  /// ego at t = 0. Writes the vehicles at the first frame (sorted by track id) into *out.
  void Start(const std::vector<AgentSample>& recorded, const EgoSample* ego,
             std::vector<AgentSample>* out);
  /// One step from the current frame to the next: `recorded_next` are the recorded vehicles of the
  /// next frame (replayed vehicles take their samples from it, new tracks enter from it), `ego` the
  /// ego at the current step. Writes the vehicles at the next frame (sorted by track id).
  void Step(const std::vector<AgentSample>& recorded_next, const EgoSample* ego,
            std::vector<AgentSample>* out);

  /// Model-driven vehicles now.
  int num_model_driven() const;
  /// The driver of a model-driven (or once model-driven) track; nullptr otherwise.
  const TrafficDriver* driver(int track_id) const;
  /// Lane changes started so far (aborted ones included) and aborted.
  int lane_changes_started() const { return lane_changes_started_; }
  int lane_changes_aborted() const { return lane_changes_aborted_; }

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
  void CheckAbort(Vehicle* vehicle);
  void Integrate(Vehicle* vehicle);
  void HybridTriggers(const EgoSample* ego);
  /// The acceleration with which the driver lets the nearest signalling merger on an adjacent
  /// acceleration lane in (yielding.h), +inf if none; *merger: the merger's vehicle index.
  double YieldToMerger(const Vehicle& vehicle, int self, int* merger) const;
  void Admit(const std::vector<AgentSample>& recorded);
  /// Whether a vehicle may enter at its recorded entry state: bumper gaps >= d_min in its lane
  /// and, ahead, room to shed its speed at comfortable_decel (model_only: only model-driven
  /// vehicles count).
  bool RoomAtEntry(const Vehicle& vehicle, bool model_only) const;
  void Emit(std::vector<AgentSample>* out);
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
};

}  // namespace merge
