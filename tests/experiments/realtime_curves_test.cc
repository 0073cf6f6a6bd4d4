// scripts/realtime_curves.py on a small budget sweep (the shape of configs/realtime.yaml): one row
// per planner and budget with the run and per-call columns, the smallest-budget table, a figure
// per planner; a results folder without budget variants is refused.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "experiments/experiment_config.h"
#include "experiments/runs_table.h"
#include "experiments/runner.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::kSource;
using testing::ReadText;
using testing::Shell;
using testing::ShippedScenario;
using testing::TempDir;
using testing::WriteConfig;

std::string Python() {
  return "if [ -x /usr/bin/python3 ]; then P=/usr/bin/python3; else P=python3; fi; $P ";
}

TEST(RealtimeCurvesTest, BudgetSweepGivesCurvesTablesAndFigures) {
  const auto dir = TempDir("realtime_curves");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(
      dir, "name: rt\nseed: 3\nruns: 1\nwrite_traces: true\nscenarios: [" + ShippedScenario(1) +
               "]\nplanners:\n"
               "  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.2}\n"
               "  - {name: pomdp_abt, type: pomdp_abt, params: {solver: {episodes: 0, particles: "
               "100}}}\n"
               "sweep:\n  mode: grid\n  include_base: false\n  parameters:\n"
               "    - {setting: budget_ms, values: [5, 20]}\n"));
  RunnerOptions options;
  options.progress = false;
  options.out_dir = dir / "results";
  RunExperiment(config, options);

  const std::string script = (kSource / "scripts" / "realtime_curves.py").string();
  ASSERT_EQ(Shell(Python() + script + " " + options.out_dir.string() + " --reference-ms 20",
                  dir / "curves.log"),
            0)
      << ReadText(dir / "curves.log");
  const auto out = options.out_dir / "realtime";
  const RunsTable curves = ReadRunsCsv(out / "curves.csv");
  ASSERT_EQ(curves.rows.size(), 4u);
  std::map<std::string, int> rows_per_planner;
  for (std::size_t r = 0; r < curves.rows.size(); ++r) {
    ++rows_per_planner[curves.Text(r, "planner")];
    const double budget = curves.Number(r, "budget_ms");
    EXPECT_TRUE(budget == 5.0 || budget == 20.0) << budget;
    EXPECT_EQ(curves.Text(r, "runs"), "1");
    // Every call of the run was read from its plan trace.
    EXPECT_GT(curves.Number(r, "calls"), 5.0) << curves.Text(r, "planner");
    const double share = curves.Number(r, "over_10pct");
    EXPECT_GE(share, 0.0);
    EXPECT_LE(share, 1.0);
  }
  EXPECT_EQ(rows_per_planner["idm_mobil"], 2);
  EXPECT_EQ(rows_per_planner["pomdp_abt"], 2);
  const std::string smallest = ReadText(out / "smallest_budget.md");
  EXPECT_NE(smallest.find("| idm_mobil |"), std::string::npos) << smallest;
  EXPECT_NE(smallest.find("| pomdp_abt |"), std::string::npos) << smallest;
  EXPECT_NE(ReadText(out / "budgets.md").find("| pomdp_abt | 20 |"), std::string::npos);
  for (const char* planner : {"idm_mobil", "pomdp_abt"}) {
    const auto png = out / (std::string(planner) + ".png");
    ASSERT_TRUE(std::filesystem::exists(png)) << png;
    EXPECT_GT(std::filesystem::file_size(png), 10000u) << png;
  }

  // A folder without budget variants: a clear refusal, non-zero.
  const auto plain = TempDir("realtime_curves_plain");
  WriteConfig(plain, "planner,variant\nidm_mobil,idm_mobil\n", "runs.csv");
  EXPECT_NE(Shell(Python() + script + " " + plain.string(), plain / "log"), 0);
  EXPECT_NE(ReadText(plain / "log").find("no variant named"), std::string::npos);
}

}  // namespace
}  // namespace merge
