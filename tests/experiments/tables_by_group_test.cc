// The tables by tier and by regime and the failure taxonomy (experiments/tables.h) on a small
// hand-made runs.csv with hand-computed numbers; no by-tier tables without labels; the labels
// of a scenario file reaching runs.csv and the tables through run_experiment.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "experiments/experiment_config.h"
#include "experiments/inference.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "experiments/tables.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::ReadText;

// A folder of this test alone (ctest runs every test as its own process, in parallel).
fs::path TestDir() {
  return testing::TempDir(std::string("tables_by_group_") +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                          std::to_string(::getpid()));
}

struct Scenario {
  std::string name, tier, regime;
};

// s1..s6 with their labels: tiers easy, hard, hard, none, extreme, beyond; regimes sparse, dense,
// sparse, dense, dense, none.
const std::map<std::string, Scenario>& Scenarios() {
  static const std::map<std::string, Scenario> kScenarios = {
      {"s1", {"s1", "easy", "sparse"}}, {"s2", {"s2", "hard", "dense"}},
      {"s3", {"s3", "hard", "sparse"}}, {"s4", {"s4", "", "dense"}},
      {"s5", {"s5", "extreme", "dense"}}, {"s6", {"s6", "beyond", ""}}};
  return kScenarios;
}

// One run: a successful merge unless `values` says otherwise.
std::map<std::string, std::string> Run(const std::string& variant, const std::string& scenario,
                                       int run, std::map<std::string, std::string> values = {}) {
  std::map<std::string, std::string> row = {
      {"planner", variant}, {"variant", variant}, {"type", "t"}, {"scenario", scenario},
      {"tier", Scenarios().at(scenario).tier}, {"regime", Scenarios().at(scenario).regime},
      {"location", "L01"}, {"run", std::to_string(run)}, {"control_period_s", "0.5"},
      {"outcome", "merged"}, {"success", "1"}, {"merged", "1"}, {"collision", "0"},
      {"at_fault_collision", "0"}, {"off_road", "0"}, {"planner_error", "0"},
      {"collision_t_s", "nan"}, {"collision_kind", ""}, {"merge_time_s", "4"},
      {"min_ttc_s", "5"}, {"comfortable", "1"}, {"duration_s", "10"}};
  for (auto& [column, value] : values) row[column] = value;
  return row;
}

const std::map<std::string, std::string> kFailed = {{"success", "0"}, {"merged", "0"},
                                                    {"merge_time_s", "nan"}, {"comfortable", "0"}};

std::map<std::string, std::string> With(std::map<std::string, std::string> values) {
  for (const auto& [column, value] : kFailed) values.emplace(column, value);
  return values;
}

