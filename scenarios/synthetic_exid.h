#pragma once
// Synthetic stand-in for the ExiD dataset (whose recordings cannot be redistributed): a highway
// entry "location 7" written as a lanelet2 OSM map the way ExiD ships its maps, and recordings of
// simulated traffic in ExiD's three CSV formats (written through merge::WriteRecording).
//
// Location (all stations s along the reference line = the right edge of the right main lane, in
// driving direction; lateral offsets d from it, left positive):
//   two 3.75 m main lanes over s in [0, road_length]; a hard shoulder (emergency_lane) to their
//   right upstream of the ramp's gore nose and downstream of the taper; an on-ramp joining from
//   the right (a quintic S-curve from d = -ramp_offset to the acceleration lane); a parallel
//   acceleration lane over [accel_start, taper_start] whose left bound is the dashed right bound
//   of the right main lane; a linear taper to zero width over [taper_start, taper_end] (the lane
//   ends there, no successor). The reference line has a left curve of radius curve_radius with
//   clothoid transitions covering the merge zone.
//
// Traffic (per recording): IDM car following and MOBIL lane changes (models/idm.h,
// models/mobil.h) with per-driver parameters drawn from distributions, a reaction delay
// (delayed stimulus), Ornstein-Uhlenbeck acceleration noise and lateral wander, minimum-jerk
// (quintic) lane-change profiles of 4-6 s, cooperative yielding to a signalling merger, and one
// scripted human merging vehicle on the on-ramp that picks its gap by a gap-acceptance rule. The
// true trajectories get drone-tracking jitter, are smoothed by a Rauch-Tung-Striebel smoother,
// and velocities / accelerations are then derived by central differences, as ExiD's pipeline
// does. Every column is filled from the map geometry (merge::Lane projections).
//
// Determinism: every random number comes from a std::mt19937_64 passed in explicitly, seeded
// from std::seed_seq{seed, recording_id, attempt}; the samplers below use only the generator's
// bits (no std::*_distribution, whose output differs between standard libraries).

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "models/lane.h"
#include "scenarios/exid_recording.h"
#include "scenarios/lanelet2_map.h"

namespace merge::synthetic {

// ---- Portable sampling ---------------------------------------------------------------------------

/// Uniform in [0, 1) from the top 53 bits of one draw.
double Uniform01(std::mt19937_64& rng);
/// Uniform in [lo, hi).
double Uniform(std::mt19937_64& rng, double lo, double hi);
/// Normal(mean, sd) by Box-Muller (two draws per sample).
double Normal(std::mt19937_64& rng, double mean, double sd);
/// Normal(mean, sd) clamped to [lo, hi].
double ClampedNormal(std::mt19937_64& rng, double mean, double sd, double lo, double hi);

/// Minimum-jerk (quintic) blend 10u^3 - 15u^4 + 6u^5 for u in [0, 1] (clamped outside): zero
/// velocity and acceleration at both ends. The lateral profile of every lane change.
double MinimumJerkBlend(double u);

// ---- Location ------------------------------------------------------------------------------------

/// Geometry of the synthetic location. Lengths [m], angles [rad].
struct LocationParams {
  int location_id = 7;
  std::string location_name = "synthetic_onramp";
  UtmOrigin utm_origin{300000.0, 5630000.0};  ///< xUtmOrigin / yUtmOrigin, UTM zone 32N [m]
  Vec2 start_point{60.0, -520.0};             ///< reference line at s = 0, local frame [m]
  double start_heading = 0.30;                ///< reference heading at s = 0, CCW from +x [rad]
  double road_length = 1000.0;                ///< mainline length [m]
  double lane_width = 3.75;                   ///< main, ramp and acceleration lanes [m]
  double shoulder_width = 2.75;               ///< hard shoulder [m]
  double ramp_start = 50.0;                   ///< station where the ramp enters the map [m]
  double ramp_offset = 45.0;                  ///< lateral distance of the ramp at ramp_start [m]
  double accel_start = 350.0;                 ///< station where the acceleration lane begins [m]
  double taper_start = 600.0;                 ///< end of the parallel part (250 m) [m]
  double taper_end = 660.0;                   ///< end of the 60 m taper, width 0 [m]
  double curve_radius = 1200.0;               ///< left curve over the merge zone [m]
  double curve_in = 220.0;                    ///< clothoid entry begins [m]
  double curve_full = 280.0;                  ///< full curvature from here [m]
  double curve_out = 720.0;                   ///< clothoid exit begins [m]
  double curve_end = 780.0;                   ///< straight again from here [m]
  double node_spacing = 10.0;                 ///< target distance of boundary nodes [m]
  double speed_limit_kmh = 120.0;             ///< speed_limit tag of every lanelet [km/h]
};

/// The lanes of the location as the generator's traffic sees them.
enum class Corridor { kLeftMain = 0, kRightMain = 1, kMerge = 2, kShoulderUp = 3,
                      kShoulderDown = 4 };
inline constexpr int kNumCorridors = 5;

struct SynthNode {
  std::int64_t id = 0;
  Vec2 xy = Vec2::Zero();  ///< local frame [m]
};

struct SynthWay {
  std::int64_t id = 0;
  std::vector<std::int64_t> node_ids;
  std::string type;     ///< line_thin, road_border, virtual
  std::string subtype;  ///< solid, dashed (empty for road_border / virtual)
};

struct SynthLanelet {
  std::int64_t id = 0;
  std::int64_t left_way = 0;
  std::int64_t right_way = 0;
  Corridor corridor = Corridor::kRightMain;
  std::string subtype = "highway";  ///< highway or emergency_lane
  bool onramp = false;              ///< tagged onramp=yes (ramp and acceleration lane)
  double from_s = 0.0;              ///< station range of the lanelet [m]
  double to_s = 0.0;
};

class SyntheticLocation {
 public:
  explicit SyntheticLocation(const LocationParams& params = LocationParams());

