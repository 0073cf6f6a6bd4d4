// Writing the result tables (tables.h): summary, compare and failure files in Markdown, CSV and
// LaTeX, and the tables of a results folder.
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

using namespace tables_internal;  // NOLINT(build/namespaces): the helpers these writers share

namespace {

// ---- Formatting ---------------------------------------------------------------------------------

std::string Fixed(double value, int digits) {
  if (std::isnan(value)) return "–";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return fmt::format("{:.{}f}", value, digits);
}

std::string CsvNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return fmt::format("{:.6g}", value);
}

std::string MarkdownEscape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '|' || c == '*') out += '\\';
    out += c;
  }
  return out;
}

// Per group (scenario, tier, regime) and display column: whether row i holds a best value (ties
// included; nothing is best when all defined values tie or fewer than two rows have one).
std::vector<std::vector<bool>> BestCells(const std::vector<SummaryRow>& rows,
                                         const std::vector<DisplayColumn>& columns) {
  std::vector<std::vector<bool>> best(rows.size(), std::vector<bool>(columns.size(), false));
  for (std::size_t c = 0; c < columns.size(); ++c) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (i > 0 && rows[i].group == rows[i - 1].group) continue;
      std::vector<std::size_t> block;
      for (std::size_t j = i; j < rows.size() && rows[j].group == rows[i].group; ++j)
        block.push_back(j);
      std::vector<double> values;
      for (const std::size_t j : block) {
        const auto it = rows[j].metrics.find(columns[c].metric);
        values.push_back(it == rows[j].metrics.end() || it->second.n == 0 ? NAN : it->second.mean);
      }
      double best_value = NAN;
      int defined = 0;
      for (const double v : values) {
        if (std::isnan(v)) continue;
        ++defined;
        if (std::isnan(best_value) ||
            (columns[c].better == Better::kHigher ? v > best_value : v < best_value)) {
          best_value = v;
        }
      }
      if (defined < 2) continue;
      // Compare at the printed precision, so equal-looking cells are treated as ties.
      const double scale = columns[c].digits == 0 && IsRate(columns[c].metric) ? 100.0 : 1.0;
      const std::string best_text = Fixed(best_value * scale, columns[c].digits);
      int winners = 0;
      for (std::size_t k = 0; k < block.size(); ++k) {
        if (!std::isnan(values[k]) && Fixed(values[k] * scale, columns[c].digits) == best_text) {
          best[block[k]][c] = true;
          ++winners;
        }
      }
      if (winners == defined) {
        for (const std::size_t j : block) best[j][c] = false;
      }
    }
  }
  return best;
}

std::string MarkdownCell(const MetricSummary& m, int digits, bool bold) {
  if (m.n == 0) return "–";
  std::string value, interval;
  if (m.is_rate) {
    value = fmt::format("{:.0f}%", 100 * m.mean);
    interval = fmt::format("[{:.0f}, {:.0f}]", 100 * m.ci.low, 100 * m.ci.high);
  } else {
    value = std::isnan(m.sd) ? Fixed(m.mean, digits)
                             : Fixed(m.mean, digits) + " ± " + Fixed(m.sd, digits);
    interval = "[" + Fixed(m.ci.low, digits) + ", " + Fixed(m.ci.high, digits) + "]";
  }
  return (bold ? "**" + value + "**" : value) + " " + interval;
}

std::string TexCell(const MetricSummary& m, int digits, bool bold) {
  if (m.n == 0) return "--";
  std::string value, interval;
  if (m.is_rate) {
    value = fmt::format("{:.0f}\\,\\%", 100 * m.mean);
    interval = fmt::format("[{:.0f}, {:.0f}]", 100 * m.ci.low, 100 * m.ci.high);
  } else {
    value = std::isnan(m.sd) ? Fixed(m.mean, digits)
                             : Fixed(m.mean, digits) + " $\\pm$ " + Fixed(m.sd, digits);
    interval = "[" + Fixed(m.ci.low, digits) + ", " + Fixed(m.ci.high, digits) + "]";
  }
  return (bold ? "\\textbf{" + value + "}" : value) + " {\\scriptsize " + interval + "}";
}

