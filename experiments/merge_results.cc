// merge_results OUT_DIR SHARD_DIR... [--require-complete]
// Merges the results folders of the shards of one experiment (run_experiment --shard K/N) into
// OUT_DIR and re-makes its tables; refuses shards of different config hashes
// (experiments/shard_results.h).
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "experiments/shard_results.h"

int main(int argc, char** argv) {
  CLI::App app{"merge-bench: merge the shards of an experiment and re-make its tables"};
  std::string out;
  std::vector<std::string> shards;
  bool require_complete = false;
  app.add_option("out", out, "merged results folder")->required();
  app.add_option("shards", shards, "shard results folders")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_flag("--require-complete", require_complete,
               "fail (exit 1) unless every shard 1..N is given and every run present");
  CLI11_PARSE(app, argc, argv);
  std::vector<std::filesystem::path> dirs(shards.begin(), shards.end());
  try {
    const merge::MergeReport report = merge::MergeResults(out, dirs);
    std::cout << "merged " << report.shards_given.size() << " of " << report.shard_count
              << " shards (config " << report.config_hash << "): " << report.runs << " of "
              << report.expected_runs << " runs into " << out << '\n';
    if (!report.complete) {
      std::cerr << "merge_results: warning: the merge is incomplete (missing shards or runs)\n";
      if (require_complete) return 1;
    }
  } catch (const std::exception& error) {
    std::cerr << "merge_results: " << error.what() << '\n';
    return 1;
  }
  return 0;
}
