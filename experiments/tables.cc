#include "experiments/tables.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "experiments/paper_tables.h"
#include "experiments/tables_parts.h"
#include "metrics/run_metrics.h"
#include "metrics/statistics.h"
#include "utilities/seeds.h"

namespace merge {
namespace tables_internal {

// The boolean metrics of runs.csv: summarised as rates with Wilson intervals.
const std::set<std::string>& RateColumns() {
  static const std::set<std::string> kRates = {
      "success",       "merged",      "collision",         "at_fault_collision", "off_road",
      "planner_error", "comfortable", "excused_collision", "ego_failure"};
  return kRates;
}

// Rates read from the outcome, for outcomes without a boolean column: name -> outcomes counted.
const std::vector<std::pair<std::string, std::vector<std::string>>>& OutcomeRates() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> kRates = {
      {"not_merged", {"not_merged"}}, {"timeout", {"planner_hang"}}};
  return kRates;
}

bool IsRate(const std::string& metric) {
  if (RateColumns().count(metric)) return true;
  return std::any_of(OutcomeRates().begin(), OutcomeRates().end(),
                     [&](const auto& rate) { return rate.first == metric; });
}

// A metric column whose defined values are not all numbers (outcome, collision_kind, traffic
// mode, ...): counted, not averaged.
bool IsTextColumn(const RunsTable& runs, const std::string& column) {
  const int index = runs.Column(column);
  if (index < 0) return true;
  for (const auto& row : runs.rows) {
    const std::string& text = row[index];
    if (!text.empty() && !ParseMetricNumber(text)) return true;
  }
  return false;
}

const std::vector<DisplayColumn>& DisplayColumns() {
  static const std::vector<DisplayColumn> kColumns = {
      {"success", "success", "Success", Better::kHigher, 0},
      {"collision", "collision", "Collision", Better::kLower, 0},
      {"at_fault_collision", "at fault", "At fault", Better::kLower, 0},
      {"comfortable", "comfortable", "Comfortable", Better::kHigher, 0},
      {"merge_time_s", "merge time [s]", "Merge time [s]", Better::kLower, 2},
      {"min_ttc_s", "min TTC [s]", "Min TTC [s]", Better::kHigher, 2},
      {"max_abs_jerk_mps3", "max jerk [m/s³]", "Max jerk [m/s$^3$]", Better::kLower, 2},
      {"speed_rms_error_mps", "speed RMS error [m/s]", "Speed RMS err. [m/s]", Better::kLower, 2},
      {"safety_overrides", "overrides", "Overrides", Better::kLower, 2},
      {"plan_ms_p95", "plan p95 [ms]", "Plan p95 [ms]", Better::kLower, 2},
  };
  return kColumns;
}

// The columns of summary_by_tier / summary_by_regime .md / .tex.
const std::vector<DisplayColumn>& GroupDisplayColumns() {
  static const std::vector<DisplayColumn> kColumns = {
      {"success", "success", "Success", Better::kHigher, 0},
      {"ego_failure", "ego failure", "Ego failure", Better::kLower, 0},
      {"at_fault_collision", "at fault", "At fault", Better::kLower, 0},
      {"excused_collision", "excused", "Excused", Better::kLower, 0},
      {"not_merged", "not merged", "Not merged", Better::kLower, 0},
      {"off_road", "off road", "Off road", Better::kLower, 0},
      {"timeout", "timeout", "Timeout", Better::kLower, 0},
      {"merge_time_s", "merge time [s]", "Merge time [s]", Better::kLower, 2},
      {"min_ttc_s", "min TTC [s]", "Min TTC [s]", Better::kHigher, 2},
      {"comfortable", "comfortable", "Comfortable", Better::kHigher, 0},
      {"safety_overrides", "overrides", "Overrides", Better::kLower, 2},
  };
  return kColumns;
}

const SummaryLayout& ScenarioLayout() {
  static const SummaryLayout kLayout = {"scenario", "summary", "Summary", "scenario", "Scenario",
                                        &DisplayColumns(), false};
  return kLayout;
}

const SummaryLayout& OverallLayout() {
  static const SummaryLayout kLayout = {"",      "summary_overall", "Summary over all scenarios",
                                        "scope", "Scope",           &GroupDisplayColumns(),
                                        true};
  return kLayout;
}

const std::vector<SummaryLayout>& PooledLayouts() {
  static const std::vector<SummaryLayout> kLayouts = {
      {"tier", "summary_by_tier", "Summary by tier", "tier", "Tier", &GroupDisplayColumns(), true},
      {"regime", "summary_by_regime", "Summary by regime", "regime", "Regime",
       &GroupDisplayColumns(), true}};
  return kLayouts;
}

// The metrics of compare.md, in order.
const std::vector<std::string>& CompareMetrics() {
  static const std::vector<std::string> kMetrics = {
      "success",           "collision",           "merge_time_s", "min_ttc_s",
      "max_abs_jerk_mps3", "speed_rms_error_mps", "plan_ms_mean"};
  return kMetrics;
}

// The outcomes in the order the tables list them; others follow alphabetically.
const std::vector<std::string>& KnownOutcomes() {
  static const std::vector<std::string> kOutcomes = {
      "merged",        "not_merged",    "collision",   "off_road",
      "planner_error", "planner_crash", "planner_hang"};
  return kOutcomes;
}

// The value a metric contributes: NaN if it does not (undefined, or inf where a mean needs a
// finite value); min_ttc_s censored at the cap.
double MetricValue(const RunsTable& runs, std::size_t row, const std::string& column,
                   const TablesOptions& options) {
  double value = runs.Number(row, column);
  if (std::isnan(value)) return value;
  if (RateColumns().count(column)) return value > 0.5 ? 1.0 : 0.0;
  if (column == "min_ttc_s") value = std::min(value, options.ttc_cap_s);
  return std::isfinite(value) ? value : NAN;
}

std::uint64_t BootstrapSeed(const std::string& a, const std::string& b, const std::string& c,
                            const std::string& d) {
  return StableHash(a + '\x1f' + b + '\x1f' + c + '\x1f' + d);
}

MetricSummary SummarizeValues(const std::vector<double>& values, bool is_rate,
                              std::uint64_t seed, int resamples) {
  MetricSummary s;
  s.is_rate = is_rate;
  s.n = static_cast<int>(values.size());
  if (values.empty()) return s;
  s.mean = Mean(values);
  if (is_rate) {
    const int successes = static_cast<int>(std::lround(s.mean * s.n));
    s.ci = WilsonInterval(successes, s.n);
  } else {
    s.sd = SampleStandardDeviation(values);
    s.ci = BootstrapMeanInterval(values, seed, resamples);
  }
  return s;
}

std::vector<std::string> OrderedUnique(const RunsTable& runs, const std::string& column) {
  std::vector<std::string> values;
  std::set<std::string> seen;
  const int index = runs.Column(column);
  for (const auto& row : runs.rows) {
    const std::string& value = index < 0 ? std::string() : row[index];
    if (seen.insert(value).second) values.push_back(value);
  }
  return values;
}

// The groups of `column` in table order: first appearance, tiers easy, medium, hard and then the
// others alphabetically; the empty value (runs without the label) last.
std::vector<std::string> GroupOrder(const RunsTable& runs, const std::string& column) {
  std::vector<std::string> groups = OrderedUnique(runs, column);
  if (column == "tier") {
    static const std::vector<std::string> kTiers = {"easy", "medium", "hard"};
    auto rank = [](const std::string& tier) {
      const auto it = std::find(kTiers.begin(), kTiers.end(), tier);
      return it == kTiers.end() ? kTiers.size() : static_cast<std::size_t>(it - kTiers.begin());
    };
    std::sort(groups.begin(), groups.end(), [&](const std::string& a, const std::string& b) {
      return std::make_pair(rank(a), a) < std::make_pair(rank(b), b);
    });
  }
  std::stable_partition(groups.begin(), groups.end(),
                        [](const std::string& g) { return !g.empty(); });
  return groups;
}

// The group as a table shows it.
std::string GroupText(const std::string& group) { return group.empty() ? "(none)" : group; }

// The variant label of a row (runs.csv of issue 3 had no variant column: the planner then).
const std::string& VariantOf(const RunsTable& runs, std::size_t row) {
  return runs.Column("variant") >= 0 ? runs.Text(row, "variant") : runs.Text(row, "planner");
}

std::vector<std::string> Variants(const RunsTable& runs) {
  std::vector<std::string> values;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const std::string& value = VariantOf(runs, r);
    if (std::find(values.begin(), values.end(), value) == values.end()) values.push_back(value);
  }
  return values;
}

}  // namespace tables_internal

