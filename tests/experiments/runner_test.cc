// End-to-end tests of run_experiment's library: strict config errors, one scenario end to end,
// determinism (two invocations give identical runs.csv apart from timing columns), and the same
// results for any number of parallel jobs.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "experiments/tables.h"
#include "metrics/run_metrics.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::ShippedScenario;
using testing::TempDir;
using testing::WithoutTimingColumns;
using testing::WriteConfig;

std::string SmallConfig(const std::string& extra = "", int runs = 2) {
  return "name: small\nseed: 7\nruns: " + std::to_string(runs) +
         "\nwrite_traces: false\nscenarios: [" + ShippedScenario(1) +
         "]\nplanners:\n  - {name: human, type: human}\n  - {name: idm_mobil, type: idm_mobil, "
         "control_period_s: 0.2}\n" + extra;
}

TEST(ExperimentConfigTest, UnknownKeyNamesFileLineAndKey) {
  const auto dir = TempDir("unknown_key");
  const auto file = WriteConfig(dir, SmallConfig("contol_period_s: 0.5\n"));
  try {
    LoadExperimentConfig(file);
    FAIL() << "expected an error";
  } catch (const yaml::YamlError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find("contol_period_s"), std::string::npos) << message;
    EXPECT_NE(message.find(":9:"), std::string::npos) << message;
  }
}

TEST(ExperimentConfigTest, UnknownPlannerTypeListsValidOnes) {
  const auto dir = TempDir("unknown_type");
  const auto file = WriteConfig(dir, "name: x\nscenarios: [" + ShippedScenario(1) +
                                         "]\nplanners:\n  - {name: a, type: idm_mobli}\n");
  try {
    LoadExperimentConfig(file);
    FAIL() << "expected an error";
  } catch (const yaml::YamlError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("idm_mobli"), std::string::npos) << message;
    EXPECT_NE(message.find("idm_mobil"), std::string::npos) << message;
  }
}

TEST(ExperimentConfigTest, BadPlannerParamIsAnError) {
  const auto dir = TempDir("bad_param");
  const auto file = WriteConfig(dir, "name: x\nscenarios: [" + ShippedScenario(1) +
                                         "]\nplanners:\n  - name: a\n    type: idm_mobil\n    "
                                         "params: {no_such_param: 1}\n");
  EXPECT_THROW(LoadExperimentConfig(file), yaml::YamlError);
}

TEST(ExperimentConfigTest, MissingScenarioFileIsAnError) {
  const auto dir = TempDir("missing_scenario");
  const auto file = WriteConfig(
      dir,
      "name: x\nscenarios: [does_not_exist.yaml]\nplanners:\n  - {name: human, type: human}\n");
  try {
    LoadExperimentConfig(file);
    FAIL() << "expected an error";
  } catch (const std::exception& error) {
    EXPECT_NE(std::string(error.what()).find("does_not_exist.yaml"), std::string::npos);
  }
}

TEST(ExperimentConfigTest, UnknownReferenceIsAnError) {
  const auto dir = TempDir("bad_reference");
  const auto file = WriteConfig(dir, SmallConfig("reference: idm\n"));
  try {
    LoadExperimentConfig(file);
    FAIL() << "expected an error";
  } catch (const yaml::YamlError& error) {
    EXPECT_NE(std::string(error.what()).find("idm_mobil"), std::string::npos) << error.what();
  }
}

TEST(ExperimentConfigTest, ConfigHashIgnoresWhereTheConfigLivesButNotWhatItSays) {
  const auto dir = TempDir("hash");
  std::filesystem::create_directories(dir / "elsewhere");
  const ExperimentConfig a = LoadExperimentConfig(WriteConfig(dir, SmallConfig()));
  const ExperimentConfig b = LoadExperimentConfig(WriteConfig(dir / "elsewhere", SmallConfig()));
  EXPECT_EQ(ConfigHash(a, 2, 7), ConfigHash(b, 2, 7));
  EXPECT_NE(ConfigHash(a, 2, 7), ConfigHash(a, 3, 7));
  EXPECT_NE(ConfigHash(a, 2, 7), ConfigHash(a, 2, 8));
  const ExperimentConfig c = LoadExperimentConfig(
      WriteConfig(dir, SmallConfig("observation_noise: {position_variance: 0.02}\n"), "c.yaml"));
  EXPECT_NE(ConfigHash(a, 2, 7), ConfigHash(c, 2, 7));
  EXPECT_EQ(ConfigHash(a, 2, 7).size(), 16u);
}

TEST(RunnerTest, ParseShard) {
  EXPECT_EQ(ParseShard("1/1"), std::make_pair(0, 1));
  EXPECT_EQ(ParseShard("3/4"), std::make_pair(2, 4));
  for (const char* bad : {"0/2", "3/2", "1/0", "1", "a/b", "1/2x", "/2"}) {
    EXPECT_THROW(ParseShard(bad), std::invalid_argument) << bad;
  }
}