const MetricSummary& MetricOf(const SummaryRow& row, const std::string& metric) {
  static const MetricSummary kNone;
  const auto it = row.metrics.find(metric);
  return it == row.metrics.end() ? kNone : it->second;
}

std::string PeriodText(double period) { return std::isnan(period) ? "–" : Fixed(period, 2); }

std::string PValueText(double p) {
  if (std::isnan(p)) return "–";
  if (p < 0.001) return "<0.001";
  return fmt::format("{:.3f}", p);
}

std::string SignedFixed(double value, int digits) {
  if (std::isnan(value)) return "–";
  return (value > 0 ? "+" : "") + Fixed(value, digits);
}

int CompareDigits(const std::string& metric) {
  return RateColumns().count(metric) ? 2 : (metric == "plan_ms_mean" ? 3 : 2);
}

std::string MetricLabel(const std::string& metric) {
  if (metric == "success") return "success rate";
  if (metric == "collision") return "collision rate";
  if (metric == "min_ttc_s") return "min_ttc_s (censored)";
  return metric;
}

// The Markdown table of `rows` in `layout`.
std::string GroupMarkdown(const std::vector<SummaryRow>& rows, const SummaryLayout& layout) {
  const auto& columns = *layout.columns;
  const std::vector<std::vector<bool>> best = BestCells(rows, columns);
  std::ostringstream out;
  out << "| " << layout.md_group << " | planner | period [s] |"
      << (layout.pooled ? " scenarios |" : "") << " runs |";
  for (const DisplayColumn& c : columns) out << ' ' << c.md_label << " |";
  out << "\n|---|---|---|---|" << (layout.pooled ? "---|" : "");
  for (std::size_t c = 0; c < columns.size(); ++c) out << "---|";
  out << '\n';
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const SummaryRow& r = rows[i];
    out << "| " << MarkdownEscape(layout.pooled ? GroupText(r.group) : r.group) << " | "
        << MarkdownEscape(r.variant) << " | " << PeriodText(r.control_period_s) << " |";
    if (layout.pooled) out << ' ' << r.scenarios << " |";
    out << ' ' << r.runs << " |";
    for (std::size_t c = 0; c < columns.size(); ++c) {
      out << ' ' << MarkdownCell(MetricOf(r, columns[c].metric), columns[c].digits, best[i][c])
          << " |";
    }
    out << '\n';
  }
  return out.str();
}