// The runs, in run_index order. Variant a:
//   s1 (easy, sparse):  run 0 merged in 3 s, TTC inf; run 1 merged in 5 s, TTC 2, uncomfortable
//   s2 (hard, dense):   run 0 at-fault ego_front collision at 4.5 s, TTC 0; run 1 not merged,
//                       TTC 3; run 2 at-fault ego_front collision at 2.25 s, TTC 0.5
//   s3 (hard, sparse):  run 0 merged in 6 s, TTC 1; run 1 planner_hang (numbers undefined)
//   s4 (-, dense):      run 0 off road at 3.2 s, TTC 4; run 1 merged at 7 s past the lane end
// Variant b: every run merged in 4 s, TTC 5, except s2 run 1, hit from behind at 2 s (TTC 0.2).
RunsTable Runs(const std::vector<std::string>& header = RunsCsvHeader()) {
  const std::vector<std::map<std::string, std::string>> rows = {
      Run("a", "s1", 0, {{"merge_time_s", "3"}, {"min_ttc_s", "inf"}}),
      Run("a", "s1", 1, {{"merge_time_s", "5"}, {"min_ttc_s", "2"}, {"comfortable", "0"}}),
      Run("b", "s1", 0),
      Run("b", "s1", 1),
      Run("a", "s2", 0,
          With({{"outcome", "collision"},
                {"collision", "1"},
                {"at_fault_collision", "1"},
                {"collision_kind", "ego_front"},
                {"collision_t_s", "4.5"},
                {"duration_s", "4.5"},
                {"min_ttc_s", "0"}})),
      Run("a", "s2", 1, With({{"outcome", "not_merged"}, {"min_ttc_s", "3"}})),
      Run("a", "s2", 2,
          With({{"outcome", "collision"},
                {"collision", "1"},
                {"at_fault_collision", "1"},
                {"collision_kind", "ego_front"},
                {"collision_t_s", "2.25"},
                {"duration_s", "2.25"},
                {"min_ttc_s", "0.5"}})),
      Run("b", "s2", 0),
      Run("b", "s2", 1,
          With({{"outcome", "collision"},
                {"collision", "1"},
                {"collision_kind", "rear_end_by_other"},
                {"collision_t_s", "2"},
                {"duration_s", "2"},
                {"min_ttc_s", "0.2"}})),
      Run("a", "s3", 0, {{"merge_time_s", "6"}, {"min_ttc_s", "1"}}),
      Run("a", "s3", 1,
          With({{"outcome", "planner_hang"},
                {"planner_error", "1"},
                {"min_ttc_s", "nan"},
                {"duration_s", "nan"}})),
      Run("b", "s3", 0),
      Run("b", "s3", 1),
      Run("a", "s4", 0,
          With({{"outcome", "off_road"},
                {"off_road", "1"},
                {"duration_s", "3.2"},
                {"min_ttc_s", "4"}})),
      Run("a", "s4", 1, {{"success", "0"}, {"merge_time_s", "7"}, {"remaining_lane_m", "-3"}}),
      Run("b", "s4", 0),
      Run("b", "s4", 1),
      Run("b", "s5", 0),
      Run("b", "s6", 0),
  };
  RunsTable table;
  table.header = header;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    std::vector<std::string> row(header.size(), "nan");
    for (std::size_t c = 0; c < header.size(); ++c) {
      const auto it = rows[i].find(header[c]);
      if (it != rows[i].end()) row[c] = it->second;
      if (header[c] == "run_index") row[c] = std::to_string(i);
    }
    table.rows.push_back(std::move(row));
  }
  return table;
}

const SummaryRow& RowOf(const std::vector<SummaryRow>& rows, const std::string& group,
                        const std::string& variant) {
  for (const SummaryRow& row : rows) {
    if (row.group == group && row.variant == variant) return row;
  }
  throw std::logic_error("no row " + group + "/" + variant);
}

void ExpectRate(const SummaryRow& row, const std::string& metric, int successes, int n) {
  SCOPED_TRACE(row.group + "/" + row.variant + " " + metric);
  const MetricSummary& m = row.metrics.at(metric);
  EXPECT_TRUE(m.is_rate);
  EXPECT_EQ(m.n, n);
  EXPECT_DOUBLE_EQ(m.mean, static_cast<double>(successes) / n);
  const Interval wilson = WilsonInterval(successes, n);
  EXPECT_NEAR(m.ci.low, wilson.low, 1e-15);
  EXPECT_NEAR(m.ci.high, wilson.high, 1e-15);
}

