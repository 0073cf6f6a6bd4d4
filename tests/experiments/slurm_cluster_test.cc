// A small sweep on a real single-node Slurm cluster that slurm_cluster_test.sh starts on
// localhost (and stops by its pid files): experiments/slurm/submit.sh runs it as a job array of
// shards plus a dependent merge job; the merged runs.csv must equal a local run of the same
// config apart from timing columns. Skipped only when slurmctld is not installed.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "experiments/runs_table.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::kSource;
using testing::ReadText;
using testing::Shell;
using testing::TempDir;
using testing::ToolsDir;
using testing::WithoutTimingColumns;

TEST(SlurmClusterTest, ShardedSweepOnALocalClusterEqualsALocalRun) {
  const std::filesystem::path tools = ToolsDir();
  for (const char* tool : {"run_experiment", "merge_results"}) {
    ASSERT_TRUE(std::filesystem::exists(tools / tool)) << tools / tool << " (build it first)";
  }
  const auto dir = TempDir("slurm");
  const int status =
      Shell("bash '" + (kSource / "tests/experiments/slurm_cluster_test.sh").string() + "' '" +
                tools.string() + "' '" + dir.string() + "'",
            dir / "cluster.log");
  const std::string log = ReadText(dir / "cluster.log");
  if (status == 77) GTEST_SKIP() << log;
  ASSERT_EQ(status, 0) << log;

  const RunsTable slurm = ReadRunsCsv(dir / "slurm_out" / "runs.csv");
  const RunsTable local = ReadRunsCsv(dir / "local" / "runs.csv");
  ASSERT_EQ(local.rows.size(), 8u);  // (human + idm_mobil + 2 variants) x 2 runs
  EXPECT_EQ(WithoutTimingColumns(slurm), WithoutTimingColumns(local));
  const YAML::Node manifest = YAML::LoadFile((dir / "slurm_out" / "manifest.yaml").string());
  EXPECT_EQ(manifest["tool"].as<std::string>(), "merge-bench merge_results");
  EXPECT_EQ(manifest["shard_count"].as<int>(), 3);
  EXPECT_TRUE(manifest["complete"].as<bool>());
  for (int k = 1; k <= 3; ++k) {
    // Each shard ran as its own task of the job array.
    const std::string shard_log =
        ReadText(dir / "slurm_out" / "slurm" / "logs" / ("shard_" + std::to_string(k) + ".log"));
    EXPECT_NE(shard_log.find("array task " + std::to_string(k) + " of 3"), std::string::npos)
        << shard_log;
  }
  for (const char* file : {"summary.md", "summary.tex", "compare.md"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "slurm_out" / file)) << file;
  }
}

}  // namespace
}  // namespace merge
