#pragma once
// An experiment config (configs/*.yaml): which planners run on which scenarios, how many seeded
// runs, the simulation settings every planner shares, and an optional parameter sweep. Loaded
// strictly: an unknown key, a missing file or a bad value is one error naming the file, the line
// and the key.
//
//   name: paper                 # results go to results/<name>/ unless --out
//   seed: 1                     # experiment seed; every stream of every run derives from it
//   runs: 30                    # seeded runs per planner variant and scenario
//   control_period_s: 1.0       # default planning period (a planner entry may override it)
//   sensing_range_m: 200
//   v_des_mps: 27.8             # reference speed of the efficiency metrics
//   observation_noise: {position_variance: 0.01, velocity_variance: 0.01, heading_variance: 0}
//   vehicle_limits: {a_min_mps2: -4, a_max_mps2: 2, dtheta_max_deg: 5}
//   write_traces: true
//   realism: false              # true: realism.csv/.md, WOSAC-style, from the traces
//   lane_end_guard: true        # the simulator's last-resort lane-end check (default true;
//                               # simulation/lane_end_guard.h), counted in safety_overrides
//   traffic: {mode: replay}     # or reactive / hybrid (scenarios/traffic_settings.h)
//   reference: human            # compare.md's reference (default: the first planner)
//   tables:                     # optional: the paper tables (experiments/paper_tables.h)
//     columns: [success, at_fault, merge_time, min_ttc, plan_p95]
//     ci: false                 # 95 % intervals in a second row (default true)
//     labels: {scenario1_early_merge: "S1 early merge"}   # readable names by scenario/planner
//   suite:                      # optional: a generated scenario suite (scenarios/suite/suite.h),
//     cache: ../cache/suite     # built into this folder on first use (under a lock) unless
//     manifest: suite/manifest.txt   # it is there and matches this committed manifest
//   scenarios:                  # in this order; scenario names unique across all entries
//     - scenarios/scenario1.yaml                      # a file, relative to this file
//     - exid/scenarios/r0*_t*.yaml                    # a glob (has * ? or [): matching files
//     - {index: exid/index.csv, where: "location == 2 and density_veh_per_km > 20", limit: 50}
//   planners:
//     - {name: human, type: human}
//     - {name: idm_mobil, type: idm_mobil, control_period_s: 0.1, params: {politeness: 0.3}}
//     - {name: pomdp_abt, type: pomdp_abt, label: POMDP-ABT}   # label: paper tables, figures
//   sweep:                      # optional
//     mode: one_at_a_time       # or grid
//     include_base: true        # also run every planner unmodified (default true)
//     parameters:
//       - {planner: idm_mobil, param: politeness, values: [0.1, 0.5]}   # a params path
//       - {setting: observation_noise.position_variance, values: [0.1]} # every planner but human
//       - {planner: idm_mobil, setting: control_period_s, values: [0.5]} # one planner's setting
//
// Scenario entries. A string without * ? [ is one scenario file. A string with them is a glob
// (glob(3) within each path component: * and ? do not cross '/' nor match a leading '.', [a-c]
// is a character class, a backslash escapes), relative to this file's folder: every regular file
// it matches, sorted by path; one matching nothing is an error. A mapping selects rows of a
// scenario index (index.csv, as the merge miner writes it; format and filter grammar in
// scenarios/mining/scenario_index.h): `index` (required) the CSV, relative to this file; `where`
// (optional) a filter over its columns, e.g. `(tier == "hard" or front_gap_m < 10) and not
// truck_bounds_gap == true`; `limit` (optional) keeps the first N matching rows. Each selected
// row contributes its `file` (relative to the index's folder), in index order, and the row's
// `scenario` must be the name inside that file. An unknown key, a missing index, a bad filter,
// an unknown column, or a filter matching no row is an error at `scenarios[i]...` (a malformed
// index.csv is an error at its own FILE:LINE). The effective list of files is `scenario_files`
// (written to manifest.yaml as `scenarios`, with the entries as given under `scenario_selection`
// when an entry is a glob or an index; the config hash covers the scenarios' names and contents,
// not how they were selected).
//
// Sweep semantics. For each planner entry the parameters that apply to it are its own `param`
// entries and every `setting` entry without a planner or naming it (the human reference replays a
// recording, so settings do not apply to it). `grid` runs the cartesian product of their values,
// `one_at_a_time` changes one of them at a time; with include_base the unmodified entry runs too.
// A variant is named `<planner>[<key>=<value>,...]` in the order of the sweep's parameters, keys
// being the param path or the setting name and values in shortest round-trip form, e.g.
// `pomdp_abt[reward.R_acc=10]`. A swept setting replaces the value for the variant even where the
// planner entry overrides the experiment's (e.g. control_period_s). Variants of a planner share
// its random streams (seeded by the planner's name): comparisons across variants are paired.
//
// Sweepable settings: control_period_s, budget_ms, sensing_range_m,
// observation_noise.{position,velocity,heading}_variance,
// vehicle_limits.{a_min_mps2,a_max_mps2,dtheta_max_deg}.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "experiments/paper_tables.h"
#include "scenarios/scenario.h"
#include "simulation/simulator.h"
#include "utilities/yaml_fields.h"