using namespace tables_internal;  // NOLINT(build/namespaces): this file defines them

std::vector<SummaryRow> Summarize(const RunsTable& runs, const TablesOptions& options,
                                  const std::string& group_column) {
  std::vector<SummaryRow> summary;
  std::set<std::string> text_columns;
  for (const std::string& column : MetricsColumnNames()) {
    if (IsTextColumn(runs, column)) text_columns.insert(column);
  }
  // The rows of each (group, variant), in file order.
  const int group_index = runs.Column(group_column);
  std::map<std::pair<std::string, std::string>, std::vector<std::size_t>> members_of;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const std::string group = group_index < 0 ? std::string() : runs.rows[r][group_index];
    members_of[{group, VariantOf(runs, r)}].push_back(r);
  }
  const std::vector<std::string> groups = GroupOrder(runs, group_column);
  const std::vector<std::string> variants = Variants(runs);
  for (const std::string& group : groups) {
    for (const std::string& variant : variants) {
      const auto found = members_of.find({group, variant});
      if (found == members_of.end()) continue;
      const std::vector<std::size_t>& members = found->second;
      SummaryRow row;
      row.group = group;
      row.variant = variant;
      row.planner = runs.Text(members.front(), "planner");
      row.type = runs.Text(members.front(), "type");
      row.control_period_s = runs.Number(members.front(), "control_period_s");
      row.runs = static_cast<int>(members.size());
      std::set<std::string> scenarios;
      for (const std::size_t r : members) {
        ++row.outcomes[runs.Text(r, "outcome")];
        scenarios.insert(runs.Text(r, "scenario"));
      }
      row.scenarios = static_cast<int>(scenarios.size());
      // summary.csv's intervals are seeded by (scenario, variant, metric); the pooled tables'
      // by (column=group, variant, metric).
      const std::string seed_key = group_column == "scenario" ? group : group_column + "=" + group;
      for (const std::string& column : MetricsColumnNames()) {
        if (text_columns.count(column)) continue;
        std::vector<double> values;
        for (const std::size_t r : members) {
          const double v = MetricValue(runs, r, column, options);
          if (!std::isnan(v)) values.push_back(v);
        }
        row.metrics[column] = SummarizeValues(values, RateColumns().count(column) > 0,
                                              BootstrapSeed(seed_key, variant, column),
                                              options.bootstrap_resamples);
      }
      for (const auto& [name, counted] : OutcomeRates()) {
        std::vector<double> values;
        for (const std::size_t r : members) {
          const std::string& outcome = runs.Text(r, "outcome");
          values.push_back(std::find(counted.begin(), counted.end(), outcome) != counted.end());
        }
        row.metrics[name] = SummarizeValues(values, true, 0, options.bootstrap_resamples);
      }
      summary.push_back(std::move(row));
    }
  }
  return summary;
}