TEST(TablesByGroupTest, TiersPoolTheirScenariosInTierOrder) {
  const std::vector<SummaryRow> rows = Summarize(Runs(), {}, "tier");
  std::vector<std::string> order;
  for (const SummaryRow& row : rows) order.push_back(row.group + "/" + row.variant);
  // easy, medium, hard first, then the others alphabetically, runs without a tier last.
  EXPECT_EQ(order, (std::vector<std::string>{"easy/a", "easy/b", "hard/a", "hard/b", "beyond/b",
                                             "extreme/b", "/a", "/b"}));

  // hard/a: s2 runs 0-2 and s3 runs 0-1.
  const SummaryRow& hard = RowOf(rows, "hard", "a");
  EXPECT_EQ(hard.scenarios, 2);
  EXPECT_EQ(hard.runs, 5);
  ExpectRate(hard, "success", 1, 5);
  ExpectRate(hard, "at_fault_collision", 2, 5);
  ExpectRate(hard, "not_merged", 1, 5);
  ExpectRate(hard, "off_road", 0, 5);
  ExpectRate(hard, "timeout", 1, 5);
  ExpectRate(hard, "comfortable", 1, 5);
  const MetricSummary& merge = hard.metrics.at("merge_time_s");
  EXPECT_EQ(merge.n, 1);
  EXPECT_DOUBLE_EQ(merge.mean, 6.0);
  EXPECT_DOUBLE_EQ(merge.ci.low, 6.0);
  const MetricSummary& ttc = hard.metrics.at("min_ttc_s");
  EXPECT_EQ(ttc.n, 4);  // the hung run has none
  EXPECT_DOUBLE_EQ(ttc.mean, (0.0 + 3.0 + 0.5 + 1.0) / 4.0);
  EXPECT_NEAR(ttc.sd, std::sqrt((1.265625 + 3.515625 + 0.390625 + 0.015625) / 3.0), 1e-12);
  EXPECT_GE(ttc.ci.low, 0.0);
  EXPECT_LE(ttc.ci.low, ttc.mean);
  EXPECT_GE(ttc.ci.high, ttc.mean);
  EXPECT_LE(ttc.ci.high, 3.0);
  EXPECT_EQ(hard.outcomes.at("collision"), 2);
  EXPECT_EQ(hard.outcomes.at("planner_hang"), 1);

  // easy/a: s1 alone; the inf TTC counts as the 5 s horizon.
  const SummaryRow& easy = RowOf(rows, "easy", "a");
  EXPECT_EQ(easy.scenarios, 1);
  ExpectRate(easy, "success", 2, 2);
  ExpectRate(easy, "comfortable", 1, 2);
  EXPECT_DOUBLE_EQ(easy.metrics.at("merge_time_s").mean, 4.0);
  EXPECT_DOUBLE_EQ(easy.metrics.at("min_ttc_s").mean, 3.5);

  // hard/b: s2 and s3, one not-at-fault collision.
  const SummaryRow& hard_b = RowOf(rows, "hard", "b");
  EXPECT_EQ(hard_b.runs, 4);
  ExpectRate(hard_b, "success", 3, 4);
  ExpectRate(hard_b, "at_fault_collision", 0, 4);
  ExpectRate(hard_b, "timeout", 0, 4);
}

TEST(TablesByGroupTest, RegimesInFirstAppearanceOrder) {
  const std::vector<SummaryRow> rows = Summarize(Runs(), {}, "regime");
  std::vector<std::string> order;
  for (const SummaryRow& row : rows) order.push_back(row.group + "/" + row.variant);
  EXPECT_EQ(order, (std::vector<std::string>{"sparse/a", "sparse/b", "dense/a", "dense/b", "/b"}));
  // dense/a: s2 runs 0-2 and s4 runs 0-1.
  const SummaryRow& dense = RowOf(rows, "dense", "a");
  EXPECT_EQ(dense.scenarios, 2);
  EXPECT_EQ(dense.runs, 5);
  ExpectRate(dense, "success", 0, 5);
  ExpectRate(dense, "at_fault_collision", 2, 5);
  ExpectRate(dense, "not_merged", 1, 5);
  ExpectRate(dense, "off_road", 1, 5);
  ExpectRate(dense, "timeout", 0, 5);
  EXPECT_EQ(dense.metrics.at("merge_time_s").n, 1);  // merged past the lane end, in 7 s
  EXPECT_DOUBLE_EQ(dense.metrics.at("merge_time_s").mean, 7.0);
  EXPECT_DOUBLE_EQ(dense.metrics.at("min_ttc_s").mean, (0.0 + 3.0 + 0.5 + 4.0 + 5.0) / 5.0);
  // sparse/b: s1 and s3, all merged; dense/b: s2, s4, s5 (5 runs).
  EXPECT_EQ(RowOf(rows, "sparse", "b").runs, 4);
  EXPECT_EQ(RowOf(rows, "dense", "b").scenarios, 3);
  EXPECT_EQ(RowOf(rows, "dense", "b").runs, 5);
}

