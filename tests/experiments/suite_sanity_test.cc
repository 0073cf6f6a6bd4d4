// The scenario suite as the shipped configs use it (configs/suite_human.yaml): generated into
// cache/suite on first use and checked against configs/suite/manifest.txt; at least 300
// scenarios, at least 60 per tier, both splits and every regime present; and the recorded human,
// replayed, succeeds in at least 99 % of them with no at-fault collision (otherwise the miner or
// the generated data is wrong). With the recorded human as the ego, hybrid traffic is the replay:
// every vehicle at every frame where the recording has it; and model-driven traffic, reactive or
// hybrid, never overlaps, with the human and with a rule planner as the ego (issue 33).

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "experiments_test_util.h"
#include "simulation/simulator.h"

namespace merge {
namespace {

using testing::kSource;
using testing::TempDir;

TEST(SuiteSanityTest, HumanReplaySucceedsInAtLeast99PercentOfTheSuite) {
  const auto dir = TempDir("suite_sanity_" + std::to_string(::getpid()));
  const ExperimentConfig config = LoadExperimentConfig(kSource / "configs" / "suite_human.yaml");
  ASSERT_GE(config.scenarios.size(), 300u);
  std::map<std::string, int> tiers;
  std::set<std::string> regimes, splits;
  for (const ScenarioSpec& spec : config.scenarios) {
    ++tiers[spec.Label("tier")];
    regimes.insert(spec.Label("regime"));
    splits.insert(spec.Label("split"));
  }
  EXPECT_GE(tiers["easy"], 60);
  EXPECT_GE(tiers["medium"], 60);
  EXPECT_GE(tiers["hard"], 60);
  EXPECT_EQ(tiers.size(), 3u);
  EXPECT_EQ(regimes, (std::set<std::string>{"free", "dense", "congested", "trucks"}));
  EXPECT_EQ(splits, (std::set<std::string>{"dev", "test"}));

  RunnerOptions options;
  options.progress = false;
  options.jobs = 2;
  options.out_dir = dir;
  RunExperiment(config, options);
  const RunsTable table = ReadRunsCsv(dir / "runs.csv");
  ASSERT_EQ(table.rows.size(), config.scenarios.size());
  int successes = 0;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    SCOPED_TRACE(table.Text(r, "scenario"));
    EXPECT_EQ(table.Number(r, "at_fault_collision"), 0.0);
    if (table.Number(r, "success") == 1.0) ++successes;
  }
  EXPECT_GE(successes, 0.99 * static_cast<double>(table.rows.size()))
      << successes << " of " << table.rows.size();
  std::filesystem::remove_all(dir);
}

// Hybrid's vehicles follow their recording until the ego's presence changes what they would do; a
// recorded human as the ego changes nothing, so no vehicle may leave its record.
TEST(SuiteSanityTest, HybridTrafficWithTheRecordedHumanIsTheReplay) {
  const ExperimentConfig config = LoadExperimentConfig(kSource / "configs" / "suite_human.yaml");
  ASSERT_GE(config.scenarios.size(), 300u);
  RecordingCache cache;
  SimulationSettings settings;
  settings.replay_recorded_ego = true;
  settings.traffic.mode = TrafficMode::kHybrid;
  settings.traffic_seed = 7;
  int frames_compared = 0;
  for (const ScenarioSpec& spec : config.scenarios) {
    SCOPED_TRACE(spec.name);
    const std::shared_ptr<const LoadedScenario> scenario =
        LoadedScenario::Load(spec, &cache, settings.traffic);
    const SimulationTrace trace = RunClosedLoop(*scenario, settings, Controller(), 1);
    ASSERT_EQ(trace.traffic, "hybrid");
    EXPECT_TRUE(trace.collisions.empty());
    EXPECT_TRUE(trace.traffic_collisions.empty());
    for (std::size_t k = 0; k < trace.others.size(); ++k) {
      const std::vector<AgentSample>& simulated = trace.others[k];
      const std::vector<AgentSample>& recorded = scenario->replay()[k];
      ASSERT_EQ(simulated.size(), recorded.size()) << "frame " << k;
      for (std::size_t i = 0; i < simulated.size(); ++i) {
        ASSERT_EQ(simulated[i].track_id, recorded[i].track_id) << "frame " << k;
        ASSERT_FALSE(simulated[i].reactive) << "track " << simulated[i].track_id << " frame " << k;
        ASSERT_LE(std::hypot(simulated[i].x - recorded[i].x, simulated[i].y - recorded[i].y), 0.01)
            << "track " << simulated[i].track_id << " frame " << k;
      }
      ++frames_compared;
    }
  }
  EXPECT_GT(frames_compared, 0);
}

// No vehicle passes through another: traffic_collisions is 0 in every run, reactive (the human and
// idm_mobil as the ego) and hybrid (idm_mobil; the human there is the replay, tested above).
TEST(SuiteSanityTest, ModelDrivenTrafficNeverOverlaps) {
  const auto dir = TempDir("suite_overlaps_" + std::to_string(::getpid()));
  for (const char* mode : {"reactive", "hybrid"}) {
    SCOPED_TRACE(mode);
    const std::string planners =
        std::string(mode) == "reactive"
            ? "  - {name: human, type: human}\n  - {name: idm_mobil, type: idm_mobil, "
              "control_period_s: 0.1}\n"
            : "  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.1}\n";
    const std::string yaml = std::string("name: suite_overlaps\nseed: 1\nruns: 1\n") +
                             "write_traces: false\ntraffic: {mode: " + mode +
                             "}\nsuite:\n  cache: ../cache/suite\n  manifest: suite/manifest.txt\n"
                             "scenarios:\n  - {index: ../cache/suite/scenarios/index.csv}\n"
                             "planners:\n" +
                             planners;
    const ExperimentConfig config =
        ParseExperimentConfig(yaml, kSource / "configs" / "suite_overlaps.yaml");
    ASSERT_GE(config.scenarios.size(), 300u);
    RunnerOptions options;
    options.progress = false;
    options.jobs = 2;
    options.out_dir = dir / mode;
    RunExperiment(config, options);
    const RunsTable table = ReadRunsCsv(dir / mode / "runs.csv");
    ASSERT_EQ(table.rows.size(), config.scenarios.size() * config.planners.size());
    int human_runs = 0, human_successes = 0;
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
      EXPECT_EQ(table.Number(r, "traffic_collisions"), 0.0)
          << table.Text(r, "planner") << " in " << table.Text(r, "scenario");
      EXPECT_EQ(table.Number(r, "recorded_overlaps"), 0.0)
          << table.Text(r, "planner") << " in " << table.Text(r, "scenario");
      if (table.Text(r, "planner") == "human") {
        ++human_runs;
        human_successes += table.Number(r, "success") == 1.0 ? 1 : 0;
      }
    }
    // Reactive traffic reproduces the recording (issue 33): the recorded human driving its own
    // path among vehicles model-driven from their first frame succeeds in at least 97 % of the
    // merges (335 of 341 with record tracking; 87 % of the test split without it).
    if (human_runs > 0) {
      EXPECT_GE(human_successes, 0.97 * human_runs) << human_successes << " of " << human_runs;
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace merge