std::string ResolveReference(const RunsTable& runs, const TablesOptions& options) {
  if (!options.reference.empty()) return options.reference;
  const std::vector<std::string> variants = Variants(runs);
  return variants.empty() ? std::string() : variants.front();
}

std::vector<CompareRow> Compare(const RunsTable& runs, const TablesOptions& options) {
  const std::string reference = ResolveReference(runs, options);
  const std::vector<std::string> scenarios = OrderedUnique(runs, "scenario");
  // The pairs (variant's row, reference's row) of every variant: same scenario, same run k.
  std::map<std::pair<std::string, long>, std::size_t> reference_rows;  // (scenario, k) -> row
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    if (VariantOf(runs, r) == reference) {
      reference_rows[{runs.Text(r, "scenario"), std::lround(runs.Number(r, "run"))}] = r;
    }
  }
  // variant -> scenario -> pairs
  std::map<std::string, std::map<std::string, std::vector<std::pair<std::size_t, std::size_t>>>>
      pairs;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const std::string& variant = VariantOf(runs, r);
    if (variant == reference) continue;
    const std::string& scenario = runs.Text(r, "scenario");
    const auto it = reference_rows.find({scenario, std::lround(runs.Number(r, "run"))});
    if (it != reference_rows.end()) pairs[variant][scenario].emplace_back(r, it->second);
  }

  std::vector<CompareRow> out;
  const auto compare = [&](const std::string& scenario, const std::string& variant,
                           const std::vector<std::pair<std::size_t, std::size_t>>& matched) {
    for (const std::string& metric : CompareMetrics()) {
      if (runs.Column(metric) < 0) continue;
      std::vector<double> a, b, d;
      for (const auto& [row, reference_row] : matched) {
        const double x = MetricValue(runs, row, metric, options);
        const double y = MetricValue(runs, reference_row, metric, options);
        if (std::isnan(x) || std::isnan(y)) continue;
        a.push_back(x);
        b.push_back(y);
        d.push_back(x - y);
      }
      if (d.empty()) continue;
      CompareRow row;
      row.scenario = scenario;
      row.variant = variant;
      row.reference = reference;
      row.metric = metric;
      row.n = static_cast<int>(d.size());
      row.variant_mean = Mean(a);
      row.reference_mean = Mean(b);
      row.mean_difference = Mean(d);
      row.ci = BootstrapMeanInterval(d, BootstrapSeed(scenario, variant, metric, reference),
                                     options.bootstrap_resamples);
      row.p_value = WilcoxonSignedRankP(d);
      out.push_back(std::move(row));
    }
  };
  const std::vector<std::string> variants = Variants(runs);
  // Pooled first: one test over every pair of every scenario, where a scenario's few runs alone
  // cannot reach significance (a one-run suite has one pair per scenario).
  if (scenarios.size() > 1) {
    for (const std::string& variant : variants) {
      const auto found = pairs.find(variant);
      if (found == pairs.end()) continue;
      std::vector<std::pair<std::size_t, std::size_t>> all;
      for (const std::string& scenario : scenarios) {
        const auto in = found->second.find(scenario);
        if (in != found->second.end()) all.insert(all.end(), in->second.begin(), in->second.end());
      }
      compare(std::string(kAllScenarios), variant, all);
    }
  }
  for (const std::string& scenario : scenarios) {
    for (const std::string& variant : variants) {
      const auto found = pairs.find(variant);
      if (found == pairs.end()) continue;
      const auto in = found->second.find(scenario);
      if (in != found->second.end()) compare(scenario, variant, in->second);
    }
  }
  return out;
}

