#pragma once
// What the result tables' computation (tables.cc) and their writers (tables_writers.cc) share:
// which columns are rates, the display columns and layouts, groups and variants of a runs table.
// Internal to experiments/.

#include <cstdint>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "experiments/tables.h"

namespace merge::tables_internal {

enum class Better { kHigher, kLower };

// A column of summary.md / summary.tex.
struct DisplayColumn {
  const char* metric;
  const char* md_label;
  const char* tex_label;
  Better better;
  int digits;
};

// How a summary table is grouped and laid out.
struct SummaryLayout {
  std::string group_column;  // runs.csv column of the groups
  std::string stem;          // file name without the extension
  std::string title;         // of the .md
  std::string md_group;      // header of the group column
  std::string tex_group;
  const std::vector<DisplayColumn>* columns;
  bool pooled;  // groups of several scenarios: a scenarios column, the outcome rates
};

// The group of summary_overall's rows.
inline constexpr const char* kOverallGroup = "all";

// The boolean metrics of runs.csv: summarised as rates with Wilson intervals.
const std::set<std::string>& RateColumns();

// Rates read from the outcome, for outcomes without a boolean column: name -> outcomes counted.
const std::vector<std::pair<std::string, std::vector<std::string>>>& OutcomeRates();

bool IsRate(const std::string& metric);

// A metric column whose defined values are not all numbers (outcome, collision_kind, traffic
// mode, ...): counted, not averaged.
bool IsTextColumn(const RunsTable& runs, const std::string& column);

const std::vector<DisplayColumn>& DisplayColumns();

// The columns of summary_by_tier / summary_by_regime .md / .tex.
const std::vector<DisplayColumn>& GroupDisplayColumns();

const SummaryLayout& ScenarioLayout();

// summary_overall: every variant pooled over all scenarios (group column empty, rows "all").
const SummaryLayout& OverallLayout();
const std::vector<SummaryLayout>& PooledLayouts();

// The metrics of compare.md, in order.
const std::vector<std::string>& CompareMetrics();

// The outcomes in the order the tables list them; others follow alphabetically.
const std::vector<std::string>& KnownOutcomes();

// The value a metric contributes: NaN if it does not (undefined, or inf where a mean needs a
// finite value); min_ttc_s censored at the cap.
double MetricValue(const RunsTable& runs, std::size_t row, const std::string& column,
                   const TablesOptions& options);

std::uint64_t BootstrapSeed(const std::string& a, const std::string& b, const std::string& c,
                            const std::string& d = "");

MetricSummary SummarizeValues(const std::vector<double>& values, bool is_rate, std::uint64_t seed,
                              int resamples);

std::vector<std::string> OrderedUnique(const RunsTable& runs, const std::string& column);

// The groups of `column` in table order: first appearance, tiers easy, medium, hard and then the
// others alphabetically; the empty value (runs without the label) last.
std::vector<std::string> GroupOrder(const RunsTable& runs, const std::string& column);

// The group as a table shows it.
std::string GroupText(const std::string& group);

// The variant label of a row (runs.csv of issue 3 had no variant column: the planner then).
const std::string& VariantOf(const RunsTable& runs, std::size_t row);

std::vector<std::string> Variants(const RunsTable& runs);

}  // namespace merge::tables_internal
