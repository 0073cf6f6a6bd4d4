#pragma once
// Runs an experiment: every planner variant on every scenario for N seeded runs (issues 3 and 8).
//
// Results folder (results/<config name>/ unless --out):
//  - runs.csv (experiments/runs_table.h): one row per run, appended as one write() of a whole
//    record as soon as the run finishes, so a crash or kill loses at most the runs in flight and
//    never leaves half a row; at the end the file is rewritten, sorted by run_index, atomically.
//  - summary.{csv,md,tex}, compare.{csv,md,tex}, failures.{csv,md} and, for scenarios with tier
//    / regime labels, summary_by_tier.{csv,md,tex} / summary_by_regime.{csv,md,tex}
//    (experiments/tables.h), manifest.yaml.
//  - traces/<scenario>/ with write_traces: lanes.csv (lane boundary polylines: lane, boundary
//    left|right, x, y), others.csv (the replayed vehicles at every step), recorded_ego.csv (the
//    replaced human vehicle), and per run <stem>_run<k>.csv (ego per step),
//    <stem>_run<k>_plan.csv (planning calls; a last column `message` holds a planner error's
//    message when a call has one) and, when the traffic is not replayed (so it differs
//    from run to run), <stem>_run<k>_others.csv; stem = TraceStem(variant).
//
// Parallel runs (--jobs, TBB): each run is one task on one thread (a planner's own code stays
// single-threaded so planning times stay comparable); the results do not depend on the number of
// jobs apart from the wall-clock columns. Runs are independent: a fresh planner per run, seeded
// streams (utilities/seeds.h), the loaded scenario shared read-only.
//
// --resume: rows already in runs.csv with this config's hash are kept and their runs skipped; a
// row of another hash is an error (the config changed: use another folder). --isolate: every run
// in a forked child (experiments/isolation.h); a crash or a hang past the wall-clock limit is a
// row with outcome planner_crash / planner_hang (planner_error set, numbers undefined) and the
// experiment goes on. --shard K/N: only the runs with run_index % N == K - 1.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "experiments/experiment_config.h"

namespace merge {

struct RunnerOptions {
  std::filesystem::path out_dir;           ///< default results/<config name>
  std::optional<int> runs;                 ///< overrides config.runs
  std::optional<std::uint64_t> seed;       ///< overrides config.seed
  std::vector<std::string> planners;       ///< only these planner entries or variants (empty: all)
  std::vector<std::string> scenarios;      ///< only these scenario names (empty: all)
  bool progress = true;                    ///< progress line on stderr
  int jobs = 0;                            ///< parallel runs; 0: every hardware thread
  bool resume = false;                     ///< keep the runs already in runs.csv
  bool isolate = false;                    ///< each run in a child process
  /// --isolate's hard wall-clock limit per run [s]; default max(60, 10 x scenario duration x
  /// max(1, budget / control period)).
  std::optional<double> run_timeout_s;
  int shard_index = 0;                     ///< 0-based K - 1 of --shard K/N
  int shard_count = 1;                     ///< N
  std::string reference;                   ///< compare.md reference; default the config's
};

/// Parses --shard "K/N" (1 <= K <= N) into {K - 1, N}. Throws std::invalid_argument.
std::pair<int, int> ParseShard(const std::string& text);

/// The identity and seeds of one run, written in front of its metrics in runs.csv.
struct RunKey {
  std::string planner;    ///< entry name
  std::string variant;    ///< variant name (the entry name without a sweep)
  std::string type;       ///< registry type
  std::string scenario;   ///< scenario name
  std::string location;   ///< the scenario's labels (ScenarioSpec::Label); "" when absent
  std::string regime;
  std::string tier;
  int run = 0;            ///< k, 0-based
  long long run_index = 0;  ///< position in the full experiment (scenario, variant, run)
  std::uint64_t observation_seed = 0;  ///< (experiment seed, scenario, k): shared by all variants
  std::uint64_t planner_seed = 0;      ///< (experiment seed, entry name, scenario, k)
  std::uint64_t traffic_seed = 0;      ///< (experiment seed, scenario, k): the traffic model's
                                       ///< drivers (reactive / hybrid), shared by all variants
  double control_period = 1.0;         ///< [s]; NaN for the human reference
};

/// Every run of `config` in run_index order (scenario-major, then variant, then run).
std::vector<RunKey> EnumerateRuns(const ExperimentConfig& config, int runs, std::uint64_t seed);

/// The file stem of a variant's traces: every character outside [A-Za-z0-9._=+-] becomes '_'
/// (plot_results.py applies the same rule).
std::string TraceStem(const std::string& variant);

/// Runs `config` with `options` and returns the results folder. Throws on configuration
/// errors (unknown --planners / --scenarios names, a runs.csv of another config with --resume)
/// before anything is run.
std::filesystem::path RunExperiment(const ExperimentConfig& config, const RunnerOptions& options);

}  // namespace merge
