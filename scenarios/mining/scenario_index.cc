#include "scenarios/mining/scenario_index.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <system_error>
#include <utility>

#include "utilities/yaml_fields.h"

namespace merge {

namespace {

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

std::vector<std::string> SplitFields(std::string_view line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    const std::size_t length = comma == std::string_view::npos ? comma : comma - start;
    fields.emplace_back(Trim(line.substr(start, length)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

// A finite number, read in full by std::from_chars (one leading '+' allowed).
std::optional<double> ParseNumber(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

bool EqualIgnoringCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

}  // namespace

// ---- ScenarioIndex ------------------------------------------------------------------------------

std::optional<std::size_t> ScenarioIndex::Column(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  return std::nullopt;
}

const std::string& ScenarioIndex::Cell(const Row& row, std::string_view name) const {
  const std::optional<std::size_t> column = Column(name);
  if (!column || *column >= row.cells.size()) {
    throw std::out_of_range(fmt::format("{}: no column '{}'", file.string(), name));
  }
  return row.cells[*column];
}

std::filesystem::path ScenarioIndex::ScenarioFile(const Row& row) const {
  const std::filesystem::path path = Cell(row, "file");
  return path.is_relative() ? file.parent_path() / path : path;
}

std::string ScenarioIndex::ColumnList() const {
  std::string list;
  for (const std::string& column : columns) list += (list.empty() ? "" : ", ") + column;
  return list;
}

ScenarioIndex ReadScenarioIndex(const std::filesystem::path& csv) {
  const std::string name = csv.string();
  std::error_code error;  // e.g. a name too long for the file system: not found, no throw
  if (std::filesystem::is_directory(csv, error)) {
    throw yaml::YamlError(name, "expected a scenario index (a CSV file), got a directory");
  }
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw yaml::YamlError(name, "cannot open the file (missing or unreadable)");

  ScenarioIndex index;
  index.file = csv;
  std::map<std::string, int, std::less<>> scenario_lines;
  std::size_t scenario_column = 0;
  std::size_t file_column = 0;
  bool have_header = false;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trim(line).empty()) continue;
    std::vector<std::string> fields = SplitFields(line);
    if (!have_header) {
      have_header = true;
      std::map<std::string, std::size_t, std::less<>> seen;
      for (std::size_t i = 0; i < fields.size(); ++i) {
        if (fields[i].empty()) {
          throw yaml::YamlError(name, line_number,
                                fmt::format("header: expected a name for column {}, got an empty "
                                            "field",
                                            i + 1));
        }
        const auto [it, inserted] = seen.emplace(fields[i], i);
        if (!inserted) {
          throw yaml::YamlError(name, line_number,
                                fmt::format("header: expected each column name once, got '{}' as "
                                            "columns {} and {}",
                                            fields[i], it->second + 1, i + 1));
        }
      }
      index.columns = std::move(fields);
      for (const char* required : {"scenario", "file"}) {
        if (!index.Column(required)) {
          throw yaml::YamlError(name, line_number,
                                fmt::format("header: expected a column '{}', got the columns {}",
                                            required, index.ColumnList()));
        }
      }
      scenario_column = *index.Column("scenario");
      file_column = *index.Column("file");
      continue;
    }
    if (fields.size() != index.columns.size()) {
      throw yaml::YamlError(name, line_number,
                            fmt::format("expected {} fields (one per column of the header), got {}",
                                        index.columns.size(), fields.size()));
    }
    if (fields[scenario_column].empty()) {
      throw yaml::YamlError(name, line_number,
                            "column 'scenario': expected a scenario name, got an empty cell");
    }
    if (fields[file_column].empty()) {
      throw yaml::YamlError(name, line_number,
                            "column 'file': expected a scenario file, got an empty cell");
    }
    const auto [it, inserted] = scenario_lines.emplace(fields[scenario_column], line_number);
    if (!inserted) {
      throw yaml::YamlError(name, line_number,
                            fmt::format("column 'scenario': expected a unique scenario name, got "
                                        "'{}' again (first on line {})",
                                        fields[scenario_column], it->second));
    }
    index.rows.push_back(ScenarioIndex::Row{line_number, std::move(fields)});
  }
  if (in.bad()) throw yaml::YamlError(name, "cannot read the file");
  if (!have_header) {
    throw yaml::YamlError(name,
                          "expected a header line with the columns scenario and file, got an "
                          "empty file");
  }
  return index;
}

// ---- Filter -------------------------------------------------------------------------------------

FilterError::FilterError(std::size_t column, std::string message)
    : std::runtime_error(fmt::format("column {}: {}", column, message)),
      column_(column),
      message_(std::move(message)) {}

namespace {

enum class TokenKind {
  kColumn,
  kNumber,
  kString,
  kTrue,
  kFalse,
  kAnd,
  kOr,
  kNot,
  kOpen,
  kClose,
  kCompare,
  kEnd
};

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string text;          // as written (strings: without their quotes)
  char quote = 0;            // strings: ' or "
  std::size_t position = 0;  // 1-based
};

std::string Describe(const Token& token) {
  switch (token.kind) {
    case TokenKind::kEnd:
      return "the end of the filter";
    case TokenKind::kString:
      return fmt::format("the string {0}{1}{0}", token.quote, token.text);
    default:
      return "'" + token.text + "'";
  }
}

bool IsIdentifierStart(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) != 0 || c == '_';
}
bool IsIdentifierChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
}
bool IsDigit(char c) { return c >= '0' && c <= '9'; }

std::vector<Token> Tokenize(std::string_view text) {
  std::vector<Token> tokens;
  std::size_t i = 0;
  const auto at = [&](std::size_t k) { return k < text.size() ? text[k] : '\0'; };
  while (true) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i])) != 0) ++i;
    Token token;
    token.position = i + 1;
    if (i >= text.size()) {
      tokens.push_back(token);
      return tokens;
    }
    const char c = text[i];
    const std::size_t start = i;
    if (IsIdentifierStart(c)) {
      while (i < text.size() && IsIdentifierChar(text[i])) ++i;
      token.text = std::string(text.substr(start, i - start));
      if (token.text == "and") {
        token.kind = TokenKind::kAnd;
      } else if (token.text == "or") {
        token.kind = TokenKind::kOr;
      } else if (token.text == "not") {
        token.kind = TokenKind::kNot;
      } else if (token.text == "true") {
        token.kind = TokenKind::kTrue;
      } else if (token.text == "false") {
        token.kind = TokenKind::kFalse;
      } else {
        token.kind = TokenKind::kColumn;
      }
    } else if (IsDigit(c) || (c == '.' && IsDigit(at(i + 1))) ||
               ((c == '+' || c == '-') &&
                (IsDigit(at(i + 1)) || (at(i + 1) == '.' && IsDigit(at(i + 2)))))) {
      if (c == '+' || c == '-') ++i;
      while (IsDigit(at(i))) ++i;
      bool ok = true;
      if (at(i) == '.') {
        ++i;
        ok = IsDigit(at(i));
        while (IsDigit(at(i))) ++i;
      }
      if (ok && (at(i) == 'e' || at(i) == 'E')) {
        ++i;
        if (at(i) == '+' || at(i) == '-') ++i;
        ok = IsDigit(at(i));
        while (IsDigit(at(i))) ++i;
      }
      if (!ok || IsIdentifierChar(at(i)) || at(i) == '.') {
        while (i < text.size() &&
               (IsIdentifierChar(text[i]) || text[i] == '.' || text[i] == '+' || text[i] == '-')) {
          ++i;
        }
        throw FilterError(token.position, fmt::format("expected a number, got '{}'",
                                                      text.substr(start, i - start)));
      }
      token.kind = TokenKind::kNumber;
      token.text = std::string(text.substr(start, i - start));
      if (!ParseNumber(token.text)) {
        throw FilterError(token.position,
                          fmt::format("expected a finite number, got '{}'", token.text));
      }
    } else if (c == '"' || c == '\'') {
      const std::size_t close = text.find(c, i + 1);
      if (close == std::string_view::npos) {
        throw FilterError(token.position,
                          fmt::format("expected a closing {0} for the string opened here, got the "
                                      "end of the filter",
                                      c));
      }
      token.kind = TokenKind::kString;
      token.quote = c;
      token.text = std::string(text.substr(i + 1, close - i - 1));
      i = close + 1;
    } else if (c == '(' || c == ')') {
      token.kind = c == '(' ? TokenKind::kOpen : TokenKind::kClose;
      token.text = std::string(1, c);
      ++i;
    } else if ((c == '=' || c == '!') && at(i + 1) == '=') {
      token.kind = TokenKind::kCompare;
      token.text = std::string(text.substr(i, 2));
      i += 2;
    } else if (c == '<' || c == '>') {
      token.kind = TokenKind::kCompare;
      i += at(i + 1) == '=' ? 2 : 1;
      token.text = std::string(text.substr(start, i - start));
    } else if (c == '=') {
      throw FilterError(token.position, "expected '==' to compare, got a single '='");
    } else if (c == '!' || c == '&' || c == '|') {
      throw FilterError(token.position,
                        fmt::format("expected a comparison (==, !=, <, <=, >, >=) or one of the "
                                    "words and, or, not, got '{}'",
                                    c));
    } else {
      const unsigned char u = static_cast<unsigned char>(c);
      throw FilterError(token.position,
                        std::isprint(u) != 0
                            ? fmt::format("expected a column, a number, a string, a comparison, "
                                          "a parenthesis, and, or, not, got '{}'",
                                          c)
                            : fmt::format("expected printable text, got the byte 0x{:02x}", u));
    }
    tokens.push_back(std::move(token));
  }
}

}  // namespace

