// The statistics behind the tables (Wilson, bootstrap, Wilcoxon signed-rank) on cases with known
// answers; the summary and comparison on hand-made runs; make_tables re-making the runner's
// tables from runs.csv alone.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "experiments/experiment_config.h"
#include "experiments/inference.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "experiments/tables.h"
#include "metrics/run_metrics.h"
#include "metrics/statistics.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::ReadText;
using testing::ShippedScenario;
using testing::TempDir;
using testing::WriteConfig;

TEST(InferenceTest, WilsonIntervalKnownValues) {
  // Wilson (1927) / Newcombe (1998) table values at 95 %.
  const Interval half = WilsonInterval(5, 10);
  EXPECT_NEAR(half.low, 0.2366, 5e-5);
  EXPECT_NEAR(half.high, 0.7634, 5e-5);
  const Interval none = WilsonInterval(0, 10);
  EXPECT_DOUBLE_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.2775, 5e-5);
  const Interval all = WilsonInterval(30, 30);
  EXPECT_NEAR(all.low, 0.8865, 5e-5);
  EXPECT_DOUBLE_EQ(all.high, 1.0);
  EXPECT_TRUE(std::isnan(WilsonInterval(0, 0).low));
  EXPECT_THROW(WilsonInterval(3, 2), std::invalid_argument);
}

TEST(InferenceTest, BootstrapIntervalIsSeededAndNearTheNormalInterval) {
  std::mt19937_64 generator(5);
  std::normal_distribution<double> normal(10.0, 2.0);
  std::vector<double> values(400);
  for (double& v : values) v = normal(generator);
  const Interval a = BootstrapMeanInterval(values, 42);
  const Interval b = BootstrapMeanInterval(values, 42);
  EXPECT_EQ(a.low, b.low);
  EXPECT_EQ(a.high, b.high);
  const double mean = Mean(values);
  const double half = kZ95 * SampleStandardDeviation(values) / std::sqrt(values.size());
  EXPECT_LT(a.low, mean);
  EXPECT_GT(a.high, mean);
  EXPECT_NEAR(a.high - a.low, 2 * half, 0.15 * 2 * half);
  const Interval one = BootstrapMeanInterval({3.5}, 1);
  EXPECT_EQ(one.low, 3.5);
  EXPECT_EQ(one.high, 3.5);
  EXPECT_TRUE(std::isnan(BootstrapMeanInterval({}, 1).low));
}

TEST(InferenceTest, WilcoxonExactKnownValues) {
  // All five differences positive: P(W+ = 15) = 1/32, two-sided 1/16.
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP({1, 2, 3, 4, 5}), 0.0625);
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP({-1, -2, -3, -4, -5}), 0.0625);
  // Hollander & Wolfe (1973), the Hamilton depression scale example (R's wilcox.test):
  // V = 40, p = 0.03906.
  const std::vector<double> x = {1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30};
  const std::vector<double> y = {0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  std::vector<double> d;
  for (std::size_t i = 0; i < x.size(); ++i) d.push_back(x[i] - y[i]);
  EXPECT_NEAR(WilcoxonSignedRankP(d), 0.0390625, 1e-12);
  // Symmetric differences: W+ at the centre, p = 1.
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP({-2, -1, 1, 2}), 1.0);
  // Zeros are dropped; all zeros give 1; no pairs give NaN.
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP({0, 0, 1, 2, 3, 4, 5}), 0.0625);
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP({0, 0, 0}), 1.0);
  EXPECT_TRUE(std::isnan(WilcoxonSignedRankP({})));
  // Ties: ranks 1.5, 1.5, 3 all positive: 1 of 8 sign patterns reaches W+ = 6, p = 2/8.
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP({1, 1, 2}), 0.25);
}