void WriteSummaryFiles(const std::vector<SummaryRow>& rows, const TablesOptions& options,
                       const std::filesystem::path& out_dir, const SummaryLayout& layout) {
  // .csv: every metric (pooled tables also the outcome rates).
  std::vector<std::string> metric_columns;
  std::set<std::string> outcome_set;
  for (const SummaryRow& row : rows) {
    for (const auto& [name, count] : row.outcomes) outcome_set.insert(name);
  }
  std::vector<std::string> outcomes;
  for (const std::string& o : KnownOutcomes()) {
    if (outcome_set.count(o)) outcomes.push_back(o);
  }
  for (const std::string& o : outcome_set) {
    if (std::find(outcomes.begin(), outcomes.end(), o) == outcomes.end()) outcomes.push_back(o);
  }
  if (layout.pooled) {
    for (const auto& [name, counted] : OutcomeRates()) metric_columns.push_back(name);
  }
  for (const std::string& name : MetricsColumnNames()) {
    for (const SummaryRow& row : rows) {
      if (row.metrics.count(name)) {
        metric_columns.push_back(name);
        break;
      }
    }
  }
  std::vector<std::string> header = {
      layout.group_column.empty() ? layout.md_group : layout.group_column, "variant", "planner",
      "type", "control_period_s"};
  if (layout.pooled) header.push_back("scenarios");
  header.push_back("runs");
  for (const std::string& o : outcomes) header.push_back("outcome_" + o);
  for (const std::string& m : metric_columns) {
    if (IsRate(m)) {
      for (const char* s : {"_rate", "_ci_low", "_ci_high"}) header.push_back(m + s);
    } else {
      for (const char* s : {"_n", "_mean", "_sd", "_ci_low", "_ci_high"}) header.push_back(m + s);
    }
  }
  std::string csv = CsvLine(header);
  for (const SummaryRow& row : rows) {
    std::vector<std::string> fields = {row.group, row.variant, row.planner, row.type,
                                       CsvNumber(row.control_period_s)};
    if (layout.pooled) fields.push_back(std::to_string(row.scenarios));
    fields.push_back(std::to_string(row.runs));
    for (const std::string& o : outcomes) {
      const auto it = row.outcomes.find(o);
      fields.push_back(std::to_string(it == row.outcomes.end() ? 0 : it->second));
    }
    for (const std::string& m : metric_columns) {
      const MetricSummary& s = MetricOf(row, m);
      if (IsRate(m)) {
        fields.push_back(CsvNumber(s.n ? s.mean : NAN));
      } else {
        fields.push_back(std::to_string(s.n));
        fields.push_back(CsvNumber(s.mean));
        fields.push_back(CsvNumber(s.sd));
      }
      fields.push_back(CsvNumber(s.ci.low));
      fields.push_back(CsvNumber(s.ci.high));
    }
    csv += CsvLine(fields);
  }
  WriteFileAtomically(out_dir / (layout.stem + ".csv"), csv);

  {
    std::ostringstream md;
    md << "# " << layout.title << "\n\n";
    if (layout.pooled) {
      if (layout.group_column.empty()) {
        md << "Per planner variant, pooled over all runs of all scenarios: rates";
      } else {
        md << "Per " << layout.md_group << " (the scenarios' `" << layout.group_column
           << "` label; (none): runs of scenarios without one) and planner variant, pooled over "
              "all runs of the "
           << layout.md_group << "'s scenarios: rates";
      }
      md << " with 95 % Wilson intervals, numbers as mean ± sd [95 % bootstrap "
            "CI of the mean] over the runs where they are defined (merge time: runs that merged; "
            "min TTC censored at "
         << Fixed(options.ttc_cap_s, 1)
         << " s, the TTC horizon). Not merged: outcome not_merged; timeout: outcome planner_hang "
            "(run_experiment --isolate killed the run at its wall-clock limit, --run-timeout); "
            "comfortable: every comfort quantity within nuPlan's bounds. Excused: the first "
            "collision was the non-reacting log's doing (nuPlan's rule: a replayed vehicle ran "
            "into the ego from behind, or touched it while it stood below 0.05 m/s), reported "
            "but not the ego's failure; ego failure: the run failed otherwise (not a success, "
            "not excused). Best per "
         << layout.md_group << " and column in bold (not marked when all rows tie).\n\n";
    } else {
      md << "Per scenario and planner variant over its runs: rates with 95 % Wilson intervals, "
            "numbers as mean ± sd [95 % bootstrap CI of the mean] over the runs where they are "
            "defined (merge time: runs that merged; min TTC censored at "
         << Fixed(options.ttc_cap_s, 1)
         << " s, the TTC horizon; plan p95: each run's 95th percentile of its planning times). "
            "Best per scenario and column in bold (not marked when all rows tie).\n\n";
    }
    md << GroupMarkdown(rows, layout);
    WriteFileAtomically(out_dir / (layout.stem + ".md"), md.str());
  }

  {
    const auto& columns = *layout.columns;
    const std::vector<std::vector<bool>> best = BestCells(rows, columns);
    std::ostringstream tex;
    tex << "% Generated by merge-bench (make_tables) from runs.csv; needs "
           "\\usepackage{booktabs}.\n";
    if (layout.pooled) {
      tex << "% Per " << layout.md_group << " and planner, pooled over the runs of the "
          << layout.md_group << "'s scenarios.\n";
    }
    tex << "% Rates: 95 % Wilson intervals; numbers: mean $\\pm$ sd and a 95 % bootstrap CI of "
           "the\n"
        << "% mean; min TTC censored at " << Fixed(options.ttc_cap_s, 1) << " s; best per "
        << layout.md_group << " and column in bold.\n";
    tex << "\\begin{tabular}{ll" << std::string((layout.pooled ? 3 : 2) + columns.size(), 'r')
        << "}\n\\toprule\n";
    tex << layout.tex_group << " & Planner & Period [s] & " << (layout.pooled ? "Scenarios & " : "")
        << "Runs";
    for (const DisplayColumn& c : columns) tex << " & " << c.tex_label;
    tex << " \\\\\n\\midrule\n";
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const SummaryRow& r = rows[i];
      const bool first = i == 0 || rows[i - 1].group != r.group;
      if (first && i > 0) tex << "\\midrule\n";
      tex << (first ? LatexEscape(layout.pooled ? GroupText(r.group) : r.group) : std::string())
          << " & " << LatexEscape(r.variant) << " & "
          << (std::isnan(r.control_period_s) ? std::string("--") : Fixed(r.control_period_s, 2));
      if (layout.pooled) tex << " & " << r.scenarios;
      tex << " & " << r.runs;
      for (std::size_t c = 0; c < columns.size(); ++c) {
        tex << " & " << TexCell(MetricOf(r, columns[c].metric), columns[c].digits, best[i][c]);
      }
      tex << " \\\\\n";
    }
    tex << "\\bottomrule\n\\end{tabular}\n";
    WriteFileAtomically(out_dir / (layout.stem + ".tex"), tex.str());
  }
}