TEST(TablesByGroupTest, WritesByTierAndByRegimeFiles) {
  const fs::path dir = TestDir();
  WriteTables(Runs(), dir);
  for (const char* stem : {"summary_by_tier", "summary_by_regime"}) {
    for (const char* extension : {".csv", ".md", ".tex"}) {
      EXPECT_TRUE(fs::exists(dir / (std::string(stem) + extension))) << stem << extension;
    }
  }
  const RunsTable csv = ReadRunsCsv(dir / "summary_by_tier.csv");
  ASSERT_GE(csv.header.size(), 7u);
  EXPECT_EQ(std::vector<std::string>(csv.header.begin(), csv.header.begin() + 7),
            (std::vector<std::string>{"tier", "variant", "planner", "type", "control_period_s",
                                      "scenarios", "runs"}));
  ASSERT_EQ(csv.rows.size(), 8u);
  EXPECT_EQ(csv.Text(2, "tier"), "hard");
  EXPECT_EQ(csv.Text(2, "variant"), "a");
  EXPECT_EQ(csv.Text(2, "scenarios"), "2");
  EXPECT_EQ(csv.Text(2, "runs"), "5");
  EXPECT_EQ(csv.Text(2, "success_rate"), "0.2");
  EXPECT_EQ(csv.Text(2, "at_fault_collision_rate"), "0.4");
  EXPECT_EQ(csv.Text(2, "not_merged_rate"), "0.2");
  EXPECT_EQ(csv.Text(2, "timeout_rate"), "0.2");
  EXPECT_EQ(csv.Text(2, "off_road_rate"), "0");
  EXPECT_EQ(csv.Text(2, "outcome_planner_hang"), "1");
  EXPECT_EQ(csv.Text(2, "min_ttc_s_n"), "4");
  EXPECT_EQ(csv.Text(2, "min_ttc_s_mean"), "1.125");
  EXPECT_EQ(csv.Text(2, "merge_time_s_mean"), "6");
  EXPECT_NEAR(csv.Number(2, "success_ci_low"), WilsonInterval(1, 5).low, 1e-6);
  EXPECT_EQ(csv.Text(6, "tier"), "");  // s4 has no tier

  const std::string md = ReadText(dir / "summary_by_tier.md");
  EXPECT_THAT(
      md,
      HasSubstr(
          "| tier | planner | period [s] | scenarios | runs | success | ego failure | "
          "at fault | excused | not merged | off road | timeout | merge time [s] | min TTC [s] | "
          "comfortable |"));
  EXPECT_THAT(md, HasSubstr("| hard | a | 0.50 | 2 | 5 | 20% [4, 62] | – | 40% [12, 77] | – | "
                            "20% [4, 62] |"));
  EXPECT_THAT(md, HasSubstr("| (none) | a | 0.50 | 1 | 2 |"));
  EXPECT_LT(md.find("| easy |"), md.find("| hard |"));
  EXPECT_LT(md.find("| hard |"), md.find("| beyond |"));
  EXPECT_LT(md.find("| beyond |"), md.find("| extreme |"));
  EXPECT_LT(md.find("| extreme |"), md.find("| (none) |"));
  const std::string tex = ReadText(dir / "summary_by_regime.tex");
  EXPECT_THAT(tex, HasSubstr("Regime & Planner & Period [s] & Scenarios & Runs & Success"));
  EXPECT_THAT(tex, HasSubstr("\\bottomrule"));
  // The per-scenario summary is unchanged by the labels.
  EXPECT_THAT(ReadText(dir / "summary.csv"), Not(HasSubstr("timeout_rate")));
  EXPECT_THAT(ReadText(dir / "summary.md"),
              HasSubstr("| scenario | planner | period [s] | runs |"));
}

