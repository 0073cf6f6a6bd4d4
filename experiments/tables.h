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
//    signed-rank p-value; with several scenarios first pooled over all of them (every pair by
//    scenario and run in one bootstrap and one Wilcoxon test, scenario "(all scenarios)");
//  - summary_by_tier.{csv,md,tex} when some run has a tier, summary_by_regime.{csv,md,tex} when
//    some run has a regime (runs.csv columns from the scenarios' labels, experiments/
//    runs_table.h): as summary.*, one row per group and planner variant, pooled over all runs of
//    the group's scenarios; tiers in the order easy, medium, hard, then others alphabetically,
//    regimes in first-appearance order, runs without the label last as the group "";
//  - failures.{csv,md}: the failure taxonomy (FailureTaxonomy), always.
// Conventions: numbers are averaged over the runs where they are finite (merge time over the runs
// that merged); min_ttc_s is censored at the TTC horizon (inf, "no conflict within the horizon",
// counts as the horizon) so that safe runs pull the mean up instead of dropping out; planner
// crash / hang rows count as runs (not successful) with undefined numbers.
// Rates without a boolean column of their own come from the outcome: not_merged (outcome
// not_merged) and timeout (outcome planner_hang: with run_experiment --isolate, the run's child
// process was still running at the run's wall-clock limit, --run-timeout, and was killed; a
// planning call over its budget, runs.csv's plan_timeouts, is not a timeout of the run: its
// control is still applied).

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
  std::string group;              ///< the value of the grouping column: the scenario (summary.*),
                                  ///< the tier or the regime (summary_by_*.*)
  int scenarios = 0;              ///< distinct scenarios pooled in the row
  std::string variant;            ///< the row label
  std::string planner, type;      ///< the entry it derives from
  double control_period_s = 0.0;  ///< NaN for the human reference
  int runs = 0;
  std::map<std::string, MetricSummary> metrics;  ///< by runs.csv column, and the outcome
                                                 ///< rates not_merged and timeout
  std::map<std::string, int> outcomes;           ///< runs per outcome text
};

/// Groups `runs` by the runs.csv column `group_column` and variant: scenarios and variants in
/// first-appearance order, tiers and regimes as in the file comment.
std::vector<SummaryRow> Summarize(const RunsTable& runs, const TablesOptions& options = {},
                                  const std::string& group_column = "scenario");

/// The failure kind of a runs.csv row, "" if the run succeeded (success = 1):
///   collision_at_fault[:KIND], collision_not_at_fault[:KIND]  outcome collision, by
///       at_fault_collision; KIND is collision_kind (ego_front, lateral_ego_lane_change,
///       rear_end_by_other, lateral_by_other), left out when empty
///   off_road, not_merged, planner_error, planner_crash  the outcome
///   merged_past_lane_end  outcome merged but not a success: the lane change came after the end
///       of the start lane (remaining_lane_m < 0)
///   timeout  outcome planner_hang (see the file comment)
///   any other outcome text as it is ("unknown" if empty).
/// not_merged is not split further: runs.csv does not tell an ego that stopped from one still
/// driving when the scenario's time ran out (both run the full duration).
std::string FailureKind(const RunsTable& runs, std::size_t row);

/// One failure kind of one planner variant (a row of failures.csv).
struct FailureRow {
  std::string variant, planner, type;
  int runs = 0;                 ///< the variant's runs (all scenarios)
  std::string kind;             ///< FailureKind
  int count = 0;                ///< runs of this kind
  double share = kNoValue;      ///< count / runs
  /// The example: the first run of this kind in runs.csv (the lowest run_index).
  std::string example_scenario;
  int example_run = -1;         ///< k
  long long example_run_index = -1;
  /// The moment to look at [s]: collision_t_s for collisions, merge_time_s for
  /// merged_past_lane_end, else duration_s (the run's end); 0 where undefined (crash, hang).
  double example_t_s = 0.0;
};

/// Every failed run of `runs` counted by variant (first-appearance order) and kind (collisions
/// at fault, not at fault, off_road, not_merged, merged_past_lane_end, planner_error,
/// planner_crash, timeout, then others alphabetically). Variants without failures have no row.
std::vector<FailureRow> FailureTaxonomy(const RunsTable& runs);

/// make_report's link into the replay of one run at time t_s [s]:
/// "report.html#replay=SCENARIO,VARIANT,,RUN,T" (BESIDE empty: the page's default second
/// planner), SCENARIO and VARIANT percent-encoded (a comma in a sweep variant as %2C).
std::string ReplayLink(const std::string& scenario, const std::string& variant, int run,
                       double t_s);

struct CompareRow {
  std::string scenario, variant, reference, metric;
  int n = 0;                          ///< pairs where both values are defined
  double reference_mean = kNoValue;  ///< over those pairs
  double variant_mean = kNoValue;
  double mean_difference = kNoValue; ///< variant - reference
  Interval ci;                        ///< bootstrap of the mean difference
  double p_value = kNoValue;         ///< Wilcoxon signed-rank, two-sided
};

/// The scenario of compare's pooled rows: every pair (same scenario, same run k) of every
/// scenario in one test.
inline constexpr const char* kAllScenarios = "(all scenarios)";

/// The paired comparison of every variant with options.reference (see the file comment): with
/// more than one scenario first the pooled rows (scenario kAllScenarios), then per scenario;
/// rows with no defined pair are left out. Empty if the reference has no runs.
std::vector<CompareRow> Compare(const RunsTable& runs, const TablesOptions& options = {});

/// The reference Compare uses: options.reference, or the first variant of `runs`.
std::string ResolveReference(const RunsTable& runs, const TablesOptions& options);

/// `text` with LaTeX's special characters escaped (_ % & # $ { } ~ ^ \).
std::string LatexEscape(const std::string& text);

/// The Markdown summary table alone (the README shows it).
std::string SummaryMarkdown(const std::vector<SummaryRow>& rows);

/// Writes summary.{csv,md,tex}, compare.{csv,md,tex}, failures.{csv,md} and, where runs have
/// tiers / regimes, summary_by_tier.{csv,md,tex} / summary_by_regime.{csv,md,tex} (removing
/// stale ones where they have none) into `out_dir`, and the paper tables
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
