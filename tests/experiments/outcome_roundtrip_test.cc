// Every termination value the runner can write into runs.csv reads back: a runs.csv row with each
// RunOutcome (including planner_crash / planner_hang, which only run_experiment --isolate writes)
// round-trips through WriteRunsCsv / ReadRunsCsv / MetricsFromColumns; and the rows of a real
// --isolate run with a planner returning NaN, one crashing and one hanging all parse back.
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "experiments/tables.h"
#include "metrics/run_metrics.h"
#include "planners/registry.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteConfig;

// Every value of RunOutcome: those ToString knows.
std::vector<RunOutcome> AllOutcomes() {
  std::vector<RunOutcome> outcomes;
  for (int i = 0; i < 64; ++i) {
    const auto outcome = static_cast<RunOutcome>(i);
    if (std::string(ToString(outcome)) != "unknown") outcomes.push_back(outcome);
  }
  return outcomes;
}

std::map<std::string, std::string> RowMap(const RunsTable& table, std::size_t row) {
  std::map<std::string, std::string> values;
  for (std::size_t c = 0; c < table.header.size(); ++c)
    values[table.header[c]] = table.rows[row][c];
  return values;
}

TEST(OutcomeRoundTripTest, EveryOutcomeRoundTripsThroughRunsCsv) {
  const std::vector<RunOutcome> outcomes = AllOutcomes();
  std::set<std::string> names;
  for (RunOutcome outcome : outcomes) names.insert(ToString(outcome));
  EXPECT_EQ(names, (std::set<std::string>{"merged", "collision", "off_road", "not_merged",
                                          "planner_error", "planner_crash", "planner_hang"}));

  RunsTable table;
  table.header = RunsCsvHeader();
  std::vector<std::vector<std::pair<std::string, std::string>>> written;
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    RunMetrics metrics;
    metrics.outcome = outcomes[i];
    metrics.planner_error = outcomes[i] == RunOutcome::kPlannerError ||
                            outcomes[i] == RunOutcome::kPlannerCrash ||
                            outcomes[i] == RunOutcome::kPlannerHang;
    std::vector<std::string> row = {"p", "p", "test", "s", "L01", "dense", "hard",
                                    std::to_string(i), std::to_string(i),
                                    "1", "2", "3", "0.1", "0123456789abcdef"};
    ASSERT_EQ(row.size(), RunKeyColumnNames().size());
    written.push_back(MetricsColumns(metrics));
    for (const auto& [name, value] : written.back()) row.push_back(value);
    table.rows.push_back(row);
  }
  const fs::path file = TempDir("outcome_roundtrip") / "runs.csv";
  WriteRunsCsv(table, file);
  const RunsTable back = ReadRunsCsv(file);
  ASSERT_EQ(back.rows.size(), outcomes.size());
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    SCOPED_TRACE(ToString(outcomes[i]));
    EXPECT_EQ(back.Text(i, "outcome"), ToString(outcomes[i]));
    const RunMetrics metrics = MetricsFromColumns(RowMap(back, i));
    EXPECT_EQ(metrics.outcome, outcomes[i]);
    EXPECT_EQ(MetricsColumns(metrics), written[i]);
    EXPECT_EQ(ParseRunOutcome(ToString(outcomes[i])), outcomes[i]);
  }
  EXPECT_FALSE(ParseRunOutcome("planner_crashed").has_value());
}

enum class Behaviour { kNaN, kCrash, kHang };

class TestPlanner : public Planner {
 public:
  explicit TestPlanner(Behaviour behaviour) : behaviour_(behaviour) {}
  std::string type() const override { return "test_outcome"; }

 protected:
  void DoReset(std::uint64_t, const ScenarioContext&) override {}
  PlanResult DoPlan(const Observation&, const PlanningBudget&) override {
    PlanResult result;
    switch (behaviour_) {
      case Behaviour::kNaN:
        result.control.a = std::nan("");
        break;
      case Behaviour::kCrash:
        ::raise(SIGSEGV);
        break;
      case Behaviour::kHang:
        while (true) ::pause();
    }
    return result;
  }

 private:
  Behaviour behaviour_;
};

TEST(OutcomeRoundTripTest, IsolatedRunsWriteRowsThatReadBack) {
  for (const auto& [type, behaviour] : std::vector<std::pair<std::string, Behaviour>>{
           {"test_outcome_nan", Behaviour::kNaN},
           {"test_outcome_crash", Behaviour::kCrash},
           {"test_outcome_hang", Behaviour::kHang}}) {
    const Behaviour kind = behaviour;
    RegisterPlannerForTesting({type, "misbehaves (tests only)", [kind](const yaml::RawNode&) {
                                 return std::make_unique<TestPlanner>(kind);
                               }});
  }
  const fs::path dir = TempDir("outcome_isolate");
  const std::string scenario =
      (testing::kSource / "tests" / "bad_inputs" / "scenarios" / "small.yaml").string();
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(
      dir, "name: outcomes\nruns: 1\nwrite_traces: false\ncontrol_period_s: 0.04\nscenarios: [" +
               scenario +
               "]\nplanners:\n  - {name: human, type: human}\n"
               "  - {name: nan, type: test_outcome_nan}\n"
               "  - {name: crash, type: test_outcome_crash}\n"
               "  - {name: hang, type: test_outcome_hang}\n"));
  RunnerOptions options;
  options.progress = false;
  options.isolate = true;
  options.run_timeout_s = 1.0;
  options.jobs = 2;
  options.out_dir = dir / "out";
  RunExperiment(config, options);
  const RunsTable runs = ReadRunsCsv(dir / "out" / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 4u);
  std::map<std::string, RunOutcome> outcome_of;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const RunMetrics metrics = MetricsFromColumns(RowMap(runs, r));
    outcome_of[runs.Text(r, "planner")] = metrics.outcome;
    if (runs.Text(r, "planner") != "human") {
      EXPECT_TRUE(metrics.planner_error);
    }
  }
  EXPECT_EQ(outcome_of.at("nan"), RunOutcome::kPlannerError);
  EXPECT_EQ(outcome_of.at("crash"), RunOutcome::kPlannerCrash);
  EXPECT_EQ(outcome_of.at("hang"), RunOutcome::kPlannerHang);
  EXPECT_EQ(outcome_of.at("human"), RunOutcome::kNotMerged);  // 0.12 s: too short to merge
}

}  // namespace
}  // namespace merge
