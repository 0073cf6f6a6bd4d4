// run_experiment killed with SIGKILL mid-experiment, then --resume: the final runs.csv equals an
// uninterrupted run's apart from timing columns. Also: --resume refuses a runs.csv of another
// config hash, and tolerates a record cut short. Uses the run_experiment binary (ToolsDir()).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "experiments/runs_table.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::ReadText;
using testing::Shell;
using testing::ShippedScenario;
using testing::TempDir;
using testing::ToolsDir;
using testing::WithoutTimingColumns;
using testing::WriteConfig;

// x 2 planners: long enough to be killed part-way (after kRowsBeforeKill rows), short enough for
// the sanitizer build, where the three experiments of this test run 40-50x slower than in Release.
constexpr int kRuns = 12;
constexpr long kRowsBeforeKill = 5;

std::string Config() {
  return "name: resume\nseed: 11\nruns: " + std::to_string(kRuns) +
         "\nwrite_traces: true\nscenarios: [" + ShippedScenario(2) +
         "]\nplanners:\n  - {name: human, type: human}\n  - {name: idm_mobil, type: idm_mobil, "
         "control_period_s: 0.04}\n";
}

long CountLines(const std::filesystem::path& file) {
  const std::string text = ReadText(file);
  return static_cast<long>(std::count(text.begin(), text.end(), '\n'));
}

TEST(ResumeTest, KilledThenResumedEqualsUninterrupted) {
  const std::filesystem::path tool = ToolsDir() / "run_experiment";
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " (build the run_experiment target)";
  const auto dir = TempDir("resume");
  const auto config = WriteConfig(dir, Config());
  const auto killed = dir / "killed";

  // Start, wait for some rows, SIGKILL.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl(tool.c_str(), tool.c_str(), config.c_str(), "--out", killed.c_str(), "--jobs", "2",
            "--quiet", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  long rows_at_kill = 0;
  bool killed_it = false;
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::filesystem::exists(killed / "runs.csv") &&
        CountLines(killed / "runs.csv") >= 1 + kRowsBeforeKill) {
      ::kill(pid, SIGKILL);
      killed_it = true;
      break;
    }
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) break;  // finished before we could kill it
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(killed_it && WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "run_experiment ended before it could be killed";
  rows_at_kill = static_cast<long>(ReadRunsCsvTolerant(killed / "runs.csv").rows.size());
  ASSERT_LT(rows_at_kill, 2 * kRuns) << "killed too late to test resuming";
  EXPECT_EQ(YAML::LoadFile((killed / "manifest.yaml").string())["status"].as<std::string>(),
            "running");

  // Resume, and an uninterrupted run to compare with.
  ASSERT_EQ(Shell(tool.string() + " " + config.string() + " --out " + killed.string() +
                      " --resume --jobs 2 --quiet",
                  dir / "resume.log"),
            0)
      << ReadText(dir / "resume.log");
  ASSERT_EQ(Shell(tool.string() + " " + config.string() + " --out " + (dir / "full").string() +
                      " --jobs 2 --quiet",
                  dir / "full.log"),
            0)
      << ReadText(dir / "full.log");
  const RunsTable resumed = ReadRunsCsv(killed / "runs.csv");
  const RunsTable full = ReadRunsCsv(dir / "full" / "runs.csv");
  ASSERT_EQ(full.rows.size(), static_cast<std::size_t>(2 * kRuns));
  EXPECT_EQ(WithoutTimingColumns(resumed), WithoutTimingColumns(full));
  // Traces too: every run's ego trace is complete and identical.
  for (const char* stem : {"human_run000.csv", "idm_mobil_run011.csv", "lanes.csv", "others.csv"}) {
    const auto path = std::filesystem::path("traces") / "scenario2_dense_merge" / stem;
    EXPECT_EQ(ReadText(killed / path), ReadText(dir / "full" / path)) << path;
  }

  const YAML::Node manifest = YAML::LoadFile((killed / "manifest.yaml").string());
  EXPECT_EQ(manifest["status"].as<std::string>(), "finished");
  ASSERT_EQ(manifest["sessions"].size(), 2u);
  EXPECT_EQ(manifest["sessions"][1]["resumed_runs"].as<long>(), rows_at_kill);
  EXPECT_EQ(manifest["sessions"][1]["runs_done"].as<long>(), 2 * kRuns - rows_at_kill);

  // A record cut short at the end is dropped on resume, and the run it belonged to is redone.
  const RunsTable before = ReadRunsCsv(killed / "runs.csv");
  {
    RunsTable shorter = before;
    shorter.rows.pop_back();
    WriteRunsCsv(shorter, killed / "runs.csv");
    std::ofstream(killed / "runs.csv", std::ios::app) << "idm_mobil,idm_mobil,idm_mobil,scen";
  }
  ASSERT_EQ(Shell(tool.string() + " " + config.string() + " --out " + killed.string() +
                      " --resume --quiet",
                  dir / "resume2.log"),
            0)
      << ReadText(dir / "resume2.log");
  EXPECT_EQ(WithoutTimingColumns(ReadRunsCsv(killed / "runs.csv")), WithoutTimingColumns(full));
  EXPECT_EQ(
      YAML::LoadFile((killed / "manifest.yaml").string())["sessions"][2]["runs_done"].as<int>(), 1);

  // Another seed is another config hash: refused.
  EXPECT_EQ(Shell(tool.string() + " " + config.string() + " --out " + killed.string() +
                      " --resume --seed 12 --quiet",
                  dir / "refused.log"),
            1);
  EXPECT_NE(ReadText(dir / "refused.log").find("config hash"), std::string::npos)
      << ReadText(dir / "refused.log");
}

}  // namespace
}  // namespace merge
