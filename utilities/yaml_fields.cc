#include "utilities/yaml_fields.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>

namespace merge::yaml {

namespace {

std::string ErrorMessage(const std::string& file, int line, const std::string& key,
                         const std::string& expected, const std::string& got) {
  std::string where = line > 0 ? fmt::format("{}:{}", file, line) : file;
  return fmt::format("{}: key '{}': expected {}, got {}", where, key, expected, got);
}

}  // namespace

YamlError::YamlError(std::string file, int line, std::string key, std::string expected,
                     std::string got)
    : std::runtime_error(ErrorMessage(file, line, key, expected, got)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)) {}

YamlError::YamlError(std::string file, std::string message)
    : std::runtime_error(fmt::format("{}: {}", file, message)), file_(std::move(file)) {}

YamlError::YamlError(std::string file, int line, std::string message)
    : std::runtime_error(fmt::format("{}:{}: {}", file, line, message)),
      file_(std::move(file)),
      line_(line) {}

// ---- Numbers -----------------------------------------------------------------------------------

char* FormatDoubleTo(char* first, char* last, double value) {
  const double magnitude = std::fabs(value);
  const bool plain = value == 0.0 || (magnitude >= 1e-5 && magnitude < 1e16);
  auto [ptr, ec] = plain ? std::to_chars(first, last, value, std::chars_format::fixed)
                         : std::to_chars(first, last, value);
  return ptr;
}

std::string FormatDouble(double value) {
  std::array<char, 64> buffer;
  char* end = FormatDoubleTo(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), end);
}

std::string FormatDegrees(double radians) {
  const double degrees = radians / kRadiansPerDegree;
  if (!std::isfinite(degrees)) return FormatDouble(degrees);
  std::array<char, 64> buffer;
  // Fewest significant digits first: the first decimal value that maps back onto `radians` has
  // the shortest text, which FormatDouble then spells (fixed or scientific, whichever is
  // shorter). 17 digits always identify `degrees`, the final fallback.
  for (int precision = 1; precision <= 17; ++precision) {
    auto [ptr, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), degrees,
                                   std::chars_format::general, precision);
    double candidate = 0.0;
    std::from_chars(buffer.data(), ptr, candidate);
    if (DegreesToRadians(candidate) == radians) return FormatDouble(candidate);
  }
  return FormatDouble(degrees);
}

// ---- YamlLocations -----------------------------------------------------------------------------

int YamlLocations::Line(std::string_view key) const {
  // A path never recorded itself (e.g. "scenarios[2]", an element of a sequence) takes the line of
  // the nearest enclosing key that was ("scenarios").
  while (!key.empty()) {
    const auto it = lines_.find(key);
    if (it != lines_.end()) return it->second;
    const std::size_t cut = key.find_last_of(".[");
    if (cut == std::string_view::npos) break;
    key = key.substr(0, cut);
  }
  return 0;
}

void YamlLocations::Fail(std::string_view key, std::string expected, std::string got) const {
  throw YamlError(file_, Line(key), std::string(key), std::move(expected), std::move(got));
}

// ---- internal ----------------------------------------------------------------------------------

namespace internal {

bool IsQuoted(const YAML::Node& node) { return node.IsScalar() && node.Tag() == "!"; }

std::string Describe(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Scalar:
      return IsQuoted(node) ? fmt::format("string '{}'", node.Scalar())
                            : fmt::format("'{}'", node.Scalar());
    default:
      return "nothing";
  }
}

std::optional<bool> ParseBool(std::string_view text) {
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  return std::nullopt;
}