TEST(TablesByGroupTest, FailureTaxonomyCountsKindsWithTheFirstRunAsExample) {
  const std::vector<FailureRow> rows = FailureTaxonomy(Runs());
  std::vector<std::string> kinds;
  for (const FailureRow& row : rows) kinds.push_back(row.variant + ":" + row.kind);
  EXPECT_EQ(kinds, (std::vector<std::string>{
                       "a:collision_at_fault:ego_front", "a:off_road", "a:not_merged",
                       "a:merged_past_lane_end", "a:timeout",
                       "b:collision_not_at_fault:rear_end_by_other"}));
  ASSERT_EQ(rows.size(), 6u);
  const FailureRow& collision = rows[0];
  EXPECT_EQ(collision.runs, 9);
  EXPECT_EQ(collision.count, 2);
  EXPECT_DOUBLE_EQ(collision.share, 2.0 / 9.0);
  EXPECT_EQ(collision.example_scenario, "s2");
  EXPECT_EQ(collision.example_run, 0);  // the first of s2's runs 0 and 2
  EXPECT_EQ(collision.example_run_index, 4);
  EXPECT_DOUBLE_EQ(collision.example_t_s, 4.5);
  EXPECT_DOUBLE_EQ(rows[1].example_t_s, 3.2);  // off road: the run's end
  EXPECT_DOUBLE_EQ(rows[2].example_t_s, 10.0);
  EXPECT_DOUBLE_EQ(rows[3].example_t_s, 7.0);   // the late merge
  EXPECT_DOUBLE_EQ(rows[4].example_t_s, 0.0);   // no time for a hung run
  EXPECT_EQ(rows[4].example_scenario, "s3");
  EXPECT_EQ(rows[4].example_run, 1);
  EXPECT_EQ(rows[5].runs, 10);
  EXPECT_DOUBLE_EQ(rows[5].share, 0.1);

  const fs::path dir = TestDir();
  WriteTables(Runs(), dir);
  const RunsTable csv = ReadRunsCsv(dir / "failures.csv");
  EXPECT_EQ(csv.header, (std::vector<std::string>{"variant", "planner", "type", "runs", "failure",
                                                  "count", "share", "example_scenario",
                                                  "example_run", "example_run_index",
                                                  "example_t_s", "example_replay"}));
  ASSERT_EQ(csv.rows.size(), 6u);
  EXPECT_EQ(csv.Text(0, "failure"), "collision_at_fault:ego_front");
  EXPECT_EQ(csv.Text(0, "count"), "2");
  EXPECT_EQ(csv.Text(0, "example_replay"), "report.html#replay=s2,a,,0,4.50");
  const std::string md = ReadText(dir / "failures.md");
  EXPECT_THAT(md, HasSubstr("| a | 9 | collision_at_fault:ego_front | 2 | 22.2% | s2 run 0 | "
                            "[t = 4.50 s](report.html#replay=s2,a,,0,4.50) |"));
  EXPECT_THAT(md, HasSubstr("| b | 10 | collision_not_at_fault:rear_end_by_other | 1 | 10.0% |"));
}

TEST(TablesByGroupTest, ReplayLinkEncodesTheSeparators) {
  EXPECT_EQ(ReplayLink("s2", "pomdp_abt[reward.R_acc=10]", 3, 1.234),
            "report.html#replay=s2,pomdp_abt%5Breward.R_acc=10%5D,,3,1.23");
  EXPECT_EQ(ReplayLink("my scenario", "p[a=1,b=2]", 0, 0),
            "report.html#replay=my%20scenario,p%5Ba=1%2Cb=2%5D,,0,0.00");
}

TEST(TablesByGroupTest, NoLabelsNoGroupedTablesAndOldRunsCsvStillReads) {
  const fs::path dir = TestDir();
  // First with labels, then the same runs without: the grouped tables go.
  WriteTables(Runs(), dir);
  ASSERT_TRUE(fs::exists(dir / "summary_by_tier.md"));
  RunsTable unlabelled = Runs();
  for (auto& row : unlabelled.rows) {
    row[unlabelled.Column("tier")] = "";
    row[unlabelled.Column("regime")] = "";
  }
  WriteTables(unlabelled, dir);
  for (const char* stem : {"summary_by_tier", "summary_by_regime"}) {
    for (const char* extension : {".csv", ".md", ".tex"}) {
      EXPECT_FALSE(fs::exists(dir / (std::string(stem) + extension))) << stem << extension;
    }
  }
  EXPECT_TRUE(fs::exists(dir / "failures.md"));

  // A runs.csv written before the label columns existed: the same tables but for the grouped.
  std::vector<std::string> old_header;
  for (const std::string& column : RunsCsvHeader()) {
    if (column != "location" && column != "regime" && column != "tier")
      old_header.push_back(column);
  }
  const fs::path old_dir = dir / "old";
  fs::create_directories(old_dir);
  WriteRunsCsv(Runs(old_header), old_dir / "runs.csv");
  MakeTables(old_dir);
  EXPECT_FALSE(fs::exists(old_dir / "summary_by_tier.csv"));
  EXPECT_FALSE(fs::exists(old_dir / "summary_by_regime.csv"));
  for (const char* file :
       {"summary.csv", "summary.md", "compare.csv", "failures.csv", "failures.md"}) {
    EXPECT_EQ(ReadText(old_dir / file), ReadText(dir / file)) << file;
  }
}