  const LocationParams& params() const { return params_; }

  // Reference line (defined for every s, extended straight before 0 and after road_length).
  double ReferenceHeading(double s) const;    ///< [rad]
  double ReferenceCurvature(double s) const;  ///< [1/m], left positive
  Vec2 ReferencePoint(double s) const;        ///< local frame [m]
  /// R(s) + d N(s) with N the left normal [m].
  Vec2 ToGlobal(double s, double d) const;

  // Corridors in station coordinates: centre offset c(s), its slope dc/ds and the full width.
  double CentreOffset(Corridor corridor, double s) const;
  double CentreSlope(Corridor corridor, double s) const;
  double Width(Corridor corridor, double s) const;
  /// Station interval where the corridor is drivable in the simulation (the main lanes and the
  /// ramp extend virtually beyond the map so that traffic can warm up outside the recording).
  double SimBegin(Corridor corridor) const;
  double SimEnd(Corridor corridor) const;
  /// Station interval covered by the corridor's lanelets (what a drone recording sees).
  double MapBegin(Corridor corridor) const;
  double MapEnd(Corridor corridor) const;
  /// Station where the shoulder upstream ends at the ramp's gore nose.
  double gore_nose() const { return gore_nose_; }

  // lanelet2 content; ids of each element type count up from 1000 independently.
  const std::vector<SynthNode>& nodes() const { return nodes_; }
  const std::vector<SynthWay>& ways() const { return ways_; }
  const std::vector<SynthLanelet>& lanelets() const { return lanelets_; }
  const SynthNode& node(std::int64_t id) const;
  const SynthWay& way(std::int64_t id) const;
  /// Bound points of a lanelet in driving direction, local frame [m].
  std::vector<Vec2> BoundPoints(const SynthLanelet& lanelet, bool left) const;

  /// One merge::Lane per corridor (index = static_cast<int>(corridor)), built from the lanelet
  /// chains exactly as the map reader's lanes are: the recording's lanelet columns are computed
  /// on these.
  const std::vector<Lane>& lanes() const { return lanes_; }
  /// The lanelet of `corridor` containing station s (clamped to the corridor's map range).
  const SynthLanelet& LaneletAtStation(Corridor corridor, double s) const;

 private:
  void BuildMap();
  std::int64_t AddNode(const Vec2& xy);
  std::int64_t AddWay(const std::vector<std::int64_t>& node_ids, std::string type,
                      std::string subtype);