TEST(RunnerTest, TraceStemKeepsSafeCharacters) {
  EXPECT_EQ(TraceStem("idm_mobil"), "idm_mobil");
  EXPECT_EQ(TraceStem("pomdp_abt[reward.R_acc=10,reward.R_vel=1e-05]"),
            "pomdp_abt_reward.R_acc=10_reward.R_vel=1e-05_");
}

TEST(RunnerTest, EndToEndOneScenarioIsDeterministic) {
  const auto dir = TempDir("end_to_end");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(dir, SmallConfig()));
  RunnerOptions options;
  options.progress = false;
  options.jobs = 1;
  options.out_dir = dir / "a";
  RunExperiment(config, options);
  options.out_dir = dir / "b";
  RunExperiment(config, options);
  for (const char* file : {"runs.csv", "summary.csv", "summary.md", "summary.tex", "compare.csv",
                           "compare.md", "compare.tex", "manifest.yaml"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "a" / file)) << file;
  }
  const RunsTable a = ReadRunsCsv(dir / "a" / "runs.csv");
  const RunsTable b = ReadRunsCsv(dir / "b" / "runs.csv");
  ASSERT_EQ(a.rows.size(), 4u);  // 2 planners x 1 scenario x 2 runs
  EXPECT_EQ(a.header, RunsCsvHeader());
  EXPECT_EQ(WithoutTimingColumns(a), WithoutTimingColumns(b));
  // The recorded human merges successfully without collision (sanity of metrics and geometry).
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    EXPECT_EQ(a.Text(r, "run_index"), std::to_string(r));  // canonical order
    EXPECT_EQ(a.Text(r, "config_hash"), ConfigHash(config, 2, 7));
    if (a.Text(r, "planner") != "human") continue;
    EXPECT_EQ(a.Text(r, "outcome"), "merged");
    EXPECT_EQ(a.Number(r, "collision"), 0.0);
  }
  // Paired design: run k of a scenario has the same observation seed for every planner.
  EXPECT_EQ(a.Text(0, "observation_seed"), a.Text(2, "observation_seed"));
  EXPECT_NE(a.Text(0, "observation_seed"), a.Text(1, "observation_seed"));
  // The manifest records the hash, jobs and CPU.
  const YAML::Node manifest = YAML::LoadFile((dir / "a" / "manifest.yaml").string());
  EXPECT_EQ(manifest["config_hash"].as<std::string>(), ConfigHash(config, 2, 7));
  EXPECT_EQ(manifest["status"].as<std::string>(), "finished");
  EXPECT_EQ(manifest["sessions"][0]["jobs"].as<int>(), 1);
  EXPECT_TRUE(manifest["sessions"][0]["cpu"].IsScalar());
  EXPECT_EQ(manifest["runs"].size(), 4u);
}

TEST(RunnerTest, ResultsDoNotDependOnTheNumberOfJobs) {
  const auto dir = TempDir("jobs");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(dir, SmallConfig("", 6)));
  RunnerOptions options;
  options.progress = false;
  options.jobs = 1;
  options.out_dir = dir / "one";
  RunExperiment(config, options);
  options.jobs = 3;  // more workers than cores: the interleaving differs from run to run
  options.out_dir = dir / "three";
  RunExperiment(config, options);
  const RunsTable one = ReadRunsCsv(dir / "one" / "runs.csv");
  const RunsTable three = ReadRunsCsv(dir / "three" / "runs.csv");
  ASSERT_EQ(one.rows.size(), 12u);
  EXPECT_EQ(WithoutTimingColumns(one), WithoutTimingColumns(three));
  const YAML::Node manifest = YAML::LoadFile((dir / "three" / "manifest.yaml").string());
  EXPECT_EQ(manifest["sessions"][0]["jobs"].as<int>(), 3);
}

TEST(RunnerTest, SelectionAndShardsTakeTheirRunsOnly) {
  const auto dir = TempDir("selection");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(dir, SmallConfig("", 3)));
  RunnerOptions options;
  options.progress = false;
  options.planners = {"idm_mobil"};
  options.out_dir = dir / "idm";
  RunExperiment(config, options);
  const RunsTable idm = ReadRunsCsv(dir / "idm" / "runs.csv");
  ASSERT_EQ(idm.rows.size(), 3u);
  for (std::size_t r = 0; r < idm.rows.size(); ++r) EXPECT_EQ(idm.Text(r, "planner"), "idm_mobil");
  EXPECT_EQ(idm.Text(0, "run_index"), "3");  // indices of the full experiment

  options.planners.clear();
  options.shard_index = 1;
  options.shard_count = 2;
  options.out_dir = dir / "shard";
  RunExperiment(config, options);
  const RunsTable shard = ReadRunsCsv(dir / "shard" / "runs.csv");
  ASSERT_EQ(shard.rows.size(), 3u);  // run_index 1, 3, 5 of 0..5
  for (std::size_t r = 0; r < shard.rows.size(); ++r) {
    EXPECT_EQ(std::stoi(shard.Text(r, "run_index")) % 2, 1);
  }

  options.shard_index = 0;
  options.shard_count = 1;
  options.planners = {"idm"};
  EXPECT_THROW(RunExperiment(config, options), std::runtime_error);
}

}  // namespace
}  // namespace merge