std::optional<double> ParseDouble(std::string_view text) {
  if (text == ".inf" || text == ".Inf" || text == ".INF" || text == "+.inf") {
    return std::numeric_limits<double>::infinity();
  }
  if (text == "-.inf" || text == "-.Inf" || text == "-.INF") {
    return -std::numeric_limits<double>::infinity();
  }
  if (text == ".nan" || text == ".NaN" || text == ".NAN") {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  // Only digits, sign, point and exponent: rejects from_chars' "inf"/"nan" spellings, which
  // YAML reads as strings.
  for (char c : text) {
    const bool ok = (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' ||
                    c == 'E';
    if (!ok) return std::nullopt;
  }
  double value = 0.0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

std::string YamlDouble(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  return FormatDouble(value);
}

std::string YamlDegrees(double radians) {
  if (!std::isfinite(radians)) return YamlDouble(radians);
  return FormatDegrees(radians);
}

}  // namespace internal

// ---- YamlReader --------------------------------------------------------------------------------

YamlReader::YamlReader(const YAML::Node& mapping, std::string prefix, int mapping_line,
                       YamlLocations* locations)
    : prefix_(std::move(prefix)), mapping_line_(mapping_line), locations_(locations) {
  for (auto it = mapping.begin(); it != mapping.end(); ++it) {
    entries_.emplace_back(it->first, it->second);
  }
  visited_.assign(entries_.size(), false);
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const YAML::Node& key = entries_[i].first;
    if (!key.IsScalar()) {
      Fail(prefix_.empty() ? "<document>" : prefix_, EntryLine(i), "scalar keys",
           "a key that is " + internal::Describe(key));
    }
  }
}

std::optional<std::size_t> YamlReader::Find(std::string_view key) {
  if (std::find(known_keys_.begin(), known_keys_.end(), key) == known_keys_.end()) {
    known_keys_.emplace_back(key);
  }
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].first.Scalar() == key) {
      if (!visited_[i]) locations_->Record(Path(key), EntryLine(i));
      visited_[i] = true;
      return i;
    }
  }
  return std::nullopt;
}

int YamlReader::EntryLine(std::size_t index) const {
  const YAML::Mark mark = entries_[index].first.Mark();
  return mark.is_null() ? mapping_line_ : mark.line + 1;
}

std::string YamlReader::Path(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

void YamlReader::Fail(const std::string& path, int line, std::string_view expected,
                      std::string got) const {
  throw YamlError(locations_->file(), line, path, std::string(expected), std::move(got));
}

void YamlReader::FailMissing(std::string_view key) const {
  // A required key is often missing because it is misspelt: name a key of this mapping that no
  // field asked for and that is within a few edits of it (the typo's line then leads).
  const auto distance = [](std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diagonal = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t above = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diagonal = above;
      }
    }
    return row[b.size()];
  };
  const std::size_t max_edits = std::max<std::size_t>(2, key.size() / 4);
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const std::string& candidate = entries_[i].first.Scalar();
    if (visited_[i] || std::find(known_keys_.begin(), known_keys_.end(), candidate) !=
                           known_keys_.end()) {
      continue;
    }
    if (distance(candidate, key) <= max_edits) {
      Fail(Path(key), EntryLine(i), "a value (the key is required)",
           fmt::format("no such key (is '{}' on line {} a misspelling?)", candidate, EntryLine(i)));
    }
  }
  Fail(Path(key), mapping_line_, "a value (the key is required)", "no such key");
}

void YamlReader::Finish() {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const std::string& key = entries_[i].first.Scalar();
    for (std::size_t j = 0; j < i; ++j) {
      if (entries_[j].first.Scalar() == key) {
        Fail(Path(key), EntryLine(i), "each key once",
             fmt::format("a duplicate (first on line {})", EntryLine(j)));
      }
    }
  }
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (visited_[i]) continue;
    std::string known;
    for (std::size_t k = 0; k < known_keys_.size(); ++k) {
      known += (k == 0 ? "" : ", ") + known_keys_[k];
    }
    Fail(Path(entries_[i].first.Scalar()), EntryLine(i),
         known.empty() ? std::string("no keys here") : "one of the keys " + known,
         "an unknown key");
  }
}

// ---- Parsing -----------------------------------------------------------------------------------

YAML::Node ParseYamlString(const std::string& text, const std::string& source_name) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw YamlError(source_name, e.mark.line + 1, fmt::format("invalid YAML: {}", e.msg));
  }
}

YAML::Node ParseYamlFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw YamlError(file.string(), "cannot open the file (missing or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseYamlString(text.str(), file.string());
}

}  // namespace merge::yaml