// The textbook normal approximation with continuity correction, for data without ties.
double NormalApproximationP(const std::vector<double>& d) {
  std::vector<double> sorted;
  for (const double x : d) sorted.push_back(std::fabs(x));
  std::sort(sorted.begin(), sorted.end());
  double w = 0.0;
  for (const double x : d) {
    if (x > 0)
      w += 1 + (std::lower_bound(sorted.begin(), sorted.end(), std::fabs(x)) - sorted.begin());
  }
  const double n = d.size();
  const double z =
      (std::fabs(w - n * (n + 1) / 4) - 0.5) / std::sqrt(n * (n + 1) * (2 * n + 1) / 24);
  return std::erfc(z / std::sqrt(2.0));
}

TEST(InferenceTest, WilcoxonExactAndNormalApproximationAgreeAroundFifty) {
  std::mt19937_64 generator(11);
  std::normal_distribution<double> normal(0.3, 1.0);
  std::vector<double> d(51);
  for (double& v : d) v = normal(generator);
  // 51 differences: the normal approximation itself.
  EXPECT_NEAR(WilcoxonSignedRankP(d), NormalApproximationP(d), 1e-12);
  // 50: exact, within the approximation's error at this size.
  d.pop_back();
  const double exact = WilcoxonSignedRankP(d);
  EXPECT_GT(exact, 0.0);
  EXPECT_LT(exact, 1.0);
  EXPECT_NEAR(exact, NormalApproximationP(d), 0.01);
  // 60 positive differences 1..60: z = (1830 - 915 - 0.5) / sqrt(18452.5) = 6.732.
  std::vector<double> up;
  for (int i = 1; i <= 60; ++i) up.push_back(i);
  EXPECT_NEAR(WilcoxonSignedRankP(up), std::erfc(914.5 / std::sqrt(18452.5) / std::sqrt(2.0)),
              1e-15);
}

// A runs table with the full header; rows set only the columns given.
RunsTable HandMade(const std::vector<std::map<std::string, std::string>>& rows) {
  RunsTable table;
  table.header = RunsCsvHeader();
  for (const auto& values : rows) {
    std::vector<std::string> row(table.header.size(), "nan");
    for (const auto& [column, value] : values) {
      const int index = table.Column(column);
      if (index < 0) throw std::logic_error("no column " + column);
      row[index] = value;
    }
    table.rows.push_back(row);
  }
  return table;
}

std::map<std::string, std::string> Row(const std::string& variant, int run,
                                       const std::string& success, const std::string& merge_time,
                                       const std::string& ttc) {
  return {{"planner", variant.substr(0, variant.find('['))},
          {"variant", variant},
          {"type", "t"},
          {"scenario", "s1"},
          {"run", std::to_string(run)},
          {"success", success},
          {"merge_time_s", merge_time},
          {"min_ttc_s", ttc},
          {"outcome", success == "1" ? "merged" : "collision"}};
}

TEST(TablesTest, SummaryRatesMeansCensoringAndBold) {
  const RunsTable runs = HandMade({
      Row("a", 0, "1", "4", "inf"), Row("a", 1, "1", "6", "1"), Row("a", 2, "0", "nan", "0.5"),
      Row("b", 0, "1", "3", "2"), Row("b", 1, "1", "3", "2"), Row("b", 2, "1", "3", "2"),
  });
  const std::vector<SummaryRow> summary = Summarize(runs);
  ASSERT_EQ(summary.size(), 2u);
  const MetricSummary& success = summary[0].metrics.at("success");
  EXPECT_TRUE(success.is_rate);
  EXPECT_EQ(success.n, 3);
  EXPECT_DOUBLE_EQ(success.mean, 2.0 / 3.0);
  EXPECT_NEAR(success.ci.low, WilsonInterval(2, 3).low, 1e-15);
  const MetricSummary& merge = summary[0].metrics.at("merge_time_s");
  EXPECT_EQ(merge.n, 2);  // the run that did not merge has no merge time
  EXPECT_DOUBLE_EQ(merge.mean, 5.0);
  EXPECT_DOUBLE_EQ(merge.sd, std::sqrt(2.0));
  const MetricSummary& ttc = summary[0].metrics.at("min_ttc_s");
  EXPECT_EQ(ttc.n, 3);  // inf counts as the 5 s horizon
  EXPECT_DOUBLE_EQ(ttc.mean, (5.0 + 1.0 + 0.5) / 3.0);
  EXPECT_EQ(summary[0].outcomes.at("collision"), 1);

  const std::string md = SummaryMarkdown(summary);
  // b is best in success (100 %) and merge time; a's censored TTC mean (2.17) beats b's 2.
  EXPECT_NE(md.find("**100%**"), std::string::npos) << md;
  EXPECT_NE(md.find("**3.00 ± 0.00**"), std::string::npos) << md;
  EXPECT_NE(md.find("**2.17 ± 2.47**"), std::string::npos) << md;
  EXPECT_EQ(md.find("**67%**"), std::string::npos) << md;
}