std::string FailureKind(const RunsTable& runs, std::size_t row) {
  const std::string& outcome = runs.Text(row, "outcome");
  double success = runs.Number(row, "success");
  if (std::isnan(success)) success = outcome == "merged" ? 1.0 : 0.0;
  if (success > 0.5) return std::string();
  if (outcome == "planner_hang") return "timeout";
  if (outcome == "merged") return "merged_past_lane_end";
  if (outcome == "collision") {
    const std::string base = runs.Number(row, "at_fault_collision") > 0.5
                                 ? "collision_at_fault"
                                 : "collision_not_at_fault";
    const std::string& kind = runs.Text(row, "collision_kind");
    return kind.empty() ? base : base + ":" + kind;
  }
  return outcome.empty() ? std::string("unknown") : outcome;
}

std::vector<FailureRow> FailureTaxonomy(const RunsTable& runs) {
  const std::vector<std::string> variants = Variants(runs);
  std::map<std::string, int> runs_of;                                      // variant -> runs
  std::map<std::pair<std::string, std::string>, FailureRow> by_kind;       // (variant, kind)
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const std::string& variant = VariantOf(runs, r);
    ++runs_of[variant];
    const std::string kind = FailureKind(runs, r);
    if (kind.empty()) continue;
    FailureRow& row = by_kind[{variant, kind}];
    if (row.count++ > 0) continue;
    row.variant = variant;
    row.planner = runs.Text(r, "planner");
    row.type = runs.Text(r, "type");
    row.kind = kind;
    row.example_scenario = runs.Text(r, "scenario");
    const double run = runs.Number(r, "run");
    row.example_run = std::isfinite(run) ? static_cast<int>(std::lround(run)) : -1;
    const double run_index = runs.Number(r, "run_index");
    row.example_run_index = std::isfinite(run_index) ? std::llround(run_index) : -1;
    const char* time_column = kind.rfind("collision", 0) == 0 ? "collision_t_s"
                              : kind == "merged_past_lane_end" ? "merge_time_s"
                                                               : "duration_s";
    const double t = runs.Number(r, time_column);
    row.example_t_s = std::isfinite(t) ? t : 0.0;
  }
  // Kinds in the order of the header comment; collision kinds and unknown kinds alphabetically.
  static const std::vector<std::string> kOrder = {
      "collision_at_fault", "collision_not_at_fault", "off_road",      "not_merged",
      "merged_past_lane_end", "planner_error",        "planner_crash", "timeout"};
  auto rank = [](const std::string& kind) {
    const std::string base = kind.substr(0, kind.find(':'));
    const auto it = std::find(kOrder.begin(), kOrder.end(), base);
    return std::make_pair(static_cast<std::size_t>(it - kOrder.begin()), kind);
  };
  std::vector<FailureRow> out;
  for (const std::string& variant : variants) {
    std::vector<FailureRow> rows;
    for (auto& [key, row] : by_kind) {
      if (key.first != variant) continue;
      row.runs = runs_of[variant];
      row.share = static_cast<double>(row.count) / row.runs;
      rows.push_back(row);
    }
    std::sort(rows.begin(), rows.end(), [&](const FailureRow& a, const FailureRow& b) {
      return rank(a.kind) < rank(b.kind);
    });
    out.insert(out.end(), rows.begin(), rows.end());
  }
  return out;
}

std::string ReplayLink(const std::string& scenario, const std::string& variant, int run,
                       double t_s) {
  auto encode = [](const std::string& text) {
    std::string out;
    for (const char c : text) {
      const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                        (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.' || c == '~' ||
                        c == '=' || c == '+';
      out += keep ? std::string(1, c) : fmt::format("%{:02X}", static_cast<unsigned char>(c));
    }
    return out;
  };
  return fmt::format("report.html#replay={},{},,{},{:.2f}", encode(scenario), encode(variant), run,
                     t_s);
}

}  // namespace merge
