#pragma once
// A scenario index (index.csv, written by the merge miner next to its scenario YAMLs) and the
// filter expressions that select rows of it, e.g. for an experiment config's
//   scenarios: [{index: exid/index.csv, where: "location == 2 and density_veh_per_km > 20"}]
//
// index.csv is a plain CSV: comma separated, no quoting, the header line first, one row per
// scenario. Columns are found by name, never by position: `scenario` (the scenario's name,
// unique) and `file` (its YAML, relative to the folder of index.csv) are required, every other
// column is a feature to filter by (the miner's are listed in scenarios/mining/merge_miner.h).
// Cells are taken as written after trimming spaces and tabs at both ends; an empty cell is a
// missing value (e.g. no leader). Lines that are empty (after a trailing '\r') are skipped.
//
// Filter grammar (keywords lowercase):
//   filter     := or
//   or         := and ('or' and)*
//   and        := unary ('and' unary)*
//   unary      := 'not' unary | '(' or ')' | comparison
//   comparison := operand ('==' | '!=' | '<' | '<=' | '>' | '>=') operand
//   operand    := column | number | string | 'true' | 'false'
//   column     := [A-Za-z_][A-Za-z0-9_]*   (other than and, or, not, true, false)
//   number     := [+-]? (digits ['.' digits] | '.' digits) [('e'|'E') [+-]? digits]
//   string     := "..." or '...'           (no escapes: the text runs to the next same quote)
// `not` binds tighter than `and`, `and` tighter than `or`: `not a == 1 and b == 2 or c == 3`
// is `((not (a == 1)) and (b == 2)) or (c == 3)`.
//
// Semantics of one comparison, given the texts of its two sides (a column's cell, a literal's
// text, true / false for the literals):
//   - an empty cell is the empty text: `==` is true only against another empty text (the
//     literal "" or an empty cell), so `leader_track == ""` selects rows without a leader;
//     `!=` is always `not ==`; an ordering (<, <=, >, >=) with an empty cell is false;
//   - if neither side is a quoted string literal and both texts are finite numbers (as
//     std::from_chars reads them in full), they compare numerically (2 == 2.0 is true);
//   - otherwise they compare as texts, exactly (true / false compare with a cell ignoring case:
//     `truck_bounds_gap == true` matches true, True, TRUE); a quoted literal always compares
//     as text, so `recording == "07"` differs from `recording == 7` on a cell "7";
//   - an ordering needs numbers: with a string or true / false literal it is a parse error,
//     with a non-empty cell that is not a number it is an evaluation error naming the row.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace merge {

/// An index.csv file, read whole.
struct ScenarioIndex {
  struct Row {
    int line = 0;                    ///< 1-based line in the file
    std::vector<std::string> cells;  ///< one per column of the header
  };

  std::filesystem::path file;        ///< where it was read from
  std::vector<std::string> columns;  ///< the header, in file order
  std::vector<Row> rows;             ///< in file order

  /// Position of the column `name` in `columns`, if there is one.
  std::optional<std::size_t> Column(std::string_view name) const;
  /// The cell of `row` in column `name`; throws std::out_of_range for an unknown column.
  const std::string& Cell(const Row& row, std::string_view name) const;
  /// The row's `file` cell resolved against the folder of the index (absolute paths as given).
  std::filesystem::path ScenarioFile(const Row& row) const;
  /// "scenario, file, recording, ..." (the header, comma separated), for messages.
  std::string ColumnList() const;
};

/// Reads index.csv. Throws yaml::YamlError naming the file (and FILE:LINE where there is a
/// line): a missing or unreadable file, no header, an empty or duplicate column name, no
/// `scenario` or no `file` column, a row whose number of fields differs from the header's, a
/// row with an empty `scenario` or `file` cell, a scenario name used twice.
ScenarioIndex ReadScenarioIndex(const std::filesystem::path& csv);

/// A filter expression that cannot be parsed, names an unknown column, or cannot be evaluated
/// on a row. what() is "column N: MESSAGE" (N is the 1-based character position in the filter
/// text); message() is MESSAGE alone.
class FilterError : public std::runtime_error {
 public:
  FilterError(std::size_t column, std::string message);
  std::size_t column() const { return column_; }  ///< 1-based position in the filter text
  const std::string& message() const { return message_; }

 private:
  std::size_t column_;
  std::string message_;
};

/// A parsed filter over the columns of a ScenarioIndex (grammar and semantics at the top of
/// this file). Parse once, Validate against the index's header, then Matches per row. A
/// default-constructed filter matches every row.
class ScenarioFilter {
 public:
  ScenarioFilter() = default;

  /// Parses `text`; throws FilterError at the position of the first problem (an empty filter,
  /// an unknown character, a missing operand or operator, an unclosed parenthesis or string, an
  /// ordering with a string or true / false literal, text after the end of the expression).
  static ScenarioFilter Parse(std::string_view text);

  /// Throws FilterError at the first column name that is not in `index`'s header; its message
  /// names the column and lists the index's columns.
  void Validate(const ScenarioIndex& index) const;

  /// Whether `row` of `index` passes. Validate first: an unknown column throws FilterError, as
  /// does an ordering comparison with a non-empty cell that is not a number (the message names
  /// the index file and line, the column and the cell).
  bool Matches(const ScenarioIndex& index, const ScenarioIndex::Row& row) const;

  /// Validate, then the positions (into index.rows) of the rows that pass, in file order.
  std::vector<std::size_t> Select(const ScenarioIndex& index) const;

  /// The filter's text as parsed ("" for a default-constructed filter).
  const std::string& text() const { return text_; }
  bool empty() const { return nodes_.empty(); }

  /// The column names the filter uses, each once, in order of first use.
  std::vector<std::string> Columns() const;

 private:
  friend class FilterParser;
  enum class Op { kEq, kNe, kLt, kLe, kGt, kGe };
  struct Operand {
    enum class Kind { kColumn, kNumber, kString, kBool };
    Kind kind = Kind::kColumn;
    std::string text;          // the column name, the number as written, the string, true/false
    std::size_t position = 0;  // 1-based
  };
  struct Node {
    enum class Kind { kOr, kAnd, kNot, kCompare };
    Kind kind = Kind::kCompare;
    std::vector<std::size_t> children;  // kOr, kAnd: two or more; kNot: one
    Op op = Op::kEq;                    // kCompare
    Operand a, b;                       // kCompare
    std::size_t position = 0;           // 1-based, of the comparison operator
  };

  bool Evaluate(std::size_t node, const ScenarioIndex& index, const ScenarioIndex::Row& row) const;

  std::string text_;
  std::vector<Node> nodes_;  // the root is the last node
};

}  // namespace merge
