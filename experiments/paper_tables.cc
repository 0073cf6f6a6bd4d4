#include "experiments/paper_tables.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <optional>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "experiments/runs_table.h"

namespace merge {
namespace {

enum class Better { kHigher, kLower };

struct PaperColumn {
  const char* name;     // as in configs and on the command line
  const char* metric;   // runs.csv column
  const char* wide;     // header of paper_table.tex
  const char* compact;  // header of paper_table_compact.tex
  Better better;
  int digits;  // numbers; rates are whole percent
};

const std::vector<PaperColumn>& Columns() {
  static const std::vector<PaperColumn> kColumns = {
      {"success", "success", "Success\\\\{}[\\%]", "Succ.\\,[\\%]", Better::kHigher, 0},
      {"collision", "collision", "Collision\\\\{}[\\%]", "Coll.\\,[\\%]", Better::kLower, 0},
      {"at_fault", "at_fault_collision", "At fault\\\\{}[\\%]", "Fault\\,[\\%]", Better::kLower, 0},
      {"off_road", "off_road", "Off road\\\\{}[\\%]", "Off\\,[\\%]", Better::kLower, 0},
      {"not_merged", "not_merged", "Not merged\\\\{}[\\%]", "No\\,m.\\,[\\%]", Better::kLower, 0},
      {"comfort", "comfortable", "Comfortable\\\\{}[\\%]", "Comf.\\,[\\%]", Better::kHigher, 0},
      {"merge_time", "merge_time_s", "Merge time\\\\{}[s]", "$t_\\mathrm{m}$\\,[s]", Better::kLower,
       2},
      {"min_ttc", "min_ttc_s", "Min TTC\\\\{}[s]", "TTC\\,[s]", Better::kHigher, 2},
      {"min_gap", "min_gap_m", "Min gap\\\\{}[m]", "Gap\\,[m]", Better::kHigher, 1},
      {"jerk", "max_abs_jerk_mps3", "Max jerk\\\\{}[m/s$^3$]", "Jerk", Better::kLower, 1},
      {"speed_error", "speed_rms_error_mps", "Speed error\\\\{}[m/s]", "$v$ err.", Better::kLower,
       2},
      {"plan_mean", "plan_ms_mean", "Plan mean\\\\{}[ms]", "Plan\\,[ms]", Better::kLower, 1},
      {"plan_p95", "plan_ms_p95", "Plan p95\\\\{}[ms]", "p95\\,[ms]", Better::kLower, 1},
      {"plan_max", "plan_ms_max", "Plan max\\\\{}[ms]", "Max\\,[ms]", Better::kLower, 1},
  };
  return kColumns;
}

const PaperColumn& ColumnNamed(const std::string& name) {
  for (const PaperColumn& c : Columns()) {
    if (name == c.name) return c;
  }
  throw std::invalid_argument(fmt::format("unknown paper table column '{}' (known: {})", name,
                                          PaperColumnList()));
}

std::vector<const PaperColumn*> Chosen(const PaperTableOptions& options) {
  std::vector<const PaperColumn*> out;
  for (const std::string& name : options.columns) out.push_back(&ColumnNamed(name));
  return out;
}

using Cell = std::optional<MetricSummary>;

Cell Find(const SummaryRow& row, const PaperColumn& column) {
  const auto it = row.metrics.find(column.metric);
  if (it != row.metrics.end()) return it->second;
  if (std::string_view(column.metric) == "not_merged") {
    // An outcome, not a runs.csv column: the share of runs whose outcome is not_merged.
    const auto count = row.outcomes.find("not_merged");
    const int k = count == row.outcomes.end() ? 0 : count->second;
    MetricSummary from_outcomes;
    from_outcomes.is_rate = true;
    from_outcomes.n = row.runs;
    if (row.runs > 0) {
      from_outcomes.mean = static_cast<double>(k) / row.runs;
      from_outcomes.ci = WilsonInterval(k, row.runs);
    }
    return from_outcomes;
  }
  return std::nullopt;
}

// The displayed value (rates in %), NaN when undefined.
double Shown(const Cell& m) {
  if (!m || m->n == 0) return std::nan("");
  return m->is_rate ? 100.0 * m->mean : m->mean;
}

std::string Text(double value, const Cell& m, const PaperColumn& column) {
  if (std::isnan(value)) return "--";
  if (std::isinf(value)) return value > 0 ? "$\\infty$" : "$-\\infty$";
  return fmt::format("{:.{}f}", value, m.has_value() && m->is_rate ? 0 : column.digits);
}

std::string IntervalText(const Cell& m, const PaperColumn& column) {
  if (!m || m->n == 0 || std::isnan(m->ci.low) || std::isnan(m->ci.high)) return "";
  const double scale = m->is_rate ? 100.0 : 1.0;
  const int digits = m->is_rate ? 0 : column.digits;
  return fmt::format("{{\\scriptsize[{:.{}f}, {:.{}f}]}}", m->ci.low * scale, digits,
                     m->ci.high * scale, digits);
}

// Rows of each scenario, in order: [begin, end) into `rows`.
std::vector<std::pair<std::size_t, std::size_t>> ScenarioBlocks(
    const std::vector<SummaryRow>& rows) {
  std::vector<std::pair<std::size_t, std::size_t>> blocks;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i == 0 || rows[i].group != rows[i - 1].group) blocks.emplace_back(i, i);
    blocks.back().second = i + 1;
  }
  return blocks;
}

