// run_experiment --isolate: planners that crash (segfault, abort, exit) or hang, registered only
// here, become planner_crash / planner_hang rows while the experiment goes on; a run in a child
// process gives the same row as in the parent.
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "experiments/experiment_config.h"
#include "experiments/isolation.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "planners/registry.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::ShippedScenario;
using testing::TempDir;
using testing::WithoutTimingColumns;
using testing::WriteConfig;

enum class Misbehaviour { kSegfault, kAbort, kHang, kExit };

// Plans straight on for `calm_calls` calls, then misbehaves.
class MisbehavingPlanner : public Planner {
 public:
  explicit MisbehavingPlanner(Misbehaviour how) : how_(how) {}
  std::string type() const override { return "test_misbehaving"; }

 protected:
  void DoReset(std::uint64_t, const ScenarioContext&) override { calls_ = 0; }
  PlanResult DoPlan(const Observation&, const PlanningBudget&) override {
    if (++calls_ > 3) {
      switch (how_) {
        case Misbehaviour::kSegfault:
          ::raise(SIGSEGV);
          break;
        case Misbehaviour::kAbort:
          std::abort();
        case Misbehaviour::kHang:
          while (true) ::pause();
        case Misbehaviour::kExit:
          std::_Exit(1);  // exit() would also run the parent's atexit handlers
      }
    }
    return PlanResult{};
  }

 private:
  Misbehaviour how_;
  int calls_ = 0;
};

void RegisterMisbehavingPlanners() {
  static const bool registered = [] {
    const std::map<std::string, Misbehaviour> kinds = {{"test_segfault", Misbehaviour::kSegfault},
                                                       {"test_abort", Misbehaviour::kAbort},
                                                       {"test_hang", Misbehaviour::kHang},
                                                       {"test_exit", Misbehaviour::kExit}};
    for (const auto& [type, how] : kinds) {
      const Misbehaviour kind = how;
      RegisterPlannerForTesting({type, "misbehaves (tests only)", [kind](const yaml::RawNode&) {
                                   return std::make_unique<MisbehavingPlanner>(kind);
                                 }});
    }
    return true;
  }();
  (void)registered;
}

std::string Config(const std::string& planners) {
  return "name: isolate\nseed: 5\nruns: 2\nwrite_traces: false\nscenarios: [" + ShippedScenario(1) +
         "]\nplanners:\n  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.2}\n" + planners;
}

TEST(IsolationTest, RunInChildReportsResultsCrashesHangsAndErrors) {
  const ChildResult ok = RunInChild([] { return std::string("row\n"); }, 5.0);
  EXPECT_EQ(ok.status, ChildStatus::kOk);
  EXPECT_EQ(ok.output, "row\n");
  const ChildResult crash = RunInChild(
      []() -> std::string {
        ::raise(SIGSEGV);
        return "";
      },
      5.0);
  EXPECT_EQ(crash.status, ChildStatus::kCrash);
  EXPECT_NE(crash.detail.find("signal 11"), std::string::npos) << crash.detail;
  const ChildResult hang = RunInChild(
      []() -> std::string {
        while (true) ::pause();
      },
      0.3);
  EXPECT_EQ(hang.status, ChildStatus::kHang);
  EXPECT_LT(hang.wall_s, 3.0);
  const ChildResult error =
      RunInChild([]() -> std::string { throw std::runtime_error("bad trace"); }, 5.0);
  EXPECT_EQ(error.status, ChildStatus::kError);
  EXPECT_EQ(error.detail, "bad trace");
}

TEST(IsolationTest, CrashesAndHangsAreRecordedAndTheExperimentGoesOn) {
  RegisterMisbehavingPlanners();
  const auto dir = TempDir("isolate");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(
      dir, Config("  - {name: segfault, type: test_segfault}\n  - {name: abort, type: test_abort}\n"
                  "  - {name: hang, type: test_hang}\n  - {name: exit, type: test_exit}\n")));
  RunnerOptions options;
  options.progress = false;
  options.isolate = true;
  options.run_timeout_s = 2.0;
  options.jobs = 2;
  options.out_dir = dir / "out";
  RunExperiment(config, options);
  const RunsTable runs = ReadRunsCsv(dir / "out" / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 10u);
  const std::map<std::string, std::string> expected = {{"idm_mobil", "merged"},
                                                       {"segfault", "planner_crash"},
                                                       {"abort", "planner_crash"},
                                                       {"hang", "planner_hang"},
                                                       {"exit", "planner_crash"}};
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const std::string& planner = runs.Text(r, "planner");
    EXPECT_EQ(runs.Text(r, "outcome"), expected.at(planner)) << planner;
    if (planner == "idm_mobil") continue;
    EXPECT_EQ(runs.Text(r, "planner_error"), "1");
    EXPECT_EQ(runs.Text(r, "success"), "0");
    EXPECT_EQ(runs.Text(r, "min_ttc_s"), "nan");
  }
  const YAML::Node manifest = YAML::LoadFile((dir / "out" / "manifest.yaml").string());
  const YAML::Node failures = manifest["sessions"][0]["failures"];
  ASSERT_EQ(failures.size(), 8u);
  std::map<std::string, std::string> details;
  for (const YAML::Node& f : failures)
    details[f["variant"].as<std::string>()] = f["detail"].as<std::string>();
  EXPECT_NE(details["segfault"].find("signal 11"), std::string::npos) << details["segfault"];
  EXPECT_NE(details["abort"].find("signal 6"), std::string::npos) << details["abort"];
  EXPECT_NE(details["hang"].find("still running"), std::string::npos) << details["hang"];
  EXPECT_NE(details["exit"].find("exit status 1"), std::string::npos) << details["exit"];
  EXPECT_TRUE(manifest["sessions"][0]["isolate"].as<bool>());
  // The tables count the outcomes.
  EXPECT_NE(testing::ReadText(dir / "out" / "summary.csv").find("outcome_planner_hang"),
            std::string::npos);
}

TEST(IsolationTest, AnIsolatedRunGivesTheSameRowAsAnInProcessRun) {
  const auto dir = TempDir("isolate_same");
  const ExperimentConfig config =
      LoadExperimentConfig(WriteConfig(dir, Config("  - {name: human, type: human}\n")));
  RunnerOptions options;
  options.progress = false;
  options.out_dir = dir / "in_process";
  RunExperiment(config, options);
  options.isolate = true;
  options.out_dir = dir / "isolated";
  RunExperiment(config, options);
  const RunsTable a = ReadRunsCsv(dir / "in_process" / "runs.csv");
  const RunsTable b = ReadRunsCsv(dir / "isolated" / "runs.csv");
  ASSERT_EQ(a.rows.size(), 4u);
  EXPECT_EQ(WithoutTimingColumns(a), WithoutTimingColumns(b));
}

}  // namespace
}  // namespace merge
