// make_tables RESULTS_DIR... [--reference NAME] [--columns a,b,c] [--ci | --no-ci]
// Re-makes summary.{csv,md,tex} and compare.{csv,md,tex} of each results folder from its runs.csv
// alone (experiments/tables.h), so merged or resumed results give the same tables, and the paper
// tables paper_table.tex (two-column table*) and paper_table_compact.tex (one column) with the
// config's `tables` section (experiments/paper_tables.h), --columns / --ci overriding it; also
// failures.{csv,md} (the failure taxonomy) and, when runs.csv's tier / regime columns (the
// scenarios' labels) are set, summary_by_tier.{csv,md,tex} / summary_by_regime.{csv,md,tex}.
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "experiments/tables.h"

int main(int argc, char** argv) {
  CLI::App app{"merge-bench: re-make the result tables of a results folder from its runs.csv"};
  std::vector<std::string> dirs;
  std::string reference;
  std::vector<std::string> columns;
  bool ci = false, no_ci = false;
  app.add_option("results_dirs", dirs, "results folders (holding runs.csv)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--reference", reference,
                 "compare.md reference variant (default: manifest.yaml's, else the first)");
  app.add_option("--columns", columns,
                 "paper table columns, comma-separated (default: the config's tables.columns, "
                 "else success,at_fault,merge_time,min_ttc,plan_p95)")
      ->delimiter(',');
  auto* ci_flag =
      app.add_flag("--ci", ci, "95 % intervals in the paper tables (default: the config's)");
  app.add_flag("--no-ci", no_ci, "means only in the paper tables")->excludes(ci_flag);
  CLI11_PARSE(app, argc, argv);
  std::optional<bool> paper_ci;
  if (ci) paper_ci = true;
  if (no_ci) paper_ci = false;
  for (const std::string& dir : dirs) {
    try {
      const std::string used = merge::MakeTables(dir, reference, columns, paper_ci);
      const std::filesystem::path folder(dir);
      std::cout << dir << ": summary.md/.csv/.tex, compare.md/.csv/.tex (reference " << used
                << "), paper_table.tex, paper_table_compact.tex, labels.csv, failures.md/.csv";
      for (const char* stem : {"summary_by_tier", "summary_by_regime"}) {
        if (std::filesystem::exists(folder / (std::string(stem) + ".md"))) {
          std::cout << ", " << stem << ".md/.csv/.tex";
        }
      }
      std::cout << '\n';
    } catch (const std::exception& error) {
      std::cerr << "make_tables: " << error.what() << '\n';
      return 1;
    }
  }
  return 0;
}
