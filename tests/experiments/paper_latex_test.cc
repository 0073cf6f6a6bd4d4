// The paper tables and figures used as a paper uses them: examples/latex/paper.tex (IEEEtran,
// two columns) inputs paper_table.tex and paper_table_compact.tex and includes figures made with
// plot_results --width column / text, from one run of every planner on the paper's scenarios.
// pdflatex must compile it without an error and without any Overfull \hbox; the figures' pages
// must be 3.5 in / 7.16 in wide with no Type 3 font (IEEE's PDF checker rejects those).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
using testing::ReadText;
using testing::Shell;

// The paper experiment, one run per planner and scenario, with figures at both widths.
const fs::path& PaperResults() {
  static const fs::path results = [] {
    // One folder per test: ctest runs each test of this file as its own process, in parallel.
    const fs::path dir =
        testing::TempDir(std::string("paper_latex_") +
                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const ExperimentConfig config =
        LoadExperimentConfig(testing::kSource / "configs" / "paper.yaml");
    RunnerOptions options;
    options.progress = false;
    options.runs = 1;
    options.out_dir = dir / "results";
    RunExperiment(config, options);
    const fs::path tool = testing::ToolsDir() / "plot_results";
    for (const char* width : {"column", "text"}) {
      // The per-planner figures of the scenario the example shows (the others are alike).
      const std::string command = tool.string() + " " + options.out_dir.string() + " --width " +
                                  width + " --scenarios scenario2_dense_merge --planners " +
                                  "human,pomdp_abt --out " +
                                  (options.out_dir / (std::string("figures_") + width)).string();
      if (Shell(command, dir / (std::string("plot_") + width + ".log")) != 0) {
        ADD_FAILURE() << command << ":\n"
                      << ReadText(dir / (std::string("plot_") + width + ".log"));
      }
    }
    return options.out_dir;
  }();
  return results;
}

TEST(PaperLatexTest, ExamplePaperCompilesWithoutOverfullBoxes) {
  const fs::path results = PaperResults();
  const fs::path dir = results.parent_path() / "latex";
  fs::create_directories(dir);
  fs::copy_file(testing::kSource / "examples" / "latex" / "paper.tex", dir / "paper.tex",
                fs::copy_options::overwrite_existing);
  fs::remove(dir / "results");
  fs::create_directory_symlink(results, dir / "results");
  const int status = Shell("cd '" + dir.string() +
                               "' && pdflatex -interaction=nonstopmode -halt-on-error paper.tex",
                           dir / "pdflatex.out");
  const std::string log = ReadText(dir / "paper.log");
  ASSERT_EQ(status, 0) << ReadText(dir / "pdflatex.out");
  EXPECT_THAT(log, ::testing::Not(::testing::HasSubstr("Overfull \\hbox"))) << log;
  EXPECT_THAT(log, ::testing::Not(::testing::HasSubstr("LaTeX Error"))) << log;
  EXPECT_THAT(log, ::testing::Not(::testing::HasSubstr("LaTeX Warning: File"))) << log;
  EXPECT_TRUE(fs::exists(dir / "paper.pdf"));
  // Every figure and both tables went in.
  EXPECT_THAT(log, ::testing::HasSubstr("paper_table.tex"));
  EXPECT_THAT(log, ::testing::HasSubstr("paper_table_compact.tex"));
  EXPECT_THAT(log, ::testing::HasSubstr("timelapse_scenario2_dense_merge_pomdp_abt.pdf"));
}

// Page width [pt] of a PDF from pdfinfo, and whether pdffonts lists a Type 3 font.
struct PdfFacts {
  double width_pt = 0.0;
  bool type3 = true;
  std::string fonts;
};

PdfFacts Facts(const fs::path& pdf, const fs::path& scratch) {
  PdfFacts facts;
  Shell("pdfinfo '" + pdf.string() + "'", scratch / "pdfinfo.txt");
  const std::string info = ReadText(scratch / "pdfinfo.txt");
  std::smatch match;
  if (std::regex_search(info, match, std::regex(R"(Page size:\s+([0-9.]+) x ([0-9.]+) pts)"))) {
    facts.width_pt = std::stod(match[1]);
  }
  if (Shell("pdffonts '" + pdf.string() + "'", scratch / "pdffonts.txt") == 0) {
    facts.fonts = ReadText(scratch / "pdffonts.txt");
    facts.type3 = facts.fonts.find("Type 3") != std::string::npos;
  }
  return facts;
}

TEST(PaperLatexTest, FiguresHaveTheirWidthAndNoType3Fonts) {
  const fs::path results = PaperResults();
  int checked = 0;
  for (const auto& [folder, width_pt] : std::vector<std::pair<std::string, double>>{
           {"figures_column", 3.5 * 72}, {"figures_text", 7.16 * 72}}) {
    for (const auto& entry : fs::directory_iterator(results / folder)) {
      if (entry.path().extension() != ".pdf") continue;
      SCOPED_TRACE(entry.path().string());
      const PdfFacts facts = Facts(entry.path(), results);
      EXPECT_NEAR(facts.width_pt, width_pt, 0.6);
      EXPECT_FALSE(facts.type3) << facts.fonts;
      EXPECT_THAT(facts.fonts, ::testing::HasSubstr("TrueType")) << "fonts embedded as TrueType";
      ++checked;
    }
    // PNGs at 300 dpi: as many pixels across as 300 per inch of width.
    const fs::path png = results / folder / "box_merge_time.png";
    ASSERT_TRUE(fs::exists(png));
    Shell("python3 -c \"import struct,sys; d=open(sys.argv[1],'rb').read(24); "
          "print(struct.unpack('>I', d[16:20])[0])\" '" + png.string() + "'",
          results / "png_width.txt");
    EXPECT_NEAR(std::stod(ReadText(results / "png_width.txt")), width_pt / 72 * 300, 2.0);
  }
  EXPECT_EQ(checked, 2 * (2 * 2 + 3));  // per planner: time-lapse, inputs; box plots, CDF
}

}  // namespace
}  // namespace merge