  LocationParams params_;
  double gore_nose_ = 0.0;
  // Reference line samples every kReferenceStep from kReferenceFrom.
  std::vector<Vec2> reference_points_;
  std::vector<SynthNode> nodes_;
  std::vector<SynthWay> ways_;
  std::vector<SynthLanelet> lanelets_;
  std::vector<Lane> lanes_;
};

/// The location's lanelet2 map as OSM XML text: nodes with lat/lon (UTM zone 32N of the local
/// coordinates plus utm_origin, GeographicLib) and an ele tag, ways with type/subtype, lanelet
/// relations with left/right members and tags type, subtype, location, one_way, region,
/// speed_limit (and onramp).
std::string Lanelet2OsmText(const SyntheticLocation& location);
/// Writes Lanelet2OsmText to `path` (parent folders created). Throws std::runtime_error.
void WriteLanelet2Osm(const SyntheticLocation& location, const std::filesystem::path& path);
/// maps/lanelet2/<id>_<name>/location<id>.osm below a dataset root.
std::filesystem::path MapPathIn(const std::filesystem::path& dataset_root,
                                const LocationParams& params);

// ---- Scenarios and generation --------------------------------------------------------------------

/// The paper's three scenarios (Results).
enum class ScenarioKind {
  kEarlyMerge = 1,  ///< ~18 m/s, three target-lane vehicles, changes lane within ~4 s
  kDenseMerge = 2,  ///< ~22 m/s, dense target lane, merges after ~8 s
  kLetPass = 3,     ///< ~20.5 m/s, keeps speed, lets a ~26 m/s vehicle pass, merges behind it
};

struct SyntheticScenario {
  ScenarioKind kind = ScenarioKind::kEarlyMerge;
  int recording_id = 93;
  std::string name;         ///< scenario name of its YAML
  std::string description;  ///< YAML description
};

/// Recording ids 93, 94, 95 (beyond real ExiD's 00-92) for the three scenarios.
std::vector<SyntheticScenario> PaperScenarios();

struct GeneratorParams {
  std::uint64_t seed = 20240601;  ///< base seed of every attempt's seed_seq
  double frame_rate = 25.0;       ///< [Hz]
  double duration = 48.0;         ///< recording length [s]
  double warmup = 80.0;           ///< simulated time before frame 0 [s]
  double merger_arrival = 17.0;   ///< time the merger reaches accel_start [s]
  double scenario_duration = 20.0;
  int max_attempts = 200;         ///< seeds tried until the scenario's criteria hold
  double jitter_sd = 0.03;        ///< drone tracking position jitter per axis [m]
  double heading_jitter_sd = 0.004;  ///< [rad]
  bool verbose = false;           ///< print why attempts were rejected (stderr)
};

/// One lane change executed in the simulation (true lateral profile).
struct LaneChangeRecord {
  int track_id = -1;        ///< -1 if the vehicle is not in the recording at the change
  Corridor from = Corridor::kRightMain;
  Corridor to = Corridor::kLeftMain;
  double start_time = 0.0;  ///< recording time [s]
  double duration = 0.0;    ///< [s]
  bool merger = false;
};

/// Facts about a generated scenario, for the report and the tests.
struct ScenarioSummary {
  int attempt = 0;
  int num_tracks = 0;
  int merger_track_id = -1;
  double merger_speed_at_start = 0.0;   ///< at start_frame [m/s]
  double merge_crossing_time = 0.0;     ///< boundary crossing after start_frame [s]
  double merge_crossing_station = 0.0;  ///< [m]
  double lane_change_start_time = 0.0;  ///< after start_frame [s]
  double lane_change_duration = 0.0;    ///< [s]
  double front_gap_at_start = 0.0;      ///< bumper gap to the target-lane leader at LC start [m]
  double rear_gap_at_start = 0.0;       ///< bumper gap to the target-lane follower at LC start [m]
  double lead_speed_at_start = 0.0;     ///< [m/s]
  double follower_speed_at_start = 0.0; ///< [m/s]
  int target_lane_vehicles = 0;         ///< target-lane vehicles near the merger (criterion)
  double passing_vehicle_speed = 0.0;   ///< scenario 3: speed of the passing vehicle [m/s]
  double min_box_separation = 0.0;      ///< over all simulated steps [m]
  double min_output_separation = 0.0;   ///< over all written frames [m]
  std::string Describe() const;
};

struct GeneratedRecording {
  Recording recording;
  int ego_track_id = -1;
  int start_frame = 0;
  double duration_s = 20.0;
  std::int64_t target_lanelet_id = 0;
  ScenarioSummary summary;
  std::vector<LaneChangeRecord> lane_changes;
};

/// Thrown when two vehicles' boxes overlap in the simulation or in the written frames, or when no
/// attempt meets the scenario's criteria.
class GenerationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One simulation of `spec` with the given generator; returns false (and *why) if the
/// scenario's acceptance criteria are not met. Throws GenerationError on overlapping boxes.
bool SimulateAttempt(const SyntheticLocation& location, const SyntheticScenario& spec,
                     const GeneratorParams& params, std::mt19937_64& rng,
                     GeneratedRecording* out, std::string* why);

/// Tries attempts 0, 1, ... (rng seeded from seed_seq{seed, recording_id, attempt}) until one
/// meets the criteria. Deterministic. Throws GenerationError if none does.
GeneratedRecording GenerateRecording(const SyntheticLocation& location, const SyntheticScenario& spec,
                                     const GeneratorParams& params = GeneratorParams());

/// The scenario YAML (merge::ScenarioSpec of scenarios/scenario.h) for a generated recording:
/// its fields are what the merge miner (scenarios/mining/merge_miner.h, default parameters)
/// finds for the scripted merger on the location's map, so the shipped scenarios are miner
/// output; preceded by comment lines with the generator's summary. dataset_dir is written as
/// given (relative to the YAML file's folder). Throws GenerationError if the miner does not find
/// the merger's merge.
std::string ScenarioYaml(const SyntheticLocation& location, const SyntheticScenario& spec,
                         const GeneratedRecording& generated, const std::string& dataset_dir);

}  // namespace merge::synthetic