// Whether row i holds the best shown value of its scenario in column c (ties included; none when
// fewer than two rows have a value or all of them tie).
bool IsBest(const std::vector<SummaryRow>& rows, std::size_t begin, std::size_t end, std::size_t i,
            const PaperColumn& column) {
  std::vector<std::string> texts;
  double best = std::nan("");
  int defined = 0;
  for (std::size_t k = begin; k < end; ++k) {
    const Cell& m = Find(rows[k], column);
    const double v = Shown(m);
    if (std::isnan(v)) continue;
    ++defined;
    if (std::isnan(best) || (column.better == Better::kHigher ? v > best : v < best)) best = v;
  }
  if (defined < 2 || std::isnan(best)) return false;
  const Cell& mine = Find(rows[i], column);
  const std::string best_text = Text(best, mine, column);
  bool all_tie = true;
  for (std::size_t k = begin; k < end; ++k) {
    const double v = Shown(Find(rows[k], column));
    if (!std::isnan(v) && Text(v, Find(rows[k], column), column) != best_text) all_tie = false;
  }
  if (all_tie) return false;
  const double v = Shown(mine);
  return !std::isnan(v) && Text(v, mine, column) == best_text;
}

std::string Header(const std::string& what, const PaperTableOptions& options) {
  std::string columns;
  for (const std::string& c : options.columns) columns += (columns.empty() ? "" : ", ") + c;
  return fmt::format(
      "% Generated by merge-bench (make_tables) from runs.csv: {}.\n"
      "% Needs \\usepackage{{booktabs}} (no other package). Columns: {}; {}.\n",
      what, columns,
      options.ci ? "second row per planner: 95 % interval (Wilson / bootstrap)" : "means only");
}

// One planner's value row (and interval row) of a block.
void PlannerRows(std::ostringstream& tex, const std::vector<SummaryRow>& rows, std::size_t begin,
                 std::size_t end, std::size_t i, const std::vector<const PaperColumn*>& columns,
                 const PaperTableOptions& options, const std::string& first_cell,
                 const std::string& pad) {
  const SummaryRow& r = rows[i];
  tex << first_cell << " & " << LatexEscape(LabelOf(r.variant, options.labels));
  for (const PaperColumn* c : columns) {
    const Cell& m = Find(r, *c);
    const std::string text = Text(Shown(m), m, *c);
    tex << " & " << (IsBest(rows, begin, end, i, *c) ? "\\textbf{" + text + "}" : text);
  }
  tex << " \\\\\n";
  if (!options.ci) return;
  tex << pad << " &";
  for (const PaperColumn* c : columns) tex << " & " << IntervalText(Find(r, *c), *c);
  tex << " \\\\[2pt]\n";
}

}  // namespace

const std::vector<std::string>& PaperColumnNames() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (const PaperColumn& c : Columns()) names.push_back(c.name);
    return names;
  }();
  return kNames;
}

std::string PaperColumnList() {
  std::string list;
  for (const std::string& n : PaperColumnNames()) list += (list.empty() ? "" : ", ") + n;
  return list;
}