void WriteCompareFiles(const std::vector<CompareRow>& rows, const std::string& reference,
                       bool reference_found, const TablesOptions& options,
                       const std::filesystem::path& out_dir) {
  std::string csv = CsvLine({"scenario", "variant", "reference", "metric", "n", "reference_mean",
                             "variant_mean", "mean_difference", "ci_low", "ci_high", "p_value"});
  for (const CompareRow& r : rows) {
    csv += CsvLine({r.scenario, r.variant, r.reference, r.metric, std::to_string(r.n),
                    CsvNumber(r.reference_mean), CsvNumber(r.variant_mean),
                    CsvNumber(r.mean_difference), CsvNumber(r.ci.low), CsvNumber(r.ci.high),
                    CsvNumber(r.p_value)});
  }
  WriteFileAtomically(out_dir / "compare.csv", csv);

  std::ostringstream md;
  md << "# Paired comparison with " << MarkdownEscape(reference) << "\n\n";
  if (!reference_found) {
    md << "The reference '" << MarkdownEscape(reference) << "' has no runs in runs.csv.\n";
  } else {
    md << "Every planner variant against the reference, paired by scenario and run index k (run k "
          "of every planner sees the same observation noise): first pooled over all scenarios "
          "(one test over every pair), then per scenario. Δ = planner − reference, mean over "
          "the "
          "n pairs where both values are defined, with a 95 % bootstrap CI of the mean difference "
          "and the two-sided Wilcoxon signed-rank p-value (exact up to 50 non-zero differences). "
          "Rates are compared as 0/1 per run; min TTC is censored at "
       << Fixed(options.ttc_cap_s, 1) << " s. p < 0.05 in bold.\n\n";
    md << "| scenario | planner | metric | n | reference | planner | Δ [95% CI] | p |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    for (const CompareRow& r : rows) {
      const int digits = CompareDigits(r.metric);
      const std::string p = PValueText(r.p_value);
      md << fmt::format("| {} | {} | {} | {} | {} | {} | {} [{}, {}] | {} |\n",
                        MarkdownEscape(r.scenario), MarkdownEscape(r.variant),
                        MarkdownEscape(MetricLabel(r.metric)), r.n, Fixed(r.reference_mean, digits),
                        Fixed(r.variant_mean, digits), SignedFixed(r.mean_difference, digits),
                        SignedFixed(r.ci.low, digits), SignedFixed(r.ci.high, digits),
                        r.p_value < 0.05 ? "**" + p + "**" : p);
    }
  }
  WriteFileAtomically(out_dir / "compare.md", md.str());

  std::ostringstream tex;
  tex << "% Generated by merge-bench (make_tables) from runs.csv; needs \\usepackage{booktabs}.\n"
      << "% Paired differences (planner - reference " << reference
      << ") by run index: mean, 95 % bootstrap CI,\n% two-sided Wilcoxon signed-rank p.\n";
  tex << "\\begin{tabular}{lllrrrrr}\n\\toprule\n"
      << "Scenario & Planner & Metric & $n$ & " << LatexEscape(reference)
      << " & Planner & $\\Delta$ [95\\,\\% CI] & $p$ \\\\\n\\midrule\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const CompareRow& r = rows[i];
    const bool first = i == 0 || rows[i - 1].scenario != r.scenario;
    if (first && i > 0) tex << "\\midrule\n";
    const int digits = CompareDigits(r.metric);
    std::string p = PValueText(r.p_value);
    if (p == "<0.001") p = "$<$0.001";
    tex << (first ? LatexEscape(r.scenario) : std::string()) << " & " << LatexEscape(r.variant)
        << " & " << LatexEscape(MetricLabel(r.metric)) << " & " << r.n << " & "
        << Fixed(r.reference_mean, digits) << " & " << Fixed(r.variant_mean, digits) << " & "
        << SignedFixed(r.mean_difference, digits) << " {\\scriptsize ["
        << SignedFixed(r.ci.low, digits) << ", " << SignedFixed(r.ci.high, digits) << "]} & "
        << (r.p_value < 0.05 ? "\\textbf{" + p + "}" : p) << " \\\\\n";
  }
  tex << "\\bottomrule\n\\end{tabular}\n";
  WriteFileAtomically(out_dir / "compare.tex", tex.str());
}

