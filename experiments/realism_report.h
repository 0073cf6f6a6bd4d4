#pragma once
// The realism score of an experiment's traffic (config key `realism`, and the tool
// score_realism): every planner variant's rollouts in a results folder's traces scored against
// the recording (metrics/realism.h), written as realism.csv and realism.md.

#include <filesystem>
#include <memory>
#include <vector>

#include "simulation/simulator.h"

namespace merge {

/// Scores the runs of `out_dir` (its runs.csv and traces/<scenario>/: the recorded others.csv and
/// recorded_ego.csv, each run's <stem>_run<k>.csv and, in reactive / hybrid traffic,
/// <stem>_run<k>_others.csv; a replay run's traffic is the recording) per planner variant, with
/// the recording scored against itself as the reference row. `scenarios` are the experiment's,
/// loaded (their roads). Writes realism.csv and realism.md into out_dir. Throws
/// std::runtime_error naming `write_traces` when the folder has no traces.
void WriteRealism(const std::vector<std::shared_ptr<const LoadedScenario>>& scenarios,
                  const std::filesystem::path& out_dir);

}  // namespace merge
