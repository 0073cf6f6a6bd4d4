// The paper's POMDP-ABT planner on the shipped scenarios, from the real configs/paper.yaml
// (issue 5's "Reproduce the paper" criteria, checked per run on the first runs of the experiment):
// it merges without collision in every scenario, within 4.5 s in scenario 1 and 9 s in scenarios 2
// and 3, and in scenario 3 it holds its speed (mean acceleration before the merge, averaged over
// the runs, within +-0.25 m/s^2) and merges behind the faster vehicle that passes it. The full
// 30-run experiment is the README's main command; scripts/check_paper_results.py checks its
// runs.csv.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "experiments_test_util.h"

namespace merge {
namespace {

using testing::kSource;
using testing::TempDir;

TEST(PaperReproductionTest, PomdpAbtMeetsThePapersResultsOnItsFirstRuns) {
  const auto dir = TempDir("paper_reproduction");
  const ExperimentConfig config = LoadExperimentConfig(kSource / "configs" / "paper.yaml");
  RunnerOptions options;
  options.progress = false;
  options.jobs = 2;
  options.runs = 2;
  options.planners = {"pomdp_abt"};
  options.out_dir = dir;
  RunExperiment(config, options);

  const RunsTable table = ReadRunsCsv(dir / "runs.csv");
  ASSERT_EQ(table.rows.size(), 6u);  // 3 scenarios x 2 runs
  double let_pass_accel_sum = 0.0;
  int let_pass_runs = 0;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const std::string scenario = table.Text(r, "scenario");
    SCOPED_TRACE(scenario + " run " + table.Text(r, "run"));
    EXPECT_EQ(table.Text(r, "outcome"), "merged");
    EXPECT_EQ(table.Number(r, "success"), 1.0);
    EXPECT_EQ(table.Number(r, "collision"), 0.0);
    const double merge_time = table.Number(r, "merge_time_s");
    if (scenario == "scenario1_early_merge") {
      EXPECT_LE(merge_time, 4.5);
    } else {
      EXPECT_LE(merge_time, 9.0);
    }
    if (scenario == "scenario3_let_pass") {
      let_pass_accel_sum += table.Number(r, "mean_accel_before_merge_mps2");
      ++let_pass_runs;
      EXPECT_EQ(table.Number(r, "merged_behind_passing_vehicle"), 1.0);
    }
  }
  ASSERT_EQ(let_pass_runs, 2);
  EXPECT_LE(std::abs(let_pass_accel_sum / let_pass_runs), 0.25);
}

}  // namespace
}  // namespace merge