// failures.csv / failures.md (FailureTaxonomy).
void WriteFailureFiles(const RunsTable& runs, const std::filesystem::path& out_dir) {
  const std::vector<FailureRow> rows = FailureTaxonomy(runs);
  std::string csv = CsvLine({"variant", "planner", "type", "runs", "failure", "count", "share",
                             "example_scenario", "example_run", "example_run_index", "example_t_s",
                             "example_replay"});
  for (const FailureRow& r : rows) {
    csv += CsvLine({r.variant, r.planner, r.type, std::to_string(r.runs), r.kind,
                    std::to_string(r.count), CsvNumber(r.share), r.example_scenario,
                    std::to_string(r.example_run), std::to_string(r.example_run_index),
                    fmt::format("{:.2f}", r.example_t_s),
                    ReplayLink(r.example_scenario, r.variant, r.example_run, r.example_t_s)});
  }
  WriteFileAtomically(out_dir / "failures.csv", csv);

  std::ostringstream md;
  md << "# Failure taxonomy\n\n";
  if (rows.empty()) {
    md << "No failed runs.\n";
    WriteFileAtomically(out_dir / "failures.md", md.str());
    return;
  }
  md << "Every run that did not succeed, per planner variant and kind; share: of the variant's "
        "runs over all scenarios. Kinds: collision_at_fault / collision_not_at_fault (outcome "
        "collision, by at_fault_collision) with the first collision's kind (ego_front, "
        "lateral_ego_lane_change, rear_end_by_other, lateral_by_other); off_road; not_merged (the "
        "scenario's time ran out before the ego reached the target lane); merged_past_lane_end "
        "(merged after the end of the start lane); planner_error (the planner threw, returned a "
        "non-finite control or an error); planner_crash and timeout (run_experiment --isolate: the "
        "run's process crashed, or was killed at its wall-clock limit, outcome planner_hang). "
        "Example: the first such run in runs.csv, opened in make_report's report.html at the "
        "collision (collisions), the merge (merged_past_lane_end) or the end of the run (crashed "
        "and killed runs have no trace).\n\n";
  md << "| planner | runs | failure | count | share | example | replay |\n"
     << "|---|---|---|---|---|---|---|\n";
  std::set<std::string> with_failures;
  for (const FailureRow& r : rows) {
    with_failures.insert(r.variant);
    md << fmt::format("| {} | {} | {} | {} | {:.1f}% | {} run {} | [t = {:.2f} s]({}) |\n",
                      MarkdownEscape(r.variant), r.runs, r.kind, r.count, 100.0 * r.share,
                      MarkdownEscape(r.example_scenario), r.example_run, r.example_t_s,
                      ReplayLink(r.example_scenario, r.variant, r.example_run, r.example_t_s));
  }
  std::map<std::string, int> runs_of;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) ++runs_of[VariantOf(runs, r)];
  for (const std::string& variant : Variants(runs)) {
    if (with_failures.count(variant)) continue;
    md << "| " << MarkdownEscape(variant) << " | " << runs_of[variant]
       << " | no failed runs | 0 | 0.0% | | |\n";
  }
  WriteFileAtomically(out_dir / "failures.md", md.str());
}

}  // namespace