TEST(TablesByGroupTest, EmptyTaxonomySaysNoFailedRuns) {
  RunsTable runs = Runs();
  std::vector<std::vector<std::string>> successes;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    if (runs.Text(r, "success") == "1") successes.push_back(runs.rows[r]);
  }
  runs.rows = successes;
  EXPECT_TRUE(FailureTaxonomy(runs).empty());
  const fs::path dir = TestDir();
  WriteTables(runs, dir);
  EXPECT_THAT(ReadText(dir / "failures.md"), HasSubstr("No failed runs."));
  EXPECT_EQ(ReadRunsCsv(dir / "failures.csv").rows.size(), 0u);
  EXPECT_EQ(ReadRunsCsv(dir / "failures.csv").header.size(), 12u);
}

// A scenario file with labels, through run_experiment: runs.csv carries them, and the tables by
// tier and regime appear; the unlabelled scenario's runs have empty label columns.
TEST(TablesByGroupTest, ScenarioLabelsReachRunsCsvAndTheTables) {
  const fs::path dir = TestDir();
  std::string scenario = ReadText(testing::ShippedScenario(1));
  const std::string relative = "\"../../data/exid_synthetic\"";
  const auto at = scenario.find(relative);
  ASSERT_NE(at, std::string::npos);
  scenario.replace(at, relative.size(), (testing::kSource / "data/exid_synthetic").string());
  scenario += "labels: {location: L07_straight, regime: sparse, tier: easy, split: dev}\n";
  std::ofstream(dir / "labelled.yaml") << scenario;
  const ExperimentConfig config = LoadExperimentConfig(testing::WriteConfig(
      dir, "name: labels\nseed: 1\nruns: 1\nwrite_traces: false\nscenarios: [" +
               (dir / "labelled.yaml").string() + ", " + testing::ShippedScenario(2) +
               "]\nplanners:\n  - {name: human, type: human}\n"));
  EXPECT_EQ(config.scenarios[0].Label("tier"), "easy");
  RunnerOptions options;
  options.progress = false;
  options.out_dir = dir / "results";
  RunExperiment(config, options);
  const RunsTable runs = ReadRunsCsv(dir / "results/runs.csv");
  ASSERT_EQ(runs.rows.size(), 2u);
  const int scenario_column = runs.Column("scenario");
  EXPECT_EQ(runs.Column("location"), scenario_column + 1);
  EXPECT_EQ(runs.Column("regime"), scenario_column + 2);
  EXPECT_EQ(runs.Column("tier"), scenario_column + 3);
  EXPECT_EQ(runs.Text(0, "location"), "L07_straight");
  EXPECT_EQ(runs.Text(0, "regime"), "sparse");
  EXPECT_EQ(runs.Text(0, "tier"), "easy");
  EXPECT_EQ(runs.Text(1, "tier"), "");
  const std::string md = ReadText(dir / "results/summary_by_tier.md");
  EXPECT_THAT(md, HasSubstr("| easy | human |"));
  EXPECT_THAT(md, HasSubstr("| (none) | human |"));
  EXPECT_TRUE(fs::exists(dir / "results/summary_by_regime.csv"));
  EXPECT_TRUE(fs::exists(dir / "results/failures.md"));
}

}  // namespace
}  // namespace merge