// The recursive-descent parser of the grammar in scenario_index.h.
class FilterParser {
 public:
  using Node = ScenarioFilter::Node;
  using Operand = ScenarioFilter::Operand;
  using Op = ScenarioFilter::Op;

  /// Deeper nesting of parentheses and `not` is refused (so the parser's and the evaluation's
  /// recursion stay small whatever the input).
  static constexpr int kMaxDepth = 100;

  explicit FilterParser(std::string_view text) : tokens_(Tokenize(text)) {}

  ScenarioFilter Parse(std::string_view text) {
    if (Peek().kind == TokenKind::kEnd) {
      throw FilterError(Peek().position,
                        "expected a comparison such as 'location == 2', got an empty filter");
    }
    Or(0);
    const Token& rest = Peek();
    if (rest.kind != TokenKind::kEnd) {
      throw FilterError(
          rest.position,
          rest.kind == TokenKind::kClose
              ? std::string("expected 'and', 'or' or the end of the filter, got a "
                            "')' that closes no '('")
              : "expected 'and', 'or' or the end of the filter, got " + Describe(rest));
    }
    ScenarioFilter filter;
    filter.text_ = std::string(text);
    filter.nodes_ = std::move(nodes_);
    return filter;
  }

 private:
  const Token& Peek() const { return tokens_[next_]; }
  const Token& Take() { return tokens_[next_ < tokens_.size() - 1 ? next_++ : next_]; }

