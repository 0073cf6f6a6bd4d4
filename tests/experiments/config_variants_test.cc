// The sweep section: variant names and order in both modes, swept values reaching the planner's
// strict params reader and the simulation, the paired design across variants, the manifest's
// params, and config errors at the offending value's line.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::ShippedScenario;
using testing::TempDir;
using testing::WriteConfig;

std::string Base(int runs = 2) {
  return "name: sweep\nseed: 3\nruns: " + std::to_string(runs) +
         "\nwrite_traces: false\nscenarios: [" + ShippedScenario(1) +
         "]\nplanners:\n  - {name: human, type: human}\n"
         "  - name: idm_mobil\n    type: idm_mobil\n    control_period_s: 0.2\n"
         "    params: {keep_min_gap_m: 0.3}\n";
}

std::vector<std::string> Names(const ExperimentConfig& config) {
  std::vector<std::string> names;
  for (const PlannerVariant& v : config.variants) names.push_back(v.name);
  return names;
}

TEST(SweepTest, NoSweepGivesOneVariantPerPlanner) {
  const auto dir = TempDir("sweep_none");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(dir, Base()));
  EXPECT_EQ(Names(config), (std::vector<std::string>{"human", "idm_mobil"}));
  EXPECT_DOUBLE_EQ(config.variants[1].control_period, 0.2);
  EXPECT_DOUBLE_EQ(config.variants[1].budget_ms, 200.0);
  EXPECT_EQ(config.ReferenceVariant(), "human");
}

TEST(SweepTest, OneAtATimeNamesOrderAndEffectiveValues) {
  const auto dir = TempDir("sweep_oat");
  const std::string sweep =
      "sweep:\n  mode: one_at_a_time\n  parameters:\n"
      "    - {planner: idm_mobil, param: keep_min_gap_m, values: [0.1, 5e-1]}\n"
      "    - {setting: observation_noise.position_variance, values: [0.25]}\n"
      "    - {planner: idm_mobil, setting: control_period_s, values: [0.5]}\n"
      "    - {planner: idm_mobil, setting: vehicle_limits.dtheta_max_deg, values: [3]}\n";
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(dir, Base() + sweep));
  EXPECT_EQ(
      Names(config),
      (std::vector<std::string>{
          "human", "idm_mobil", "idm_mobil[keep_min_gap_m=0.1]", "idm_mobil[keep_min_gap_m=0.5]",
          "idm_mobil[observation_noise.position_variance=0.25]", "idm_mobil[control_period_s=0.5]",
          "idm_mobil[vehicle_limits.dtheta_max_deg=3]"}));
  const auto& v = config.variants;
  EXPECT_DOUBLE_EQ(v[2].entry.params.node["keep_min_gap_m"].as<double>(), 0.1);
  EXPECT_DOUBLE_EQ(v[1].entry.params.node["keep_min_gap_m"].as<double>(), 0.3);  // base untouched
  EXPECT_DOUBLE_EQ(v[4].simulation.noise.position_variance, 0.25);
  EXPECT_DOUBLE_EQ(v[1].simulation.noise.position_variance, 0.01);
  EXPECT_DOUBLE_EQ(v[5].control_period, 0.5);  // replaces the entry's own 0.2
  EXPECT_DOUBLE_EQ(v[5].budget_ms, 500.0);
  EXPECT_NEAR(v[6].simulation.limits.dtheta_max, 3.0 * yaml::kRadiansPerDegree, 1e-15);
  EXPECT_EQ(
      v[6].assignments,
      (std::vector<std::pair<std::string, std::string>>{{"vehicle_limits.dtheta_max_deg", "3"}}));

  // End to end: rows per variant, the variant column, the swept period in effect, seeds paired.
  RunnerOptions options;
  options.progress = false;
  options.out_dir = dir / "out";
  RunExperiment(config, options);
  const RunsTable runs = ReadRunsCsv(dir / "out" / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 14u);  // 7 variants x 2 runs
  std::map<std::string, int> steps;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    EXPECT_EQ(runs.Text(r, "variant"), v[r / 2].name);
    EXPECT_EQ(runs.Text(r, "planner"), v[r / 2].entry.name);
    // Run k sees the same observation noise stream in every variant; variants of a planner
    // share its own stream too.
    EXPECT_EQ(runs.Text(r, "observation_seed"), runs.Text(r % 2, "observation_seed"));
    if (r >= 2) {
      EXPECT_EQ(runs.Text(r, "planner_seed"), runs.Text(2 + r % 2, "planner_seed"));
    }
    steps[runs.Text(r, "variant")] = static_cast<int>(runs.Number(r, "steps"));
  }
  EXPECT_EQ(runs.Text(10, "control_period_s"), "0.5");
  EXPECT_GT(steps["idm_mobil"], 2 * steps["idm_mobil[control_period_s=0.5]"]);

  // The manifest lists every variant with its effective params and what was swept.
  const YAML::Node manifest = YAML::LoadFile((dir / "out" / "manifest.yaml").string());
  const YAML::Node variants = manifest["config"]["variants"];
  ASSERT_EQ(variants.size(), 7u);
  EXPECT_EQ(variants[3]["name"].as<std::string>(), "idm_mobil[keep_min_gap_m=0.5]");
  EXPECT_DOUBLE_EQ(variants[3]["params"]["keep_min_gap_m"].as<double>(), 0.5);
  EXPECT_EQ(variants[3]["swept"]["keep_min_gap_m"].as<std::string>(), "0.5");
  EXPECT_DOUBLE_EQ(variants[4]["settings"]["observation_noise"]["position_variance"].as<double>(),
                   0.25);
}

