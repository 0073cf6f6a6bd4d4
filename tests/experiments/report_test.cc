// make_report in a real browser: a report of a small experiment (two scenarios, the human
// reference, idm_mobil and mpc, whose predicted trajectories the replay draws) opened from the
// file system in headless Chromium (Debian's chromium), the page's own checks run
// (report.html#selftest: no console errors, the verdict first (the leaderboard with a row and an
// interval per planner, the failure taxonomy before the per-scenario table), the pooled
// comparison rows first, the replay canvas is not blank, moving the slider changes the drawn
// frame, another run changes the charts, the packed traces decode, a failure's example link opens
// the replay at its run and moment, the summary table has its rows), from where it was written
// and from a copy moved elsewhere; the replay's data stays within a budget per run; screenshots
// are kept as test artifacts in <build>/test_artifacts/.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <set>
#include <string>
#include <vector>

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

// The texts between each `open` (through the end of its tag when it opens one) and the next
// `close`. Not std::regex: libstdc++'s recursion overflows the stack on captures of 100 KB.
std::vector<std::string> Between(const std::string& page, const std::string& open,
                                 const std::string& close) {
  std::vector<std::string> out;
  for (std::size_t at = page.find(open); at != std::string::npos; at = page.find(open, at)) {
    std::size_t begin = at + open.size();
    if (open.front() == '<') begin = page.find('>', at) + 1;
    const std::size_t end = page.find(close, begin);
    if (end == std::string::npos) break;
    out.push_back(page.substr(begin, end - begin));
    at = end;
  }
  return out;
}

std::size_t TotalSize(const std::vector<std::string>& texts) {
  std::size_t n = 0;
  for (const std::string& t : texts) n += t.size();
  return n;
}

// The fixture: 2 scenarios x 3 planners x 2 runs, every run traced.
constexpr std::size_t kTracedRuns = 12;
constexpr std::size_t kScenarios = 2;