  std::size_t Add(Node node) {
    nodes_.push_back(std::move(node));
    return nodes_.size() - 1;
  }

  std::size_t Or(int depth) {
    std::vector<std::size_t> children{And(depth)};
    while (Peek().kind == TokenKind::kOr) {
      Take();
      children.push_back(And(depth));
    }
    if (children.size() == 1) return children.front();
    Node node;
    node.kind = Node::Kind::kOr;
    node.children = std::move(children);
    return Add(std::move(node));
  }

  std::size_t And(int depth) {
    std::vector<std::size_t> children{Unary(depth)};
    while (Peek().kind == TokenKind::kAnd) {
      Take();
      children.push_back(Unary(depth));
    }
    if (children.size() == 1) return children.front();
    Node node;
    node.kind = Node::Kind::kAnd;
    node.children = std::move(children);
    return Add(std::move(node));
  }

  std::size_t Unary(int depth) {
    if (depth >= kMaxDepth) {
      throw FilterError(
          Peek().position,
          fmt::format("expected at most {} nested parentheses and 'not's, got more", kMaxDepth));
    }
    if (Peek().kind == TokenKind::kNot) {
      Take();
      Node node;
      node.kind = Node::Kind::kNot;
      node.children = {Unary(depth + 1)};
      return Add(std::move(node));
    }
    if (Peek().kind == TokenKind::kOpen) {
      const Token open = Take();
      const std::size_t inner = Or(depth + 1);
      if (Peek().kind != TokenKind::kClose) {
        throw FilterError(Peek().position,
                          fmt::format("expected ')' to close the '(' at column {}, got {}",
                                      open.position, Describe(Peek())));
      }
      Take();
      return inner;
    }
    return Comparison();
  }

