// The realism score of an experiment (config key `realism`, experiments/realism_report.h): the
// tables it writes, their reference row, and the clear errors without traces.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "experiments/experiment_config.h"
#include "experiments/realism_report.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::ShippedScenario;
using testing::TempDir;
using testing::WriteConfig;

std::string Config(const std::string& traffic, bool traces) {
  return "name: realism\nseed: 3\nruns: 2\nrealism: true\nwrite_traces: " +
         std::string(traces ? "true" : "false") + "\ntraffic: {mode: " + traffic +
         "}\nscenarios: [" + ShippedScenario(2) + "]\nplanners:\n  - {name: human, type: human}\n";
}

std::string Slurp(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(RealismReportTest, RealismWithoutTracesIsAConfigErrorNamingBothKeys) {
  const auto dir = TempDir("realism_no_traces");
  try {
    LoadExperimentConfig(WriteConfig(dir, Config("reactive", false)));
    FAIL() << "expected an error";
  } catch (const yaml::YamlError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("realism"), std::string::npos) << message;
    EXPECT_NE(message.find("write_traces"), std::string::npos) << message;
  }
}

TEST(RealismReportTest, ReplayScoresAsTheLogAndReactiveTrafficIsScored) {
  const auto dir = TempDir("realism_runs");
  for (const char* mode : {"replay", "reactive"}) {
    SCOPED_TRACE(mode);
    const ExperimentConfig config = LoadExperimentConfig(WriteConfig(dir, Config(mode, true)));
    RunnerOptions options;
    options.progress = false;
    options.jobs = 1;
    options.out_dir = dir / mode;
    RunExperiment(config, options);
    const RunsTable realism = ReadRunsCsv(dir / mode / "realism.csv");
    ASSERT_EQ(realism.rows.size(), 2u);  // the reference and the human
    EXPECT_EQ(realism.Text(0, "traffic"), "log");
    EXPECT_EQ(realism.Text(1, "variant"), "human");
    EXPECT_EQ(realism.Text(1, "traffic"), mode);
    EXPECT_EQ(realism.Number(1, "rollouts"), 2.0);
    const double reference = realism.Number(0, "meta");
    const double human = realism.Number(1, "meta");
    EXPECT_GT(reference, 0.5);
    EXPECT_LE(human, reference + 1e-9);
    if (std::string(mode) == "replay") {
      EXPECT_NEAR(human, reference, 1e-9);  // the replayed traffic is the log
    } else {
      EXPECT_GT(human, 0.5 * reference);  // calibrated traffic stays near the log
    }
    EXPECT_NE(Slurp(dir / mode / "realism.md").find("| human | " + std::string(mode)),
              std::string::npos);
  }
  // Scoring a folder without traces names the flag.
  std::filesystem::remove_all(dir / "replay" / "traces");
  try {
    WriteRealism({}, dir / "replay");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("write_traces"), std::string::npos) << error.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace merge