TEST(SweepTest, GridIsTheCartesianProductWithQuotedNamesInRunsCsv) {
  const auto dir = TempDir("sweep_grid");
  const std::string sweep =
      "sweep:\n  mode: grid\n  include_base: false\n  parameters:\n"
      "    - {planner: idm_mobil, param: keep_min_gap_m, values: [0.1, 0.5]}\n"
      "    - {planner: idm_mobil, param: keep_brake_mps2, values: [0.1, 0.4]}\n"
      "    - {setting: control_period_s, values: [0.25]}\n";
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(dir, Base(1) + sweep));
  EXPECT_EQ(Names(config),
            (std::vector<std::string>{
                "human",  // settings do not apply to the human reference; it runs as it is
                "idm_mobil[keep_min_gap_m=0.1,keep_brake_mps2=0.1,control_period_s=0.25]",
                "idm_mobil[keep_min_gap_m=0.1,keep_brake_mps2=0.4,control_period_s=0.25]",
                "idm_mobil[keep_min_gap_m=0.5,keep_brake_mps2=0.1,control_period_s=0.25]",
                "idm_mobil[keep_min_gap_m=0.5,keep_brake_mps2=0.4,control_period_s=0.25]"}));
  EXPECT_DOUBLE_EQ(config.variants[3].entry.params.node["keep_brake_mps2"].as<double>(), 0.1);
  EXPECT_DOUBLE_EQ(config.variants[3].entry.params.node["keep_min_gap_m"].as<double>(), 0.5);
  EXPECT_EQ(config.ReferenceVariant(), "human");

  RunnerOptions options;
  options.progress = false;
  options.out_dir = dir / "out";
  RunExperiment(config, options);
  const RunsTable runs = ReadRunsCsv(dir / "out" / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 5u);
  EXPECT_EQ(runs.Text(4, "variant"), config.variants[4].name);  // commas survive the CSV
}

TEST(SweepTest, NestedParamPathsAreCreated) {
  const auto dir = TempDir("sweep_nested");
  // idm_mobil has no nested params: the planner's strict reader must reject the created mapping,
  // naming the sweep value's line, which shows the path was set where the planner reads it.
  const std::string sweep =
      "sweep:\n  parameters:\n    - planner: idm_mobil\n      param: reward.R_acc\n"
      "      values: [10]\n";
  const auto file = WriteConfig(dir, Base() + sweep);
  try {
    LoadExperimentConfig(file);
    FAIL() << "expected an error";
  } catch (const yaml::YamlError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(file.string() + ":16:"), std::string::npos) << message;
    EXPECT_NE(message.find("sweep.parameters[0].values[0]"), std::string::npos) << message;
    EXPECT_NE(message.find("reward"), std::string::npos) << message;
  }
}

TEST(SweepTest, AnOutOfRangeValueIsReportedAtItsLine) {
  const auto dir = TempDir("sweep_bad_value");
  const std::string sweep =
      "sweep:\n  parameters:\n    - planner: idm_mobil\n      param: keep_min_gap_m\n"
      "      values:\n        - 0.2\n        - -5\n";
  const auto file = WriteConfig(dir, Base() + sweep);
  try {
    LoadExperimentConfig(file);
    FAIL() << "expected an error";
  } catch (const yaml::YamlError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(file.string() + ":18:"), std::string::npos) << message;
    EXPECT_NE(message.find("sweep.parameters[0].values[1]"), std::string::npos) << message;
    EXPECT_NE(message.find("keep_min_gap_m"), std::string::npos) << message;
  }
}

TEST(SweepTest, MisconfiguredParametersAreErrors) {
  const auto dir = TempDir("sweep_errors");
  struct Case {
    std::string parameter;
    std::string expected_in_message;
  };
  const std::vector<Case> cases = {
      {"{setting: control_period, values: [1]}", "observation_noise.position_variance"},
      {"{param: keep_min_gap_m, values: [1]}", "'planner'"},
      {"{planner: idm, param: keep_min_gap_m, values: [1]}", "idm_mobil"},
      {"{planner: human, param: x, values: [1]}", "human"},
      {"{planner: idm_mobil, param: keep_min_gap_m, setting: budget_ms, values: [1]}",
       "exactly one"},
      {"{setting: budget_ms, values: []}", "non-empty"},
      {"{setting: budget_ms, values: [-5]}", "positive"},
      {"{setting: observation_noise.heading_variance, values: [x]}", "non-negative"},
      {"{planner: idm_mobil, param: keep_min_gap_m, values: [0.2, 2e-1]}",
       "distinct variant names"},
  };
  for (const Case& c : cases) {
    const auto file =
        WriteConfig(dir, Base() + "sweep:\n  parameters:\n    - " + c.parameter + "\n");
    try {
      LoadExperimentConfig(file);
      ADD_FAILURE() << "expected an error for " << c.parameter;
    } catch (const yaml::YamlError& error) {
      EXPECT_NE(std::string(error.what()).find(c.expected_in_message), std::string::npos)
          << c.parameter << ": " << error.what();
    }
  }
}

}  // namespace
}  // namespace merge