  Operand ReadOperand(const std::string& after) {
    const Token& token = Peek();
    Operand operand;
    operand.position = token.position;
    operand.text = token.text;
    switch (token.kind) {
      case TokenKind::kColumn:
        operand.kind = Operand::Kind::kColumn;
        break;
      case TokenKind::kNumber:
        operand.kind = Operand::Kind::kNumber;
        break;
      case TokenKind::kString:
        operand.kind = Operand::Kind::kString;
        break;
      case TokenKind::kTrue:
      case TokenKind::kFalse:
        operand.kind = Operand::Kind::kBool;
        break;
      default:
        throw FilterError(token.position,
                          fmt::format("expected a column, a number, a string, true or false{}, "
                                      "got {}",
                                      after, Describe(token)));
    }
    Take();
    return operand;
  }

  std::size_t Comparison() {
    Node node;
    node.kind = Node::Kind::kCompare;
    node.a = ReadOperand(std::string());
    const Token& op = Peek();
    if (op.kind != TokenKind::kCompare) {
      throw FilterError(op.position,
                        fmt::format("expected a comparison (==, !=, <, <=, >, >=) after '{}', "
                                    "got {}",
                                    node.a.text, Describe(op)));
    }
    node.position = op.position;
    const std::string op_text = op.text;
    node.op = op_text == "=="   ? Op::kEq
              : op_text == "!=" ? Op::kNe
              : op_text == "<"  ? Op::kLt
              : op_text == "<=" ? Op::kLe
              : op_text == ">"  ? Op::kGt
                                : Op::kGe;
    Take();
    node.b = ReadOperand(fmt::format(" after '{}'", op_text));
    if (node.op != Op::kEq && node.op != Op::kNe) {
      for (const Operand* side : {&node.a, &node.b}) {
        if (side->kind == Operand::Kind::kString || side->kind == Operand::Kind::kBool) {
          throw FilterError(side->position, fmt::format("'{}' compares numbers, got {}", op_text,
                                                        side->kind == Operand::Kind::kBool
                                                            ? side->text
                                                            : "the string '" + side->text + "'"));
        }
      }
    }
    return Add(std::move(node));
  }

  std::vector<Token> tokens_;
  std::size_t next_ = 0;
  std::vector<Node> nodes_;
};

ScenarioFilter ScenarioFilter::Parse(std::string_view text) {
  return FilterParser(text).Parse(text);
}

std::vector<std::string> ScenarioFilter::Columns() const {
  std::vector<std::string> columns;
  std::set<std::string> seen;
  // Nodes are stored children first; order the names by their position in the text.
  std::vector<std::pair<std::size_t, std::string>> uses;
  for (const Node& node : nodes_) {
    if (node.kind != Node::Kind::kCompare) continue;
    for (const Operand* side : {&node.a, &node.b}) {
      if (side->kind == Operand::Kind::kColumn) uses.emplace_back(side->position, side->text);
    }
  }
  std::sort(uses.begin(), uses.end());
  for (const auto& [position, name] : uses) {
    if (seen.insert(name).second) columns.push_back(name);
  }
  return columns;
}

