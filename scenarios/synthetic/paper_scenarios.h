#pragma once
// The paper's three scenarios as synthetic ExiD recordings (recordings 93-95 of the shipped
// data/exid_synthetic, at the paper location of location.h): background traffic of the shared
// traffic core (traffic_core.h) plus "key" vehicles placed by each scenario's design and one
// scripted human merging vehicle on the on-ramp that picks its gap by a gap-acceptance rule
// (paper_traffic.h). The true trajectories go through the drone pipeline of track_writer.h.
//
// Determinism: every random number comes from a std::mt19937_64 seeded from
// std::seed_seq{seed, recording_id, attempt} (sampling.h).

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "recordings/exid/exid_recording.h"
#include "scenarios/synthetic/location.h"
#include "scenarios/synthetic/traffic_core.h"

namespace merge::synthetic {

// ---- Scenarios and generation -------------------------------------------------------------------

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
  /// The simulation's agents with their true states per written frame (Agent::log), for the
  /// tests' checks of what the recording shows; the merger is agents[merger_uid].
  std::vector<Agent> agents;
  int merger_uid = -1;
};

/// One simulation of `spec` with the given generator; returns false (and *why) if the
/// scenario's acceptance criteria are not met. Throws GenerationError on overlapping boxes.
bool SimulateAttempt(const SyntheticLocation& location, const SyntheticScenario& spec,
                     const GeneratorParams& params, std::mt19937_64& rng,
                     GeneratedRecording* out, std::string* why);

/// Tries attempts 0, 1, ... (rng seeded from seed_seq{seed, recording_id, attempt}) until one
/// meets the criteria. Deterministic. Throws GenerationError if none does.
GeneratedRecording GenerateRecording(const SyntheticLocation& location,
                                     const SyntheticScenario& spec,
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