TEST(TablesTest, CompareIsPairedByRun) {
  // Variant b merges 1 s later than a in every run but one: differences 1, 1, 1, 1, 1, -0.5.
  std::vector<std::map<std::string, std::string>> rows;
  const std::vector<double> a = {4, 5, 6, 7, 8, 9};
  for (int k = 0; k < 6; ++k) {
    rows.push_back(Row("a", k, "1", FormatMetricNumber(a[k]), "3"));
    rows.push_back(Row("b", k, "1", FormatMetricNumber(a[k] + (k == 5 ? -0.5 : 1.0)), "3"));
  }
  TablesOptions options;
  options.reference = "a";
  const std::vector<CompareRow> compare = Compare(HandMade(rows), options);
  const CompareRow* merge = nullptr;
  for (const CompareRow& row : compare) {
    if (row.metric == "merge_time_s") merge = &row;
    EXPECT_EQ(row.variant, "b");
    EXPECT_EQ(row.reference, "a");
  }
  ASSERT_NE(merge, nullptr);
  EXPECT_EQ(merge->n, 6);
  EXPECT_NEAR(merge->mean_difference, 4.5 / 6.0, 1e-12);
  // Ranks of |d|: 0.5 -> 1, the five 1s -> 4 each; W+ = 20 of 21: P(W+ >= 20) = 2/64.
  EXPECT_NEAR(merge->p_value, 4.0 / 64.0, 1e-12);
  EXPECT_LE(merge->ci.low, merge->mean_difference);
  EXPECT_GE(merge->ci.high, merge->mean_difference);
}

// With several scenarios the comparison first pools every pair (same scenario, same run k) into
// one test: one pair per scenario never reaches significance on its own, twelve do.
TEST(TablesTest, ComparePoolsThePairsOfAllScenariosFirst) {
  std::vector<std::map<std::string, std::string>> rows;
  for (int s = 0; s < 12; ++s) {
    const std::string scenario = "s" + std::to_string(s);
    auto a = Row("a", 0, "1", FormatMetricNumber(4.0 + s), "3");
    auto b = Row("b", 0, "1", FormatMetricNumber(5.0 + s + 0.01 * s), "3");
    a["scenario"] = scenario;
    b["scenario"] = scenario;
    rows.push_back(a);
    rows.push_back(b);
  }
  TablesOptions options;
  options.reference = "a";
  const std::vector<CompareRow> compare = Compare(HandMade(rows), options);
  ASSERT_FALSE(compare.empty());
  EXPECT_EQ(compare.front().scenario, kAllScenarios);
  const CompareRow* pooled = nullptr;
  const CompareRow* single = nullptr;
  for (const CompareRow& row : compare) {
    if (row.metric != "merge_time_s") continue;
    if (row.scenario == kAllScenarios) pooled = &row;
    if (row.scenario == "s3") single = &row;
  }
  ASSERT_NE(pooled, nullptr);
  ASSERT_NE(single, nullptr);
  EXPECT_EQ(pooled->n, 12);
  EXPECT_EQ(single->n, 1);
  EXPECT_NEAR(pooled->mean_difference, 1.0 + 0.01 * 5.5, 1e-12);
  EXPECT_LT(pooled->p_value, 0.001);  // all twelve positive: exact p = 2 / 2^12
  EXPECT_DOUBLE_EQ(single->p_value, 1.0);
  // One scenario: no pooled rows.
  const std::vector<CompareRow> one =
      Compare(HandMade({Row("a", 0, "1", "4", "3"), Row("b", 0, "1", "5", "3")}), options);
  for (const CompareRow& row : one) EXPECT_NE(row.scenario, kAllScenarios);
}