void ScenarioFilter::Validate(const ScenarioIndex& index) const {
  const Operand* first = nullptr;
  for (const Node& node : nodes_) {
    if (node.kind != Node::Kind::kCompare) continue;
    for (const Operand* side : {&node.a, &node.b}) {
      if (side->kind == Operand::Kind::kColumn && !index.Column(side->text) &&
          (first == nullptr || side->position < first->position)) {
        first = side;
      }
    }
  }
  if (first != nullptr) {
    throw FilterError(first->position,
                      fmt::format("unknown column '{}' (the columns of {}: {})", first->text,
                                  index.file.filename().string(), index.ColumnList()));
  }
}

bool ScenarioFilter::Matches(const ScenarioIndex& index, const ScenarioIndex::Row& row) const {
  if (nodes_.empty()) return true;
  return Evaluate(nodes_.size() - 1, index, row);
}

std::vector<std::size_t> ScenarioFilter::Select(const ScenarioIndex& index) const {
  Validate(index);
  std::vector<std::size_t> selected;
  for (std::size_t i = 0; i < index.rows.size(); ++i) {
    if (Matches(index, index.rows[i])) selected.push_back(i);
  }
  return selected;
}

bool ScenarioFilter::Evaluate(std::size_t at, const ScenarioIndex& index,
                              const ScenarioIndex::Row& row) const {
  const Node& node = nodes_[at];
  switch (node.kind) {
    case Node::Kind::kOr:
      for (const std::size_t child : node.children) {
        if (Evaluate(child, index, row)) return true;
      }
      return false;
    case Node::Kind::kAnd:
      for (const std::size_t child : node.children) {
        if (!Evaluate(child, index, row)) return false;
      }
      return true;
    case Node::Kind::kNot:
      return !Evaluate(node.children.front(), index, row);
    case Node::Kind::kCompare:
      break;
  }
  const auto text_of = [&](const Operand& side) -> std::string_view {
    if (side.kind != Operand::Kind::kColumn) return side.text;
    const std::optional<std::size_t> column = index.Column(side.text);
    if (!column || *column >= row.cells.size()) {
      throw FilterError(side.position,
                        fmt::format("unknown column '{}' (the columns of {}: {})", side.text,
                                    index.file.filename().string(), index.ColumnList()));
    }
    return row.cells[*column];
  };
  const std::string_view a = text_of(node.a);
  const std::string_view b = text_of(node.b);
  const auto either = [&](Operand::Kind kind) {
    return node.a.kind == kind || node.b.kind == kind;
  };
  const bool quoted = either(Operand::Kind::kString);
  const bool boolean = either(Operand::Kind::kBool);

  if (node.op == Op::kEq || node.op == Op::kNe) {
    bool equal = false;
    if (boolean) {
      equal = EqualIgnoringCase(a, b);
    } else {
      const std::optional<double> x = quoted ? std::nullopt : ParseNumber(a);
      const std::optional<double> y = quoted ? std::nullopt : ParseNumber(b);
      equal = (x && y) ? *x == *y : a == b;
    }
    return node.op == Op::kEq ? equal : !equal;
  }
  // Orderings: literals are numbers (Parse refuses strings and true / false there).
  if (a.empty() || b.empty()) return false;
  const char* op_text = node.op == Op::kLt   ? "<"
                        : node.op == Op::kLe ? "<="
                        : node.op == Op::kGt ? ">"
                                             : ">=";
  const auto number_of = [&](const Operand& side, std::string_view text) {
    const std::optional<double> value = ParseNumber(text);
    if (!value) {
      throw FilterError(side.position,
                        fmt::format("'{}' compares numbers, got '{}' in column '{}' at {}:{}",
                                    op_text, text, side.text, index.file.string(), row.line));
    }
    return *value;
  };
  const double x = number_of(node.a, a);
  const double y = number_of(node.b, b);
  switch (node.op) {
    case Op::kLt:
      return x < y;
    case Op::kLe:
      return x <= y;
    case Op::kGt:
      return x > y;
    case Op::kGe:
      return x >= y;
    default:
      return false;
  }
}

}  // namespace merge
