#pragma once
// A benchmark scenario: which recording of an exiD-format dataset to replay, which of its tracks
// (the human merging vehicle) the planner's ego replaces, from which frame and for how long, and
// the target lane. Loaded from YAML, e.g. configs/scenarios/scenario1_early_merge.yaml:
//
//   name: scenario1_early_merge
//   description: merging vehicle at ~18 m/s, three vehicles in the target lane
//   dataset_dir: ../../data/exid_synthetic   # relative to this file's folder, or absolute
//   recording_id: 1
//   ego_track_id: 7
//   start_frame: 250
//   duration_s: 12.0
//   target_lanelet_id: 1003   # the lane containing this lanelet is the target lane
//   traffic: {mode: hybrid, interaction_distance_m: 40}   # optional, see below
//   labels: {location: L03_curve_left, regime: dense, tier: hard}  # optional, see below
//
// The same file works with the real exiD data: point dataset_dir at the unpacked dataset (the
// folder holding data/ and maps/) and pick a recording, track and lanelet from it.

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "models/road.h"
#include "recordings/exid/exid_recording.h"
#include "utilities/yaml_fields.h"

namespace merge {

/// A scenario: the fields of its YAML file plus what LoadScenario resolves from them.
struct ScenarioSpec {
  // ---- From the YAML file ----
  std::string name;                      ///< unique, used in result tables
  std::string description;               ///< optional free text
  std::filesystem::path dataset_dir;     ///< dataset root (holds data/ and maps/); absolute and
                                         ///< normalised after LoadScenario
  int recording_id = -1;                 ///< XX of data/XX_tracks.csv
  int ego_track_id = -1;                 ///< the track the ego replaces
  int start_frame = 0;                   ///< first simulated frame; the ego track exists there
  double duration_s = 0.0;               ///< simulated time [s], > 0
  std::int64_t target_lanelet_id = -1;   ///< a lanelet of the target lane
  /// Optional `traffic` mapping: keys of TrafficSettings (simulation/traffic_model.h) overriding
  /// the experiment's traffic for this scenario. Read by LoadScenario beside Serialize and
  /// validated there (so files without it, e.g. the generator's, read and write unchanged);
  /// applied by the simulator (ApplyTrafficOverride). Absent: no override.
  yaml::RawNode traffic;
  /// Optional `labels` mapping of label names to scalar values (text or numbers, kept as their
  /// text, in file order), e.g. {location: L03_curve_left, regime: dense, tier: hard, split: dev,
  /// density_veh_per_km: 41.2}. Free-form: merge-bench reads location, regime and tier into
  /// runs.csv (experiments/runs_table.h), where the result tables group by tier and regime.
  /// Read by LoadScenario beside Serialize, like `traffic`; not written by SaveYamlString.
  std::vector<std::pair<std::string, std::string>> labels;

  // ---- Resolved by LoadScenario (not read from or written to YAML) ----
  std::filesystem::path source_file;     ///< the scenario YAML
  DatasetRecording dataset;              ///< CSV files, lanelet2 map path, recording meta
  TrackMeta ego;                         ///< tracksMeta entry of ego_track_id
  int end_frame = 0;                     ///< start_frame + round(duration_s * frameRate)
  yaml::YamlLocations locations;         ///< lines of the file's keys, for later errors

  /// Frame period of the recording [s].
  double frame_period() const { return 1.0 / dataset.meta.frame_rate; }

  /// The value of label `key`; empty if the scenario has no such label.
  std::string Label(const std::string& key) const;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("name", &name, yaml::Required(), yaml::NonEmpty());
    a->Visit("description", &description);
    a->Visit("dataset_dir", &dataset_dir, yaml::Required(), yaml::NonEmpty());
    a->Visit("recording_id", &recording_id, yaml::Required(), yaml::NonNegative());
    a->Visit("ego_track_id", &ego_track_id, yaml::Required(), yaml::NonNegative());
    a->Visit("start_frame", &start_frame, yaml::Required(), yaml::NonNegative());
    a->Visit("duration_s", &duration_s, yaml::Required(), yaml::Positive(), yaml::Finite());
    a->Visit("target_lanelet_id", &target_lanelet_id, yaml::Required());
  }
};

/// Loads and validates a scenario YAML; a relative dataset_dir is taken relative to the YAML
/// file's folder. Checks that the recording's three CSV files and its lanelet2 map exist (the
/// map is located, not loaded), that the ego track is in tracksMeta and exists at start_frame,
/// and that the duration does not run past the recording's last frame. Throws yaml::YamlError
/// ("FILE:LINE: key 'K': expected ..., got ...") for a missing or malformed file, unknown keys,
/// wrong types (`labels` not a mapping, key 'labels'; a label that is not a scalar or repeats a
/// name, key 'labels.NAME') and each failed check; errors inside the dataset's CSV files surface as
/// RecordingFormatError. target_lanelet_id is checked against the map by the simulator.
ScenarioSpec LoadScenario(const std::filesystem::path& yaml_file);

/// As LoadScenario, from YAML text in memory: `source_file` stands in for the file in messages
/// and a relative dataset_dir is taken relative to its folder (the file itself need not exist).
ScenarioSpec ParseScenario(const std::string& yaml_text, const std::filesystem::path& source_file);

/// The target lane of a scenario on its map's road: the lane of target_lanelet_id. Throws
/// yaml::YamlError "FILE:LINE: key 'target_lanelet_id': expected a lanelet of MAP, got ID".
int TargetLane(const ScenarioSpec& spec, const Road& road);

/// Loads the lanelet2 map of every scenario (each map and origin once) and checks its
/// target_lanelet_id, so that a bad map or lanelet is found before any run starts. Throws the
/// map's MapError (prefixed with the scenario file) or TargetLane's YamlError.
void CheckScenarioMaps(const std::vector<ScenarioSpec>& scenarios);

}  // namespace merge
