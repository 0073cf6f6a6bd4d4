// Paper tables (experiments/paper_tables.h): columns, intervals, labels, best values, and the
// config's `tables` section and planner labels.
#include "experiments/paper_tables.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "experiments/experiment_config.h"
#include "utilities/yaml_fields.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

MetricSummary Rate(int successes, int n) {
  MetricSummary m;
  m.is_rate = true;
  m.n = n;
  m.mean = static_cast<double>(successes) / n;
  m.ci = WilsonInterval(successes, n);
  return m;
}

MetricSummary Number(double mean, double lo, double hi) {
  MetricSummary m;
  m.n = 10;
  m.mean = mean;
  m.sd = 0.1;
  m.ci = {lo, hi};
  return m;
}

std::vector<SummaryRow> Rows() {
  std::vector<SummaryRow> rows(3);
  rows[0].group = rows[1].group = "scenario1_early_merge";
  rows[2].group = "scenario2_dense_merge";
  rows[0].variant = "human";
  rows[1].variant = "pomdp_abt[reward.R_acc=10]";
  rows[2].variant = "pomdp_abt";
  for (SummaryRow& r : rows) r.runs = 10;
  rows[0].metrics["success"] = Rate(10, 10);
  rows[1].metrics["success"] = Rate(7, 10);
  rows[2].metrics["success"] = Rate(9, 10);
  rows[0].metrics["merge_time_s"] = Number(2.56, 2.5, 2.6);
  rows[1].metrics["merge_time_s"] = Number(3.1, 2.9, 3.3);
  rows[2].metrics["merge_time_s"] = Number(7.0, 6.5, 7.5);
  rows[1].outcomes["not_merged"] = 3;
  return rows;
}

TEST(PaperTablesTest, ChosenColumnsLabelsIntervalsAndBestValues) {
  PaperTableOptions options;
  options.columns = {"success", "merge_time", "not_merged"};
  options.labels = {{"scenario1_early_merge", "S1 early merge"}, {"pomdp_abt", "POMDP-ABT"}};
  const std::string wide = PaperTableTex(Rows(), options);
  EXPECT_THAT(wide, HasSubstr("\\usepackage{booktabs} (no other package)"));
  EXPECT_THAT(wide, HasSubstr("\\begin{tabular}{@{}llrrr@{}}"));
  EXPECT_THAT(wide,
              HasSubstr("S1 early merge & human & \\textbf{100} & \\textbf{2.56} & \\textbf{0}"));
  // A sweep variant of a labelled planner keeps its assignments; the CI row follows each row.
  EXPECT_THAT(wide, HasSubstr(" & POMDP-ABT [reward.R\\_acc=10] & 70 & 3.10 & 30 \\\\"));
  EXPECT_THAT(wide, HasSubstr("{\\scriptsize[40, 89]}"));  // Wilson 7/10
  EXPECT_THAT(wide, HasSubstr("{\\scriptsize[2.90, 3.30]}"));
  // One row alone in its scenario: nothing to compare, nothing bold; the unlabelled id stays.
  EXPECT_THAT(wide, HasSubstr("scenario2\\_dense\\_merge & POMDP-ABT & 90 & 7.00 & 0"));
  EXPECT_THAT(wide, Not(HasSubstr("Max jerk")));

  options.ci = false;
  const std::string compact = CompactPaperTableTex(Rows(), options);
  EXPECT_THAT(compact, HasSubstr("\\multicolumn{5}{@{}l}{\\emph{S1 early merge}}"));
  EXPECT_THAT(compact, HasSubstr("\\hspace{0.6em} & human & \\textbf{100}"));
  EXPECT_THAT(compact, Not(HasSubstr("scriptsize[")));
  EXPECT_THAT(compact, HasSubstr("Succ.\\,[\\%] & $t_\\mathrm{m}$\\,[s]"));

  const std::string labels = LabelsCsv(Rows(), options);
  EXPECT_THAT(labels, HasSubstr("scenario,scenario1_early_merge,S1 early merge\n"));
  EXPECT_THAT(labels,
              HasSubstr("variant,pomdp_abt[reward.R_acc=10],POMDP-ABT [reward.R_acc=10]\n"));

  options.columns = {"success", "fastness"};
  try {
    PaperTableTex(Rows(), options);
    ADD_FAILURE() << "an unknown column was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_THAT(error.what(), HasSubstr("unknown paper table column 'fastness' (known: success,"));
  }
}

const char* kConfig = R"(name: labelled
runs: 1
scenarios: [SCENARIO]
tables:
  columns: [success, min_ttc]
  ci: false
  labels: {scenario1_early_merge: "S1 early merge"}
planners:
  - {name: human, type: human, label: Human}
  - {name: idm_mobil, type: idm_mobil}
)";

std::string Config(const std::string& tables_and_more) {
  std::string text = kConfig;
  text.replace(text.find("SCENARIO"), 8, testing::ShippedScenario(1));
  if (!tables_and_more.empty()) {
    const std::size_t from = text.find("tables:");
    const std::size_t to = text.find("planners:");
    text.replace(from, to - from, tables_and_more);
  }
  return text;
}

TEST(PaperTablesConfigTest, TablesSectionAndLabelsAreReadAndValidated) {
  const auto dir = testing::TempDir("paper_tables_config");
  const ExperimentConfig config = LoadExperimentConfig(testing::WriteConfig(dir, Config("")));
  EXPECT_TRUE(config.tables_given);
  const PaperTableOptions paper = config.PaperTables();
  EXPECT_EQ(paper.columns, (std::vector<std::string>{"success", "min_ttc"}));
  EXPECT_FALSE(paper.ci);
  EXPECT_EQ(paper.labels.at("scenario1_early_merge"), "S1 early merge");
  EXPECT_EQ(paper.labels.at("human"), "Human");
  // The manifest keeps them for make_tables; the hash does not see them.
  const std::string yaml = ExperimentConfigToYaml(config);
  EXPECT_THAT(yaml, HasSubstr("label: Human"));
  EXPECT_THAT(yaml, HasSubstr("tables:"));
  const ExperimentConfig plain = LoadExperimentConfig(testing::WriteConfig(
      dir, Config("tables: {}\n"), "plain.yaml"));
  EXPECT_EQ(ConfigHash(config, 1, 1), ConfigHash(plain, 1, 1));

  struct Bad {
    std::string tables;
    std::vector<std::string> parts;
  };
  const std::vector<Bad> bad = {
      {"tables:\n  columns: [success, speed]\n",
       {":5: key 'tables.columns[1]': expected a paper table column (success,", "got 'speed'"}},
      {"tables:\n  labels: {scenario9: S9}\n",
       {":5: key 'tables.labels.scenario9': expected the name of a scenario or planner of this "
        "config",
        "got 'scenario9'"}},
      {"tables:\n  labels: [a, b]\n", {"key 'tables.labels': expected a mapping"}},
      {"tables:\n  colums: [success]\n", {"key 'tables.colums'", "unknown key"}},
  };
  for (const Bad& b : bad) {
    try {
      LoadExperimentConfig(testing::WriteConfig(dir, Config(b.tables), "bad.yaml"));
      ADD_FAILURE() << b.tables << " was accepted";
    } catch (const yaml::YamlError& error) {
      for (const std::string& part : b.parts)
        EXPECT_THAT(error.what(), HasSubstr(part)) << b.tables;
    }
  }
}

}  // namespace
}  // namespace merge
