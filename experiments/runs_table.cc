#include "experiments/runs_table.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "metrics/run_metrics.h"

namespace merge {
namespace {

std::string ReadWholeFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Parses CSV `text` into records. A record ends at an unquoted LF (a CR before it is dropped).
// If the text does not end with a newline, the last record is returned in *partial instead.
// Throws on an unterminated quote before the end or a stray quote.
std::vector<std::vector<std::string>> ParseCsv(const std::string& text, const std::string& name,
                                               std::vector<int>* lines, bool* partial_last) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool in_quotes = false, field_quoted = false, record_started = false;
  int line = 1, record_line = 1;
  *partial_last = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          in_quotes = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"') {
      if (!field.empty() || field_quoted) {
        throw std::runtime_error(fmt::format("{}:{}: stray quote inside a field", name, line));
      }
      in_quotes = true;
      field_quoted = true;
      record_started = true;
    } else if (c == ',') {
      record.push_back(std::move(field));
      field.clear();
      field_quoted = false;
      record_started = true;
    } else if (c == '\n') {
      if (record_started || !field.empty()) {
        record.push_back(std::move(field));
        records.push_back(std::move(record));
        lines->push_back(record_line);
      }
      record.clear();
      field.clear();
      field_quoted = false;
      record_started = false;
      ++line;
      record_line = line;
    } else if (c != '\r') {
      field += c;
      record_started = true;
    }
  }
  if (in_quotes || record_started || !field.empty()) {
    *partial_last = true;  // the text stopped inside a record
  }
  return records;
}

RunsTable ParseRuns(const std::filesystem::path& file, bool tolerant, bool* dropped) {
  const std::string text = ReadWholeFile(file);
  std::vector<int> lines;
  bool partial = false;
  std::vector<std::vector<std::string>> records = ParseCsv(text, file.string(), &lines, &partial);
  if (partial && !tolerant) {
    throw std::runtime_error(file.string() + ": the last record has no newline (cut short?)");
  }
  if (dropped != nullptr) *dropped = partial;
  RunsTable table;
  for (std::size_t r = 0; r < records.size(); ++r) {
    if (table.header.empty()) {
      table.header = std::move(records[r]);
      continue;
    }
    if (records[r].size() != table.header.size()) {
      throw std::runtime_error(fmt::format("{}:{}: expected {} fields, got {}", file.string(),
                                           lines[r], table.header.size(), records[r].size()));
    }
    table.rows.push_back(std::move(records[r]));
  }
  return table;
}

}  // namespace

int RunsTable::Column(const std::string& column) const {
  const auto it = std::find(header.begin(), header.end(), column);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

double RunsTable::Number(std::size_t row, const std::string& column) const {
  const int index = Column(column);
  if (index < 0) return NAN;
  const std::optional<double> value = ParseMetricNumber(rows.at(row).at(index));
  return value ? *value : NAN;
}

const std::string& RunsTable::Text(std::size_t row, const std::string& column) const {
  static const std::string kEmpty;
  const int index = Column(column);
  return index < 0 ? kEmpty : rows.at(row).at(index);
}

void RunsTable::SortByRunIndex() {
  const int column = Column("run_index");
  if (column < 0) throw std::runtime_error("runs.csv has no run_index column");
  std::vector<std::pair<long long, std::size_t>> order;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    long long index = 0;
    try {
      index = std::stoll(rows[r][column]);
    } catch (const std::exception&) {
      throw std::runtime_error(
          fmt::format("runs.csv row {}: run_index '{}' is not an integer", r + 2, rows[r][column]));
    }
    order.emplace_back(index, r);
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::vector<std::string>> sorted;
  sorted.reserve(rows.size());
  for (const auto& [index, r] : order) sorted.push_back(std::move(rows[r]));
  rows = std::move(sorted);
}

const std::vector<std::string>& RunKeyColumnNames() {
  static const std::vector<std::string> kNames = {
      "planner",          "variant",          "type",
      "scenario",         "location",         "regime",
      "tier",             "run",              "run_index",
      "observation_seed", "planner_seed",     "traffic_seed",
      "control_period_s", "config_hash"};
  return kNames;
}

std::vector<std::string> RunsCsvHeader() {
  std::vector<std::string> header = RunKeyColumnNames();
  for (const std::string& name : MetricsColumnNames()) header.push_back(name);
  return header;
}

std::string CsvField(std::string_view field) {
  if (field.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(field);
  std::string out = "\"";
  for (const char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string CsvLine(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) line += ',';
    line += CsvField(fields[i]);
  }
  line += '\n';
  return line;
}

RunsTable ReadRunsCsv(const std::filesystem::path& file) { return ParseRuns(file, false, nullptr); }

RunsTable ReadRunsCsvTolerant(const std::filesystem::path& file, bool* dropped) {
  return ParseRuns(file, true, dropped);
}

void WriteRunsCsv(const RunsTable& table, const std::filesystem::path& file) {
  std::string text = CsvLine(table.header);
  for (const auto& row : table.rows) text += CsvLine(row);
  WriteFileAtomically(file, text);
}

}  // namespace merge
