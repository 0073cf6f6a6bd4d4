#pragma once
// runs.csv: one row per run (planner variant x scenario x run), RFC 4180 CSV (a field holding a
// comma, quote or newline is quoted; variant names of grid sweeps hold commas). The key columns
// come first (RunKeyColumnNames), then the metrics of metrics/run_metrics.h in their order.
// After `scenario` come the scenario's labels location, regime and tier (ScenarioSpec::labels of
// scenarios/scenario.h; empty when the scenario has no such label); readers look columns up by
// name, so a runs.csv written before they existed still reads (they are then absent).
// run_index is the run's position in the full experiment's enumeration (scenario-major, then
// variant, then run); the canonical file is sorted by it, so a resumed, sharded or parallel
// experiment gives the same file as a sequential one apart from timing columns.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "utilities/file_io.h"  // WriteFileAtomically, used with these tables

namespace merge {

/// runs.csv as read back: the header and the rows as strings, looked up by column name.
struct RunsTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  /// Index of `column`, or -1.
  int Column(const std::string& column) const;
  /// The value of `column` in `row` as a number (NaN if empty, absent, "nan" or not a number;
  /// "inf", "-inf" as such).
  double Number(std::size_t row, const std::string& column) const;
  /// The text of `column` in `row` ("" if the column is absent).
  const std::string& Text(std::size_t row, const std::string& column) const;
  /// Sorts the rows by the integer column run_index (stable).
  void SortByRunIndex();
};

/// The columns in front of the metrics, in order.
const std::vector<std::string>& RunKeyColumnNames();
/// The full runs.csv header: RunKeyColumnNames() then MetricsColumnNames().
std::vector<std::string> RunsCsvHeader();

/// Quotes `field` for CSV if it holds a comma, a quote, CR or LF.
std::string CsvField(std::string_view field);
/// The CSV record of `fields`, ending with '\n'.
std::string CsvLine(const std::vector<std::string>& fields);

/// Reads a runs.csv strictly. Throws std::runtime_error naming the file and line on a malformed
/// record (a different number of fields than the header, an unterminated quote).
RunsTable ReadRunsCsv(const std::filesystem::path& file);

/// Reads what an interrupted writer left: every complete record; a last record without its
/// newline (a write cut short) is dropped, and *dropped (if non-null) tells whether one was.
/// A malformed record before the last one is still an error.
RunsTable ReadRunsCsvTolerant(const std::filesystem::path& file, bool* dropped = nullptr);

/// Writes `table` to `file` atomically (a temporary file in the same folder, flushed to disk,
/// then renamed over `file`).
void WriteRunsCsv(const RunsTable& table, const std::filesystem::path& file);


}  // namespace merge