TEST(TablesTest, MakeTablesFromRunsCsvAloneGivesTheRunnersTables) {
  const auto dir = TempDir("make_tables");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(
      dir, "name: t\nseed: 2\nruns: 3\nwrite_traces: false\nreference: idm_mobil\nscenarios: [" +
               ShippedScenario(1) +
               "]\nplanners:\n  - {name: human, type: human}\n  - {name: idm_mobil, type: "
               "idm_mobil, control_period_s: 0.2}\n"));
  RunnerOptions options;
  options.progress = false;
  options.out_dir = dir / "run";
  RunExperiment(config, options);
  // Only runs.csv and the manifest (for the reference) go to the new folder.
  std::filesystem::create_directories(dir / "copy");
  std::filesystem::copy_file(dir / "run" / "runs.csv", dir / "copy" / "runs.csv");
  std::filesystem::copy_file(dir / "run" / "manifest.yaml", dir / "copy" / "manifest.yaml");
  EXPECT_EQ(MakeTables(dir / "copy"), "idm_mobil");
  for (const char* file : {"summary.csv", "summary.md", "summary.tex", "summary_overall.csv",
                           "summary_overall.md", "compare.csv", "compare.md", "compare.tex"}) {
    EXPECT_EQ(ReadText(dir / "run" / file), ReadText(dir / "copy" / file)) << file;
  }
  // The leaderboard: one row per variant over all scenarios, its ego failures beside success.
  const std::string overall = ReadText(dir / "run" / "summary_overall.md");
  EXPECT_NE(overall.find("| all | human |"), std::string::npos) << overall;
  EXPECT_NE(overall.find("| all | idm_mobil |"), std::string::npos) << overall;
  EXPECT_NE(overall.find("| success | ego failure | at fault | excused |"), std::string::npos);
  EXPECT_EQ(ReadText(dir / "run" / "summary_overall.csv").rfind("scope,variant,", 0), 0u);
  const std::string tex = ReadText(dir / "run" / "summary.tex");
  EXPECT_NE(tex.find("\\toprule"), std::string::npos);
  EXPECT_NE(tex.find("\\bottomrule"), std::string::npos);
  EXPECT_NE(tex.find("idm\\_mobil"), std::string::npos);
  EXPECT_NE(tex.find("$\\pm$"), std::string::npos);
  const std::string compare = ReadText(dir / "run" / "compare.md");
  EXPECT_NE(compare.find("with idm_mobil"), std::string::npos) << compare;
  EXPECT_NE(compare.find("| scenario1_early_merge | human | merge_time_s | 3 |"), std::string::npos)
      << compare;
  // Another reference on the command line.
  EXPECT_EQ(MakeTables(dir / "copy", "human"), "human");
  EXPECT_NE(ReadText(dir / "copy" / "compare.md").find("| idm_mobil | merge_time_s |"),
            std::string::npos);
}

TEST(RunsTableTest, CsvQuotingRoundTripsAndTornRecordsAreDropped) {
  const auto dir = TempDir("csv");
  RunsTable table;
  table.header = {"a", "run_index", "b"};
  table.rows = {{"x[p=1,q=2]", "1", "say \"hi\""}, {"plain", "0", ""}};
  WriteRunsCsv(table, dir / "t.csv");
  RunsTable back = ReadRunsCsv(dir / "t.csv");
  EXPECT_EQ(back.rows, table.rows);
  back.SortByRunIndex();
  EXPECT_EQ(back.rows[0][0], "plain");
  {
    std::ofstream out(dir / "t.csv", std::ios::app);
    out << "cut,2";  // a record without its newline: what a killed writer could leave
  }
  EXPECT_THROW(ReadRunsCsv(dir / "t.csv"), std::runtime_error);
  bool dropped = false;
  EXPECT_EQ(ReadRunsCsvTolerant(dir / "t.csv", &dropped).rows.size(), 2u);
  EXPECT_TRUE(dropped);
}

}  // namespace
}  // namespace merge
