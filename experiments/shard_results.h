#pragma once
// merge_results: merges the results folders of the shards of one experiment (run_experiment
// --shard K/N, e.g. the tasks of a Slurm job array) into one folder and re-makes its tables.

#include <filesystem>
#include <string>
#include <vector>

namespace merge {

struct MergeReport {
  std::string config_hash;
  int shard_count = 0;             ///< N of the shards' K/N
  std::vector<int> shards_given;   ///< the K of each folder, 1-based, in order given
  long long runs = 0;              ///< rows in the merged runs.csv
  long long expected_runs = 0;     ///< what the given shards set out to run
  bool complete = false;           ///< every shard 1..N given and every run present
};

/// Merges `shard_dirs` into `out_dir`: runs.csv (sorted by run_index), traces/ (files copied or
/// hard-linked), manifest.yaml (the config, and every shard's manifest) and the tables. Throws
/// std::runtime_error, before writing anything, if a folder has no runs.csv or manifest.yaml,
/// did not finish (its manifest says running), belongs to another config hash than the first
/// folder, holds another runs.csv header, or repeats a run_index of another folder; or if
/// out_dir is one of the shard folders. A merge of fewer than N shards is allowed and reported
/// incomplete.
MergeReport MergeResults(const std::filesystem::path& out_dir,
                         const std::vector<std::filesystem::path>& shard_dirs);

}  // namespace merge