TEST(ReportTest, IsOneSelfContainedFileWithoutNetworkReferences) {
  const fs::path report = Results() / "report.html";
  ASSERT_TRUE(fs::exists(report));
  const std::string page = ReadText(report);
  EXPECT_LT(fs::file_size(report), 15u * 1000 * 1000);
  // Nothing fetched from elsewhere: no external script, style, image or link target.
  EXPECT_FALSE(std::regex_search(page, std::regex(R"((src|href)\s*=\s*["']?(https?:|//))")));
  EXPECT_FALSE(std::regex_search(page, std::regex(R"(url\(\s*["']?(https?:|//))")));
  EXPECT_FALSE(std::regex_search(page, std::regex(R"(<link[^>]+rel=["']?stylesheet)")));
  EXPECT_THAT(page, HasSubstr("data:image/png;base64,"));        // the figures, inline
  EXPECT_THAT(page, HasSubstr("\"label\":\"S1 early merge\""));  // labels.csv names
  // mpc's and idm_mobil's predicted trajectories, packed (make_report.py pack_predicted). (find,
  // not HasSubstr: a failure would print the whole page.)
  EXPECT_NE(page.find("\"predicted\":{\"t\":{\"packed\":"), std::string::npos);
  // The verdict first, the replay last (the page's template; the self-test checks the DOM).
  std::vector<std::size_t> at;
  for (const char* id : {"leaderboard-section", "failures-section", "summary-section",
                         "compare-section", "figures-section", "replay-section"}) {
    at.push_back(page.find(std::string("<section id=\"") + id + "\""));
    EXPECT_NE(at.back(), std::string::npos) << id;
  }
  EXPECT_TRUE(std::is_sorted(at.begin(), at.end()));
  // The leaderboard's data: summary_overall.csv's rows, with intervals.
  EXPECT_NE(page.find("\"leaderboard\":[{\"title\":\"All scenarios\""), std::string::npos);
  EXPECT_TRUE(
      std::regex_search(page, std::regex(R"("success":\{"v":[0-9.]+,"ci":\[[0-9.]+,[0-9.]+\])")));
}

// The replay's data at the resolution it draws (make_report.py: packed integers, other vehicles'
// sizes once, predicted trajectories cut at the view, repeated runs once) and each figure once:
// the paper experiment's report (540 runs) went from 28.5 MB to 12 MB so. Before, this fixture
// held 31 KB per run and 88 KB per scenario (16.7 KB and 11 KB per run without the packing or
// without the cut); now about 6.7 KB and 26 KB.
TEST(ReportTest, ReplayDataStaysWithinItsBudget) {
  const std::string page = ReadText(Results() / "report.html");
  const std::size_t runs =
      TotalSize(Between(page, "<script type=\"application/json\" id=\"run-", "</script>"));
  const std::size_t scenarios =
      TotalSize(Between(page, "<script type=\"application/json\" id=\"scenario-", "</script>"));
  EXPECT_GT(runs, 0u);
  EXPECT_LT(runs / kTracedRuns, 9000u) << runs << " bytes of run traces";
  EXPECT_LT(scenarios / kScenarios, 35000u) << scenarios << " bytes of scenario data";

  // Each figure once: one inline image per PNG of figures/ (all within the budget here), no two
  // alike, and no PDF inline.
  const std::vector<std::string> images = Between(page, "data:image/png;base64,", "\"");
  std::size_t pngs = 0;
  for (const auto& entry : fs::directory_iterator(Results() / "figures")) {
    pngs += entry.path().extension() == ".png";
  }
  EXPECT_GT(pngs, 0u);
  EXPECT_EQ(images.size(), pngs);
  EXPECT_EQ(std::set<std::string>(images.begin(), images.end()).size(), images.size());
  EXPECT_EQ(page.find("data:application/pdf"), std::string::npos);
  // Everything but the figures: the tables, the page's script and the replay's data.
  EXPECT_LT(page.size() - TotalSize(images), 300u * 1000);
}

TEST(ReportTest, ReplayWorksInHeadlessChromiumAlsoWhenMoved) {
  const fs::path report = Results() / "report.html";
  ASSERT_TRUE(fs::exists(report));
  const std::string result = SelfTest(report, "here");
  EXPECT_THAT(result, HasSubstr("SELFTEST PASS")) << result;
  EXPECT_THAT(result, HasSubstr("summary rows 6, runs with traces 12")) << result;
  // The verdict first: the leaderboard (a row per planner, each with its interval), the failure
  // taxonomy before the per-scenario table; the replay last; the pooled comparison rows first.
  EXPECT_THAT(result, HasSubstr("\nsections leaderboard failures summary compare figures replay\n"))
      << result;
  EXPECT_THAT(result, HasSubstr("leaderboard rows 3 overall, 3 with intervals")) << result;
  EXPECT_TRUE(std::regex_search(result, std::regex("pooled compare rows [1-9][0-9]*;"))) << result;

  // Moved (or mailed): the copy alone, in another folder, works the same.
  const fs::path moved = Results().parent_path() / "moved" / "elsewhere.html";
  fs::create_directories(moved.parent_path());
  fs::copy_file(report, moved, fs::copy_options::overwrite_existing);
  const std::string moved_result = SelfTest(moved, "moved");
  EXPECT_THAT(moved_result, HasSubstr("SELFTEST PASS")) << moved_result;

  // Screenshots for a person to look at: the top of the page (the leaderboard) and all of it (the
  // replay is the last section; headless Chromium paints blank when scrolled to an anchor far
  // down, hence a tall window rather than #replay-section).
  const fs::path scratch = Results().parent_path();
  for (const auto& [name, height] :
       {std::pair{"report_top", 1000}, std::pair{"report_full", 6000}}) {
    const fs::path png = Artifacts() / (std::string(name) + ".png");
    fs::remove(png);
    Shell(Chromium(scratch / ("profile_" + std::string(name)),
                   fmt::format("--virtual-time-budget=4000 --window-size=1320,{} "
                               "--hide-scrollbars --screenshot='{}' 'file://{}'",
                               height, png.string(), report.string())) +
              " 2>/dev/null",
          scratch / (std::string(name) + ".log"));
    EXPECT_TRUE(fs::exists(png)) << png;
    if (fs::exists(png)) {
      EXPECT_GT(fs::file_size(png), 20000u) << png;
    }
  }
}

// A failure's example in the taxonomy opens the replay at its run and moment, and a folder with
// compare_protocols' verdict.csv shows it right after the leaderboard. The fixture's runs all
// succeed and it is one protocol, so a copy of its results gets a failures.csv with one example
// (the format of make_tables' FailureTaxonomy) and a verdict.csv (protocol_verdict.cc
// WriteVerdict) and its own report.
TEST(ReportTest, FailureExamplesOpenTheReplayAndTheProtocolVerdictFollowsTheLeaderboard) {
  const fs::path copy = Results().parent_path() / "with_failure";
  fs::remove_all(copy);
  fs::copy(Results(), copy, fs::copy_options::recursive);
  testing::WriteConfig(
      copy,
      "variant,planner,type,runs,failure,count,share,example_scenario,example_run,"
      "example_run_index,example_t_s,example_replay\n"
      "mpc,mpc,mpc,4,collision_at_fault:ego_front,1,0.25,scenario2_dense_merge,1,3,4.00,"
      "\"report.html#replay=scenario2_dense_merge,mpc,,1,4.00\"\n",
      "failures.csv");
  testing::WriteConfig(
      copy,
      "kind,protocol,other,variant,rank,scenarios,runs,ego_failure_rate,ego_failure_ci_low,"
      "ego_failure_ci_high,success_rate,success_ci_low,success_ci_high,excused_rate,tau_b,"
      "tau_b_ci_low,tau_b_ci_high,headline\n"
      "standing,replay,,mpc,1,2,4,0,0,0.49,1,0.51,1,0,,,,1\n"
      "standing,reactive,,mpc,1,2,4,0.25,0.05,0.7,0.75,0.3,0.95,0,,,,0\n"
      "agreement,replay,reactive,,,,,,,,,,,,1,1,1,\n",
      "verdict.csv");
  ASSERT_EQ(Shell((testing::ToolsDir() / "make_report").string() + " " + copy.string(),
                  copy / "report.log"),
            0)
      << ReadText(copy / "report.log");
  const std::string page = ReadText(copy / "report.html");
  EXPECT_NE(page.find("\"href\":\"#replay=scenario2_dense_merge,mpc,,1,4.00\""), std::string::npos);
  const std::string result = SelfTest(copy / "report.html", "with_failure");
  EXPECT_THAT(result, HasSubstr("SELFTEST PASS")) << result;
  EXPECT_THAT(result, HasSubstr("failure links followed 1")) << result;
  EXPECT_THAT(result,
              HasSubstr("\nsections leaderboard verdict failures summary compare figures replay\n"))
      << result;
  EXPECT_NE(page.find("Headline protocol: <b>replay</b>"), std::string::npos);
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