namespace merge {

/// The planner type of the recorded-human reference row.
inline constexpr const char* kHumanPlannerType = "human";

/// One planner entry. `params` is handed to the planner's factory, which reads it strictly.
struct PlannerEntry {
  std::string name;                       ///< unique; the row label in every table
  std::string label;                      ///< readable name in paper tables and figures ("": name)
  std::string type;                       ///< registry type name, or "human"
  std::optional<double> control_period;   ///< [s], overrides the experiment's
  std::optional<double> budget_ms;        ///< [ms] per call; default: the control period
  yaml::RawNode params;                   ///< the planner's typed parameters (may be absent)
};

enum class SweepMode { kGrid, kOneAtATime };

/// One swept quantity of the `sweep` section.
struct SweepParameter {
  std::optional<std::string> planner;  ///< entry name; required for `param`
  std::string param;                   ///< dotted path in the planner's params ("" if a setting)
  std::string setting;                 ///< a sweepable setting ("" if a param)
  std::vector<YAML::Node> values;      ///< scalars, in the order given
  std::vector<int> value_lines;        ///< 1-based line of each value
  std::string key() const { return param.empty() ? setting : param; }
};

struct SweepSpec {
  SweepMode mode = SweepMode::kOneAtATime;
  bool include_base = true;
  std::vector<SweepParameter> parameters;
  bool present() const { return !parameters.empty(); }
};

/// One planner configuration that runs: a planner entry with the sweep's values applied.
struct PlannerVariant {
  std::string name;                 ///< the entry's name, or "<entry>[key=value,...]"
  std::size_t entry_index = 0;      ///< into ExperimentConfig::planners
  PlannerEntry entry;               ///< effective entry: swept params set, period and budget
  SimulationSettings simulation;    ///< effective settings (noise, limits, range, period)
  double control_period = 1.0;      ///< [s]
  double budget_ms = 1000.0;        ///< [ms] per planning call
  /// The swept keys and their values as text, in sweep order (empty for a base variant).
  std::vector<std::pair<std::string, std::string>> assignments;
  bool is_human() const { return entry.type == kHumanPlannerType; }
};

/// One entry of the config's `scenarios` list as written, and the scenarios it selected.
struct ScenarioSource {
  enum class Kind { kPath, kGlob, kIndex };
  Kind kind = Kind::kPath;
  std::string text;           ///< the path, the glob, or the index file, as written
  std::string where;          ///< kIndex: the filter ("" for none)
  std::optional<int> limit;   ///< kIndex: at most this many matching rows
  std::size_t first = 0;      ///< its scenarios are scenario_files[first, first + count)
  std::size_t count = 0;
};

struct ExperimentConfig {
  std::filesystem::path file;             ///< where it was loaded from
  std::string name;
  std::uint64_t seed = 1;
  int runs = 30;
  double control_period = 1.0;            ///< [s]
  SimulationSettings simulation;          ///< noise, limits, sensing range, v_des
  bool write_traces = true;
  /// Score the traffic's realism at the end (experiments/realism_report.h: realism.csv/.md);
  /// needs write_traces. Not part of the config hash (it changes no run).
  bool realism = false;
  std::string reference;                  ///< compare.md reference variant ("" if not given)
  std::vector<std::filesystem::path> scenario_files;  ///< resolved against the config's folder
  std::vector<ScenarioSource> scenario_sources;       ///< the `scenarios` entries as given
  std::vector<ScenarioSpec> scenarios;    ///< loaded and validated
  std::vector<PlannerEntry> planners;
  SweepSpec sweep;
  /// The `tables` section (paper tables, experiments/paper_tables.h); tables_given says whether
  /// the config has one. PaperTables() adds the planners' labels.
  PaperTableOptions tables;
  bool tables_given = false;
  PaperTableOptions PaperTables() const;
  /// Every variant that runs, planner entries in config order, each entry's base variant first
  /// (when included) then its swept variants in sweep order. Filled by LoadExperimentConfig.
  std::vector<PlannerVariant> variants;

  /// The planning period of `entry` [s] (without sweeps).
  double ControlPeriodOf(const PlannerEntry& entry) const {
    return entry.control_period.value_or(control_period);
  }
  /// The compare.md reference: `reference` if given, else the first variant's name.
  std::string ReferenceVariant() const;
};

/// Loads and validates `file`: strict keys, scenario entries expand (globs, index filters) to
/// files that exist and load, scenario and planner names unique, planner types known; expands
/// the sweep into variants and constructs every variant's planner once so a bad param or swept
/// value fails here. Throws yaml::YamlError (or std::runtime_error for a scenario file) with
/// file, line and key; a malformed scenario index is a yaml::YamlError at its own file and line.
ExperimentConfig LoadExperimentConfig(const std::filesystem::path& file);

/// As LoadExperimentConfig, from YAML text in memory: `source_file` stands in for the file in
/// messages and relative scenario paths are taken relative to its folder (the scenario files are
/// read from disk; the config file itself need not exist).
ExperimentConfig ParseExperimentConfig(const std::string& yaml_text,
                                       const std::filesystem::path& source_file);

/// The most planner variants one config may expand to (a grid sweep beyond it is an error).
inline constexpr std::size_t kMaxVariants = 10000;

/// Expands config.sweep over config.planners (LoadExperimentConfig calls it). Throws
/// yaml::YamlError naming the sweep entry on an invalid combination (duplicate variant names, a
/// setting value out of range, more than kMaxVariants variants).
std::vector<PlannerVariant> ExpandVariants(const ExperimentConfig& config);

/// The effective config as YAML (written into manifest.yaml), paths as loaded.
std::string ExperimentConfigToYaml(const ExperimentConfig& config);

/// A 16-hex-digit fingerprint of everything that determines the runs' results: the effective
/// config (after `runs` / `seed` overrides, sweep expanded), each scenario by name and file
/// content. Not the config's path, not the selection of planners / scenarios / shard, not the
/// code version (the manifest records that). runs.csv stores it per row: --resume and
/// merge_results refuse rows of another hash.
std::string ConfigHash(const ExperimentConfig& config, int runs, std::uint64_t seed);

}  // namespace merge
