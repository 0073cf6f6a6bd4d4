#pragma once
// Paper tables: LaTeX tables that go into a paper as they are, beside the full summary tables.
//
//   paper_table.tex          fits a two-column `table*` (IEEEtran text width, about 516 pt):
//                            Scenario | Planner | the chosen columns
//   paper_table_compact.tex  fits one column (252 pt): the scenario as a group heading, then
//                            Planner | the chosen columns with short headers
//   labels.csv               id,label for every scenario and planner variant (plot_results uses
//                            the same names)
//
// Each file holds a tabular only (put it in your own table / table* with a caption); it needs
// \usepackage{booktabs} and nothing else (named in its header comment). Cells give the mean
// (rates in %); with `ci` a second row per planner gives the 95 % interval in \scriptsize (Wilson
// for rates, bootstrap of the mean for numbers, as in summary.csv). The best value per scenario
// and column is bold. Names are the labels of the config (`label:` of a planner entry,
// `tables.labels` for anything), the ids otherwise; runs.csv and summary.csv keep the ids.
//
// Columns (`tables.columns` in a config, `make_tables --columns`), in the order given:
//   success, collision, at_fault, off_road, not_merged, comfort, merge_time, min_ttc, min_gap,
//   jerk, speed_error, plan_mean, plan_p95, plan_max
// Default: success, at_fault, merge_time, min_ttc, plan_p95.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "experiments/tables.h"

namespace merge {

struct PaperTableOptions {
  std::vector<std::string> columns = {"success", "at_fault", "merge_time", "min_ttc", "plan_p95"};
  bool ci = true;
  /// Readable names by scenario or variant id (a variant "p[k=v]" of a labelled planner "p" is
  /// "LABEL [k=v]").
  std::map<std::string, std::string> labels;
};

/// The known paper column names, in the order of the header comment.
const std::vector<std::string>& PaperColumnNames();
/// Whether `name` is a paper column.
bool IsPaperColumn(const std::string& name);
/// PaperColumnNames() joined by ", " (for messages).
std::string PaperColumnList();

/// The label of a scenario or variant id (see PaperTableOptions::labels).
std::string LabelOf(const std::string& id, const std::map<std::string, std::string>& labels);

/// The two tables' LaTeX text, and labels.csv (for tests and tools).
std::string PaperTableTex(const std::vector<SummaryRow>& rows, const PaperTableOptions& options);
std::string CompactPaperTableTex(const std::vector<SummaryRow>& rows,
                                 const PaperTableOptions& options);
std::string LabelsCsv(const std::vector<SummaryRow>& rows, const PaperTableOptions& options);

/// Writes paper_table.tex, paper_table_compact.tex and labels.csv into `out_dir`. Throws
/// std::invalid_argument for an unknown column.
void WritePaperTables(const std::vector<SummaryRow>& rows, const std::filesystem::path& out_dir,
                      const PaperTableOptions& options);

/// The `tables` section of a results folder's manifest.yaml (config.tables: columns, ci,
/// labels), or the defaults where absent.
PaperTableOptions PaperTableOptionsFromManifest(const std::filesystem::path& manifest);

}  // namespace merge
