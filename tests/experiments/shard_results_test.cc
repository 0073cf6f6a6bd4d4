// --shard K/N and merge_results: the merged shards equal one unsharded run apart from timing
// columns, with the same tables; shards of another config, repeated shards and unfinished shards
// are refused; a partial merge is reported incomplete.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "experiments/experiment_config.h"
#include "experiments/shard_results.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::ReadText;
using testing::ShippedScenario;
using testing::TempDir;
using testing::WithoutTimingColumns;
using testing::WriteConfig;

std::string Config(int seed) {
  return "name: shards\nseed: " + std::to_string(seed) +
         "\nruns: 3\nwrite_traces: true\nreference: idm_mobil\nscenarios: [" + ShippedScenario(1) +
         "]\nplanners:\n  - {name: human, type: human}\n  - {name: idm_mobil, type: idm_mobil, "
         "control_period_s: 0.2}\nsweep:\n  parameters:\n"
         "    - {planner: idm_mobil, param: keep_min_gap_m, values: [0.1]}\n";
}

std::filesystem::path RunShard(const ExperimentConfig& config, const std::filesystem::path& dir,
                               int k, int n) {
  RunnerOptions options;
  options.progress = false;
  options.shard_index = k - 1;
  options.shard_count = n;
  options.out_dir = dir / ("shard_" + std::to_string(k));
  return RunExperiment(config, options);
}

TEST(ShardMergeTest, MergedShardsEqualAnUnshardedRun) {
  const auto dir = TempDir("shards");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(dir, Config(4)));
  RunnerOptions options;
  options.progress = false;
  options.out_dir = dir / "whole";
  RunExperiment(config, options);
  std::vector<std::filesystem::path> shards;
  for (int k = 1; k <= 4; ++k) shards.push_back(RunShard(config, dir, k, 4));
  // 9 runs over 4 shards: 3, 2, 2, 2.
  EXPECT_EQ(ReadRunsCsv(shards[0] / "runs.csv").rows.size(), 3u);
  EXPECT_EQ(ReadRunsCsv(shards[3] / "runs.csv").rows.size(), 2u);

  const MergeReport report =
      MergeResults(dir / "merged", {shards[2], shards[0], shards[3], shards[1]});
  EXPECT_TRUE(report.complete);
  EXPECT_EQ(report.runs, 9);
  EXPECT_EQ(report.shard_count, 4);
  EXPECT_EQ(report.config_hash, ConfigHash(config, 3, 4));
  const RunsTable whole = ReadRunsCsv(dir / "whole" / "runs.csv");
  const RunsTable merged = ReadRunsCsv(dir / "merged" / "runs.csv");
  EXPECT_EQ(WithoutTimingColumns(merged), WithoutTimingColumns(whole));
  // The tables are re-made, with the config's reference.
  EXPECT_NE(ReadText(dir / "merged" / "compare.md").find("with idm_mobil"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "merged" / "summary.tex"));
  // Traces of every run, and the per-scenario files, are there.
  for (const char* file : {"lanes.csv", "others.csv", "recorded_ego.csv", "human_run002.csv",
                           "idm_mobil_keep_min_gap_m=0.1__run001.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "merged" / "traces" / "scenario1_early_merge" / file))
        << file;
  }
  const YAML::Node manifest = YAML::LoadFile((dir / "merged" / "manifest.yaml").string());
  EXPECT_EQ(manifest["shards"].size(), 4u);
  EXPECT_TRUE(manifest["complete"].as<bool>());
  EXPECT_EQ(manifest["config"]["reference"].as<std::string>(), "idm_mobil");

  // A partial merge is allowed and says so.
  EXPECT_FALSE(MergeResults(dir / "partial", {shards[0], shards[1]}).complete);
}

TEST(ShardMergeTest, MismatchedShardsAreRefused) {
  const auto dir = TempDir("shards_refused");
  const ExperimentConfig a = LoadExperimentConfig(WriteConfig(dir, Config(4), "a.yaml"));
  const ExperimentConfig b = LoadExperimentConfig(WriteConfig(dir, Config(5), "b.yaml"));
  const auto a1 = RunShard(a, dir / "a", 1, 2);
  const auto b2 = RunShard(b, dir / "b", 2, 2);
  try {
    MergeResults(dir / "merged", {a1, b2});
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("config hash"), std::string::npos) << error.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "merged" / "runs.csv"));
  EXPECT_THROW(MergeResults(dir / "merged", {a1, a1}), std::runtime_error);
  const auto a_other_split = RunShard(a, dir / "a3", 1, 3);
  EXPECT_THROW(MergeResults(dir / "merged", {a1, a_other_split}), std::runtime_error);
  EXPECT_THROW(MergeResults(a1, {a1}), std::runtime_error);
  // A shard that did not finish (its manifest says running).
  const auto a2 = RunShard(a, dir / "a", 2, 2);
  std::string manifest = ReadText(a2 / "manifest.yaml");
  manifest.replace(manifest.find("status: finished"), 16, "status: running");
  std::ofstream(a2 / "manifest.yaml") << manifest;
  try {
    MergeResults(dir / "merged", {a1, a2});
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("did not finish"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace merge
