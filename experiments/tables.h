#pragma once
// Result tables made from runs.csv alone, so merged or resumed results give the same tables:
//  - summary.csv: per scenario and planner variant, every metric of runs.csv: rates (the
//    boolean metrics) with 95 % Wilson intervals, numbers with n, mean, sd and a 95 % percentile
//    bootstrap interval of the mean, outcome counts;
//  - summary.md / summary.tex (booktabs): the paper's columns, mean +- sd [CI] and rate [CI], the
//    best value per scenario and column in bold (all tied best values; none when every row ties);
//  - compare.csv / compare.md / compare.tex: for a reference variant, the paired difference
//    (variant - reference, paired by run index k, which saw the same observation noise) per
//    scenario and metric with a bootstrap CI of the mean difference and the Wilcoxon
//    signed-rank p-value.
// Conventions: numbers are averaged over the runs where they are finite (merge time over the runs
// that merged); min_ttc_s is censored at the TTC horizon (inf, "no conflict within the horizon",
// counts as the horizon) so that safe runs pull the mean up instead of dropping out; planner
// crash / hang rows count as runs (not successful) with undefined numbers.

#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "experiments/inference.h"
#include "experiments/runs_table.h"

namespace merge {

/// NaN: a table value that is not defined.
inline constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

struct TablesOptions {
  /// compare.md's reference variant; "" picks the first variant of runs.csv.
  std::string reference;
  int bootstrap_resamples = 2000;
  /// min_ttc_s values above this (inf included) count as this [s]; the metrics' TTC horizon.
  double ttc_cap_s = 5.0;
};

struct PaperTableOptions;

/// One metric of one summary row: a rate (mean = successes / n, ci = Wilson) or a number
/// (mean, sd over the n finite values, ci = bootstrap of the mean).
struct MetricSummary {
  bool is_rate = false;
  int n = 0;
  double mean = kNoValue;
  double sd = kNoValue;
  Interval ci;
};

struct SummaryRow {
  std::string scenario;
  std::string variant;            ///< the row label
  std::string planner, type;      ///< the entry it derives from
  double control_period_s = 0.0;  ///< NaN for the human reference
  int runs = 0;
  std::map<std::string, MetricSummary> metrics;  ///< by runs.csv column
  std::map<std::string, int> outcomes;           ///< runs per outcome text
};

/// Groups `runs` by scenario and variant (each in first-appearance order).
std::vector<SummaryRow> Summarize(const RunsTable& runs, const TablesOptions& options = {});

struct CompareRow {
  std::string scenario, variant, reference, metric;
  int n = 0;                          ///< pairs where both values are defined
  double reference_mean = kNoValue;  ///< over those pairs
  double variant_mean = kNoValue;
  double mean_difference = kNoValue; ///< variant - reference
  Interval ci;                        ///< bootstrap of the mean difference
  double p_value = kNoValue;         ///< Wilcoxon signed-rank, two-sided
};

/// The paired comparison of every variant with options.reference (see the file comment); rows
/// with no defined pair are left out. Empty if the reference has no runs.
std::vector<CompareRow> Compare(const RunsTable& runs, const TablesOptions& options = {});

/// The reference Compare uses: options.reference, or the first variant of `runs`.
std::string ResolveReference(const RunsTable& runs, const TablesOptions& options);

/// `text` with LaTeX's special characters escaped (_ % & # $ { } ~ ^ \).
std::string LatexEscape(const std::string& text);

/// The Markdown summary table alone (the README shows it).
std::string SummaryMarkdown(const std::vector<SummaryRow>& rows);

/// Writes summary.{csv,md,tex} and compare.{csv,md,tex} into `out_dir`, and the paper tables
/// (paper_table.tex, paper_table_compact.tex, labels.csv: experiments/paper_tables.h) with
/// `paper` (nullptr: the defaults).
void WriteTables(const RunsTable& runs, const std::filesystem::path& out_dir,
                 const TablesOptions& options = {}, const PaperTableOptions* paper = nullptr);

/// make_tables: re-makes the tables of `results_dir` from its runs.csv. The reference is
/// `reference` if not empty, else manifest.yaml's config.reference if there is a manifest, else
/// the first variant; the paper tables take manifest.yaml's config.tables, with `paper_columns`
/// (if not empty) and `paper_ci` (if given) in place of its columns and ci. Returns the reference
/// used. Throws std::runtime_error on a missing or malformed runs.csv or an unknown column.
std::string MakeTables(const std::filesystem::path& results_dir, const std::string& reference = "",
                       const std::vector<std::string>& paper_columns = {},
                       std::optional<bool> paper_ci = std::nullopt);

}  // namespace merge