bool IsPaperColumn(const std::string& name) {
  const auto& names = PaperColumnNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::string LabelOf(const std::string& id, const std::map<std::string, std::string>& labels) {
  const auto exact = labels.find(id);
  if (exact != labels.end()) return exact->second;
  // A sweep variant "planner[k=v]": the planner's label with the assignments.
  const std::size_t bracket = id.find('[');
  if (bracket != std::string::npos) {
    const auto base = labels.find(id.substr(0, bracket));
    if (base != labels.end()) return base->second + " " + id.substr(bracket);
  }
  return id;
}

std::string PaperTableTex(const std::vector<SummaryRow>& rows, const PaperTableOptions& options) {
  const std::vector<const PaperColumn*> columns = Chosen(options);
  std::ostringstream tex;
  tex << Header("for a two-column table* (text width)", options);
  tex << "{\\footnotesize\\setlength{\\tabcolsep}{3.5pt}%\n";
  tex << "\\begin{tabular}{@{}ll" << std::string(columns.size(), 'r') << "@{}}\n\\toprule\n";
  // Two-line headers (\shortstack is LaTeX's own): the columns stay as narrow as their numbers.
  tex << "Scenario & Planner";
  for (const PaperColumn* c : columns) tex << " & \\shortstack[r]{" << c->wide << "}";
  tex << " \\\\\n\\midrule\n";
  const auto blocks = ScenarioBlocks(rows);
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const auto [begin, end] = blocks[b];
    if (b > 0) tex << "\\midrule\n";
    for (std::size_t i = begin; i < end; ++i) {
      PlannerRows(tex, rows, begin, end, i, columns, options,
                  i == begin ? LatexEscape(LabelOf(rows[i].group, options.labels)) : "", "");
    }
  }
  tex << "\\bottomrule\n\\end{tabular}}\n";
  return tex.str();
}

std::string CompactPaperTableTex(const std::vector<SummaryRow>& rows,
                                 const PaperTableOptions& options) {
  const std::vector<const PaperColumn*> columns = Chosen(options);
  std::ostringstream tex;
  tex << Header("for one column (column width)", options);
  tex << "{\\scriptsize\\setlength{\\tabcolsep}{2.5pt}%\n";
  // The first column is empty: it indents the planners below their scenario's heading.
  tex << "\\begin{tabular}{@{}l@{}l" << std::string(columns.size(), 'r') << "@{}}\n\\toprule\n";
  tex << "\\multicolumn{2}{@{}l}{Planner}";
  for (const PaperColumn* c : columns) tex << " & " << c->compact;
  tex << " \\\\\n";
  const auto blocks = ScenarioBlocks(rows);
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const auto [begin, end] = blocks[b];
    tex << "\\midrule\n\\multicolumn{" << 2 + columns.size() << "}{@{}l}{\\emph{"
        << LatexEscape(LabelOf(rows[begin].group, options.labels)) << "}} \\\\\n";
    for (std::size_t i = begin; i < end; ++i) {
      PlannerRows(tex, rows, begin, end, i, columns, options, "\\hspace{0.6em}", "");
    }
  }
  tex << "\\bottomrule\n\\end{tabular}}\n";
  return tex.str();
}

std::string LabelsCsv(const std::vector<SummaryRow>& rows, const PaperTableOptions& options) {
  std::string out = "kind,id,label\n";
  std::vector<std::string> seen;
  auto add = [&](const char* kind, const std::string& id) {
    const std::string key = std::string(kind) + "/" + id;
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) return;
    seen.push_back(key);
    std::string label = LabelOf(id, options.labels);
    std::replace(label.begin(), label.end(), ',', ';');  // a plain CSV, no quoting
    out += fmt::format("{},{},{}\n", kind, id, label);
  };
  for (const SummaryRow& r : rows) add("scenario", r.group);
  for (const SummaryRow& r : rows) add("variant", r.variant);
  return out;
}

void WritePaperTables(const std::vector<SummaryRow>& rows, const std::filesystem::path& out_dir,
                      const PaperTableOptions& options) {
  Chosen(options);  // an unknown column fails before anything is written
  WriteFileAtomically(out_dir / "paper_table.tex", PaperTableTex(rows, options));
  WriteFileAtomically(out_dir / "paper_table_compact.tex", CompactPaperTableTex(rows, options));
  WriteFileAtomically(out_dir / "labels.csv", LabelsCsv(rows, options));
}

PaperTableOptions PaperTableOptionsFromManifest(const std::filesystem::path& manifest) {
  PaperTableOptions options;
  if (!std::filesystem::exists(manifest)) return options;
  try {
    const YAML::Node config = YAML::LoadFile(manifest.string())["config"];
    if (!config) return options;
    if (const YAML::Node tables = config["tables"]) {
      if (tables["columns"]) options.columns = tables["columns"].as<std::vector<std::string>>();
      if (tables["ci"]) options.ci = tables["ci"].as<bool>();
      if (tables["labels"]) {
        for (const auto& item : tables["labels"]) {
          options.labels[item.first.as<std::string>()] = item.second.as<std::string>();
        }
      }
    }
  } catch (const YAML::Exception& error) {
    throw std::runtime_error(manifest.string() + ": " + error.what());
  }
  return options;
}

}  // namespace merge