std::string SummaryMarkdown(const std::vector<SummaryRow>& rows) {
  return GroupMarkdown(rows, ScenarioLayout());
}

void WriteTables(const RunsTable& runs, const std::filesystem::path& out_dir,
                 const TablesOptions& options, const PaperTableOptions* paper) {
  const std::vector<SummaryRow> rows = Summarize(runs, options);
  WritePaperTables(rows, out_dir, paper != nullptr ? *paper : PaperTableOptions());
  WriteSummaryFiles(rows, options, out_dir, ScenarioLayout());
  // The leaderboard: every variant pooled over all scenarios.
  std::vector<SummaryRow> overall = Summarize(runs, options, std::string());
  for (SummaryRow& row : overall) row.group = kOverallGroup;
  WriteSummaryFiles(overall, options, out_dir, OverallLayout());
  for (const SummaryLayout& layout : PooledLayouts()) {
    const int column = runs.Column(layout.group_column);
    const bool labelled =
        column >= 0 && std::any_of(runs.rows.begin(), runs.rows.end(),
                                   [&](const auto& row) { return !row[column].empty(); });
    if (labelled) {
      WriteSummaryFiles(Summarize(runs, options, layout.group_column), options, out_dir, layout);
    } else {
      // Tables of an earlier runs.csv would no longer match this one.
      for (const char* extension : {".csv", ".md", ".tex"}) {
        std::error_code ignored;
        std::filesystem::remove(out_dir / (layout.stem + extension), ignored);
      }
    }
  }
  WriteFailureFiles(runs, out_dir);
  const std::string reference = ResolveReference(runs, options);
  bool found = false;
  for (std::size_t r = 0; r < runs.rows.size(); ++r)
    found = found || VariantOf(runs, r) == reference;
  TablesOptions resolved = options;
  resolved.reference = reference;
  WriteCompareFiles(Compare(runs, resolved), reference, found, options, out_dir);
}

std::string MakeTables(const std::filesystem::path& results_dir, const std::string& reference,
                       const std::vector<std::string>& paper_columns,
                       std::optional<bool> paper_ci) {
  const RunsTable runs = ReadRunsCsv(results_dir / "runs.csv");
  PaperTableOptions paper = PaperTableOptionsFromManifest(results_dir / "manifest.yaml");
  if (!paper_columns.empty()) paper.columns = paper_columns;
  if (paper_ci) paper.ci = *paper_ci;
  for (const std::string& column : paper.columns) {
    if (!IsPaperColumn(column)) {
      throw std::runtime_error("unknown paper table column '" + column +
                               "' (known: " + PaperColumnList() + ")");
    }
  }
  TablesOptions options;
  options.reference = reference;
  const std::filesystem::path manifest = results_dir / "manifest.yaml";
  if (options.reference.empty() && std::filesystem::exists(manifest)) {
    try {
      const YAML::Node node = YAML::LoadFile(manifest.string());
      if (node["config"] && node["config"]["reference"]) {
        options.reference = node["config"]["reference"].as<std::string>();
      }
    } catch (const YAML::Exception& error) {
      throw std::runtime_error(manifest.string() + ": " + error.what());
    }
  }
  options.reference = ResolveReference(runs, options);
  WriteTables(runs, results_dir, options, &paper);
  return options.reference;
}

std::string LatexEscape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '_':
      case '%':
      case '&':
      case '#':
      case '$':
      case '{':
      case '}':
        out += '\\';
        out += c;
        break;
      case '~':
        out += "\\textasciitilde{}";
        break;
      case '^':
        out += "\\textasciicircum{}";
        break;
      case '\\':
        out += "\\textbackslash{}";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace merge
