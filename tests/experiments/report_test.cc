// make_report in a real browser: a report of a small experiment (two scenarios, the human
// reference, idm_mobil and mpc, whose predicted trajectories the replay draws) opened from the
// file system in headless Chromium (Debian's chromium), the page's own checks run
// (report.html#selftest: no console errors, the replay canvas is not blank, moving the slider
// changes the drawn frame, another run changes the charts, the summary table has its rows), from
// where it was written and from a copy moved elsewhere; screenshots are kept as test artifacts in
// <build>/test_artifacts/.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <string>

#include <fmt/format.h>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::ReadText;
using testing::Shell;

// Headless Chromium as the probe of this machine kind starts it (no sandbox as root, no network
// features), with a fresh profile.
std::string Chromium(const fs::path& profile, const std::string& arguments) {
  return fmt::format(
      "chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync "
      "--user-data-dir='{}' {}",
      profile.string(), arguments);
}

const fs::path& Results() {
  static const fs::path results = [] {
    // One folder per test: ctest runs each test of this file as its own process, in parallel.
    const fs::path dir = testing::TempDir(
        std::string("report_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const ExperimentConfig config = LoadExperimentConfig(testing::WriteConfig(
        dir,
        "name: report\nseed: 3\nruns: 2\nwrite_traces: true\nscenarios: [" +
            testing::ShippedScenario(1) + ", " + testing::ShippedScenario(2) +
            "]\ntables: {labels: {scenario1_early_merge: S1 early merge}}\nplanners:\n"
            "  - {name: human, type: human}\n"
            "  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.2}\n"
            "  - {name: mpc, type: mpc, control_period_s: 0.5, label: MPC}\n"));
    RunnerOptions options;
    options.progress = false;
    options.out_dir = dir / "results";
    RunExperiment(config, options);
    const fs::path tools = testing::ToolsDir();
    EXPECT_EQ(Shell((tools / "plot_results").string() + " " + options.out_dir.string() +
                        " --scenarios scenario1_early_merge --planners mpc",
                    dir / "plot.log"),
              0)
        << ReadText(dir / "plot.log");
    EXPECT_EQ(Shell((tools / "make_report").string() + " " + options.out_dir.string(),
                    dir / "report.log"),
              0)
        << ReadText(dir / "report.log");
    return options.out_dir;
  }();
  return results;
}

fs::path Artifacts() {
  const fs::path dir =
      fs::canonical("/proc/self/exe").parent_path().parent_path() / "test_artifacts";
  fs::create_directories(dir);
  return dir;
}

// The text of <pre id="selftest-result"> after the page's self-test ran in Chromium.
std::string SelfTest(const fs::path& report, const std::string& name) {
  const fs::path scratch = Results().parent_path();
  const std::string command = Chromium(
      scratch / ("profile_" + name),
      fmt::format("--virtual-time-budget=8000 --dump-dom 'file://{}#selftest'", report.string()));
  Shell(command + " 2>/dev/null", scratch / (name + "_dom.html"));
  const std::string dom = ReadText(scratch / (name + "_dom.html"));
  std::smatch match;
  if (std::regex_search(dom, match,
                        std::regex(R"(<pre id="selftest-result"[^>]*>([^<]*)</pre>)"))) {
    return match[1];
  }
  return "no self-test result in the DOM: " + dom.substr(0, 400);
}

TEST(ReportTest, IsOneSelfContainedFileWithoutNetworkReferences) {
  const fs::path report = Results() / "report.html";
  ASSERT_TRUE(fs::exists(report));
  const std::string page = ReadText(report);
  EXPECT_LT(fs::file_size(report), 15u * 1000 * 1000);
  // Nothing fetched from elsewhere: no external script, style, image or link target.
  EXPECT_FALSE(std::regex_search(page, std::regex(R"((src|href)\s*=\s*["']?(https?:|//))")));
  EXPECT_FALSE(std::regex_search(page, std::regex(R"(url\(\s*["']?(https?:|//))")));
  EXPECT_FALSE(std::regex_search(page, std::regex(R"(<link[^>]+rel=["']?stylesheet)")));
  EXPECT_THAT(page, HasSubstr("data:image/png;base64,"));       // the figures, inline
  EXPECT_THAT(page, HasSubstr("\"label\":\"S1 early merge\""));  // labels.csv names
  EXPECT_THAT(page, HasSubstr("\"predicted\":[{\"t\":0"));      // mpc's predicted trajectories
}

TEST(ReportTest, ReplayWorksInHeadlessChromiumAlsoWhenMoved) {
  const fs::path report = Results() / "report.html";
  ASSERT_TRUE(fs::exists(report));
  const std::string result = SelfTest(report, "here");
  EXPECT_THAT(result, HasSubstr("SELFTEST PASS")) << result;
  EXPECT_THAT(result, HasSubstr("summary rows 6, runs with traces 12")) << result;

  // Moved (or mailed): the copy alone, in another folder, works the same.
  const fs::path moved = Results().parent_path() / "moved" / "elsewhere.html";
  fs::create_directories(moved.parent_path());
  fs::copy_file(report, moved, fs::copy_options::overwrite_existing);
  const std::string moved_result = SelfTest(moved, "moved");
  EXPECT_THAT(moved_result, HasSubstr("SELFTEST PASS")) << moved_result;

  // Screenshots for a person to look at: the replay (top of the page) and the tables.
  const fs::path scratch = Results().parent_path();
  for (const auto& [name, anchor] : {std::pair{"report_replay", ""},
                                     std::pair{"report_summary", "#summary-section"}}) {
    const fs::path png = Artifacts() / (std::string(name) + ".png");
    fs::remove(png);
    Shell(Chromium(scratch / ("profile_" + std::string(name)),
                   fmt::format("--virtual-time-budget=4000 --window-size=1320,1000 "
                               "--hide-scrollbars --screenshot='{}' 'file://{}{}'",
                               png.string(), report.string(), anchor)) +
              " 2>/dev/null",
          scratch / (std::string(name) + ".log"));
    EXPECT_TRUE(fs::exists(png)) << png;
    if (fs::exists(png)) {
      EXPECT_GT(fs::file_size(png), 20000u) << png;
    }
  }
}

}  // namespace
}  // namespace merge

namespace merge {
namespace {

// run_experiment --report writes the report beside the results.
TEST(ReportTest, RunExperimentWritesItWithReport) {
  const fs::path dir = testing::TempDir("report_flag");
  const fs::path config = testing::kSource / "tests" / "bad_inputs" / "experiments" / "small.yaml";
  const int status = Shell(fmt::format("'{}' '{}' --quiet --jobs 1 --report --out '{}'",
                                       (testing::ToolsDir() / "run_experiment").string(),
                                       config.string(), (dir / "results").string()),
                           dir / "run.log");
  ASSERT_EQ(status, 0) << ReadText(dir / "run.log");
  EXPECT_TRUE(fs::exists(dir / "results" / "report.html")) << ReadText(dir / "run.log");
  EXPECT_THAT(ReadText(dir / "run.log"), HasSubstr("report.html"));
}

}  // namespace
}  // namespace merge
