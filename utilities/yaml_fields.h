#pragma once
// Strict YAML <-> struct mapping for every config file in merge-bench (scenario files, experiment
// configs, planner parameters). After Drake's Serialize(Archive*) idea, a struct lists its fields
// once and the same list is used for reading and for writing:
//
//   struct IdmParams {
//     double v_des = 30.0;          // [m/s]
//     double max_heading = 0.1;     // [rad] in C++, given in degrees in the file
//     std::optional<int> seed;
//     template <typename Archive>
//     void Serialize(Archive* a) {
//       a->Visit("v_des", &v_des, yaml::Positive());
//       a->VisitDegrees("max_heading_deg", &max_heading, yaml::InRange(0.0, 90.0));
//       a->Visit("seed", &seed);
//     }
//   };
//   IdmParams p = yaml::LoadYamlFile<IdmParams>("configs/idm.yaml");
//
// Reading is strict: a key the struct does not list, a value of the wrong type (a quoted "3" for
// a number, a mapping for a string, 1.5 for an integer, null for anything but std::optional) or a
// value failing a check throws YamlError with the message
//   FILE:LINE: key 'a.b.c': expected <what>, got <what>
// A key that is absent keeps the member's default unless the field is marked yaml::Required().
//
// Supported member types: bool, integers, floating point, std::string, std::filesystem::path,
// std::optional<T>, std::vector<T>, enums (VisitEnum with a name table), and any struct with a
// Serialize(Archive*) template (nested mappings).

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace merge::yaml {

/// A config error. what() is "FILE:LINE: key 'KEY': expected EXPECTED, got GOT" (LINE is 1-based;
/// file-level problems such as a missing file have no line and no key).
class YamlError : public std::runtime_error {
 public:
  YamlError(std::string file, int line, std::string key, std::string expected, std::string got);
  /// A file-level error: "FILE: MESSAGE".
  YamlError(std::string file, std::string message);
  /// An error at a line but not at a key (e.g. a YAML syntax error): "FILE:LINE: MESSAGE".
  YamlError(std::string file, int line, std::string message);

  const std::string& file() const { return file_; }
  int line() const { return line_; }  ///< 1-based; 0 if the error has no line
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string key_;
};

// ---- Subtrees read later -----------------------------------------------------------------------

/// A YAML subtree kept as it is, with where it came from, to be read strictly later by a struct
/// that is only known then (e.g. a planner's params, whose type depends on the planner type):
/// a member of this type accepts any value (or none) and LoadRawNode reads it.
struct RawNode {
  YAML::Node node;   ///< undefined when the key was absent
  std::string file;  ///< the file it was read from
  std::string path;  ///< its dotted key path, e.g. "planners[2].params"
  int line = 0;      ///< 1-based line of the key

  bool present() const { return node.IsDefined() && !node.IsNull(); }
};

// ---- Field checks (pass any number after the member pointer) ----------------------------------

/// The key must be present.
struct Required {};
/// Number > 0.
struct Positive {};
/// Number >= 0.
struct NonNegative {};
/// Finite number (rejects .inf, -.inf and .nan; Positive and NonNegative alone admit .inf).
struct Finite {};
/// Number in the closed interval [lo, hi].
struct InRange {
  double lo;
  double hi;
};
/// Non-empty string, path or sequence.
struct NonEmpty {};
/// Any predicate on the parsed value; `what` completes "expected ..." (e.g. "an even number").
template <typename Pred>
struct Satisfies {
  Pred pred;
  std::string_view what;
};
template <typename Pred>
Satisfies(Pred, std::string_view) -> Satisfies<Pred>;

/// One entry of an enum's name table for VisitEnum.
template <typename E>
struct EnumName {
  std::string_view name;
  E value;
};

// ---- Degrees -----------------------------------------------------------------------------------

/// pi / 180, the one constant every degree -> radian conversion in merge-bench uses.
inline constexpr double kRadiansPerDegree = 3.14159265358979323846 / 180.0;

/// deg * kRadiansPerDegree [rad].
inline double DegreesToRadians(double degrees) { return degrees * kRadiansPerDegree; }

/// The shortest decimal text of an angle in degrees that DegreesToRadians maps back exactly onto
/// `radians`. So a value read as "12.345" degrees and stored in radians is written as "12.345"
/// again (plain radians/kRadiansPerDegree could give "12.345000000000001").
std::string FormatDegrees(double radians);

/// Shortest text that parses back to exactly `value`: plain decimal notation ("300000", "0.25",
/// "0.30000000000000004") for 1e-5 <= |value| < 1e16 and 0, scientific outside ("1e-09"),
/// "inf", "-inf", "nan" for non-finite values.
std::string FormatDouble(double value);
/// FormatDouble into [first, last) (at least 32 characters); returns the end of the text.
char* FormatDoubleTo(char* first, char* last, double value);

// ---- Where keys were found ---------------------------------------------------------------------

/// The file and the line of every key read, for checks that involve several fields after
/// loading (e.g. "dataset_dir plus recording_id names an existing file").
class YamlLocations {
 public:
  YamlLocations() = default;
  explicit YamlLocations(std::string file) : file_(std::move(file)) {}

  const std::string& file() const { return file_; }
  /// 1-based line of the key with dotted path `key` ("a.b.c", "a.list[2]"), else of its nearest
  /// enclosing key that was in the file ("a.list"); 0 if none was.
  int Line(std::string_view key) const;
  /// Throws YamlError(file, Line(key), key, expected, got).
  [[noreturn]] void Fail(std::string_view key, std::string expected, std::string got) const;

  void Record(std::string key, int line) { lines_[std::move(key)] = line; }

 private:
  std::string file_;
  std::map<std::string, int, std::less<>> lines_;
};

namespace internal {

template <typename T>
struct IsOptional : std::false_type {};
template <typename T>
struct IsOptional<std::optional<T>> : std::true_type {};
template <typename T>
struct IsVector : std::false_type {};
template <typename T, typename A>
struct IsVector<std::vector<T, A>> : std::true_type {};

template <typename T, typename = void>
struct HasSerialize : std::false_type {};

/// Describes a YAML node for the "got ..." part of a message: 'text', string 'text', null,
/// a mapping, a sequence.
std::string Describe(const YAML::Node& node);
bool IsQuoted(const YAML::Node& node);
std::optional<bool> ParseBool(std::string_view text);
/// A plain YAML number: decimal/scientific, or .inf, -.inf, .nan (YAML core schema).
std::optional<double> ParseDouble(std::string_view text);
/// FormatDouble / FormatDegrees with YAML's spelling of non-finite values (.inf, -.inf, .nan).
std::string YamlDouble(double value);
std::string YamlDegrees(double radians);

template <typename T>
std::optional<T> ParseInteger(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  T value{};
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || text.empty()) return std::nullopt;
  return value;
}

template <typename T>
constexpr bool kIsNumber = (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>);

}  // namespace internal

class YamlReader;
class YamlWriter;

namespace internal {
template <typename T>
struct HasSerialize<T, std::void_t<decltype(std::declval<T&>().Serialize(
                           static_cast<YamlReader*>(nullptr)))>> : std::true_type {};
}  // namespace internal

/// The reading archive: visits the keys of one YAML mapping. Obtained through LoadYamlFile /
/// LoadYamlString / LoadYamlNode; structs only see it as the Archive of Serialize.
class YamlReader {
 public:
  /// `mapping` must be a mapping node; `prefix` is the dotted path of `mapping` ("" at the root);
  /// `mapping_line` is where it starts (1-based), for "missing key" messages.
  YamlReader(const YAML::Node& mapping, std::string prefix, int mapping_line,
             YamlLocations* locations);

  /// Reads key into *value if present (keeps the default otherwise), then applies the checks.
  template <typename T, typename... Checks>
  void Visit(std::string_view key, T* value, const Checks&... checks) {
    constexpr bool kRequired = (std::is_same_v<Checks, Required> || ...);
    const std::optional<std::size_t> index = Find(key);
    if (!index) {
      if constexpr (kRequired) FailMissing(key);
      return;
    }
    const YAML::Node& node = entries_[*index].second;
    const std::string path = Path(key);
    const int line = EntryLine(*index);
    T parsed = *value;
    Read(node, path, line, &parsed);
    (ApplyCheck(checks, parsed, node, path, line), ...);
    *value = std::move(parsed);
  }

  /// A member stored in radians and given in degrees in the file; checks apply to the degrees.
  template <typename... Checks>
  void VisitDegrees(std::string_view key, double* radians, const Checks&... checks) {
    double degrees = *radians / kRadiansPerDegree;
    const bool present = Find(key).has_value();
    Visit(key, &degrees, checks...);
    if (present) *radians = DegreesToRadians(degrees);
  }

  /// As VisitDegrees for an optional member.
  template <typename... Checks>
  void VisitDegrees(std::string_view key, std::optional<double>* radians,
                    const Checks&... checks) {
    std::optional<double> degrees;
    if (radians->has_value()) degrees = **radians / kRadiansPerDegree;
    const bool present = Find(key).has_value();
    Visit(key, &degrees, checks...);
    if (present) {
      *radians = degrees.has_value() ? std::optional<double>(DegreesToRadians(*degrees))
                                     : std::nullopt;
    }
  }

  /// An enum given by name; `names` lists every accepted name.
  template <typename E, typename... Checks>
  void VisitEnum(std::string_view key, E* value, const std::vector<EnumName<E>>& names,
                 [[maybe_unused]] const Checks&... checks) {
    constexpr bool kRequired = (std::is_same_v<Checks, Required> || ...);
    const std::optional<std::size_t> index = Find(key);
    if (!index) {
      if constexpr (kRequired) FailMissing(key);
      return;
    }
    const YAML::Node& node = entries_[*index].second;
    std::string expected = "one of";
    for (std::size_t i = 0; i < names.size(); ++i) {
      expected += (i == 0 ? " " : ", ");
      expected += names[i].name;
    }
    if (node.IsScalar()) {
      for (const auto& n : names) {
        if (node.Scalar() == n.name) {
          *value = n.value;
          return;
        }
      }
    }
    Fail(Path(key), EntryLine(*index), expected, internal::Describe(node));
  }

  /// Rejects every key of the mapping that no Visit asked for, and duplicate keys.
  void Finish();

  const std::string& file() const { return locations_->file(); }

  [[noreturn]] void Fail(const std::string& path, int line, std::string_view expected,
                         std::string got) const;

 private:
  template <typename T>
  void Read(const YAML::Node& node, const std::string& path, int line, T* out) {
    using internal::Describe;
    if constexpr (internal::IsOptional<T>::value) {
      if (node.IsNull()) {
        out->reset();
        return;
      }
      typename T::value_type inner = out->has_value() ? **out : typename T::value_type{};
      Read(node, path, line, &inner);
      *out = std::move(inner);
    } else if constexpr (std::is_same_v<T, bool>) {
      std::optional<bool> b;
      if (node.IsScalar() && !internal::IsQuoted(node)) b = internal::ParseBool(node.Scalar());
      if (!b) Fail(path, line, "true or false", Describe(node));
      *out = *b;
    } else if constexpr (std::is_integral_v<T>) {
      std::optional<T> v;
      if (node.IsScalar() && !internal::IsQuoted(node)) {
        v = internal::ParseInteger<T>(node.Scalar());
      }
      if (!v) {
        Fail(path, line, std::is_signed_v<T> ? "an integer" : "a non-negative integer",
             Describe(node));
      }
      *out = *v;
    } else if constexpr (std::is_floating_point_v<T>) {
      std::optional<double> v;
      if (node.IsScalar() && !internal::IsQuoted(node)) v = internal::ParseDouble(node.Scalar());
      if (!v) Fail(path, line, "a number", Describe(node));
      *out = static_cast<T>(*v);
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!node.IsScalar()) Fail(path, line, "a string", Describe(node));
      *out = node.Scalar();
    } else if constexpr (std::is_same_v<T, std::filesystem::path>) {
      if (!node.IsScalar()) Fail(path, line, "a path", Describe(node));
      *out = std::filesystem::path(node.Scalar());
    } else if constexpr (internal::IsVector<T>::value) {
      if (!node.IsSequence()) Fail(path, line, "a sequence", Describe(node));
      T result;
      result.reserve(node.size());
      for (std::size_t i = 0; i < node.size(); ++i) {
        const YAML::Node element = node[i];
        typename T::value_type item{};
        const int element_line = element.Mark().is_null() ? line : element.Mark().line + 1;
        Read(element, path + "[" + std::to_string(i) + "]", element_line, &item);
        result.push_back(std::move(item));
      }
      *out = std::move(result);
    } else if constexpr (std::is_same_v<T, RawNode>) {
      *out = RawNode{node, locations_->file(), path, line};
    } else if constexpr (internal::HasSerialize<T>::value) {
      if (!node.IsMap()) Fail(path, line, "a mapping", Describe(node));
      YamlReader nested(node, path, line, locations_);
      out->Serialize(&nested);
      nested.Finish();
    } else {
      static_assert(sizeof(T) == 0, "yaml::YamlReader: unsupported member type");
    }
  }

  template <typename T, typename Check>
  void ApplyCheck(const Check& check, const T& value, const YAML::Node& node,
                  const std::string& path, int line) const {
    if constexpr (internal::IsOptional<T>::value) {
      if (value.has_value()) ApplyCheck(check, *value, node, path, line);
    } else if constexpr (std::is_same_v<Check, Required>) {
      // Handled by Visit.
    } else if constexpr (std::is_same_v<Check, NonEmpty>) {
      bool empty = false;
      if constexpr (std::is_same_v<T, std::filesystem::path>) {
        empty = value.empty();
      } else if constexpr (std::is_same_v<T, std::string> || internal::IsVector<T>::value) {
        empty = value.empty();
      } else {
        static_assert(sizeof(T) == 0, "NonEmpty applies to strings, paths and sequences");
      }
      if (empty) Fail(path, line, "a non-empty value", internal::Describe(node));
    } else if constexpr (std::is_same_v<Check, Positive> || std::is_same_v<Check, NonNegative> ||
                         std::is_same_v<Check, InRange> || std::is_same_v<Check, Finite>) {
      if constexpr (internal::IsVector<T>::value) {
        for (std::size_t i = 0; i < value.size(); ++i) {
          ApplyCheck(check, value[i], node[i], path + "[" + std::to_string(i) + "]", line);
        }
      } else {
        static_assert(internal::kIsNumber<T>, "numeric checks apply to numbers");
        const double v = static_cast<double>(value);
        if constexpr (std::is_same_v<Check, Positive>) {
          if (!(v > 0.0)) Fail(path, line, "a number > 0", internal::Describe(node));
        } else if constexpr (std::is_same_v<Check, NonNegative>) {
          if (!(v >= 0.0)) Fail(path, line, "a number >= 0", internal::Describe(node));
        } else if constexpr (std::is_same_v<Check, Finite>) {
          if (!std::isfinite(v)) Fail(path, line, "a finite number", internal::Describe(node));
        } else {
          if (!(v >= check.lo && v <= check.hi)) {
            Fail(path, line,
                 "a number in [" + FormatDouble(check.lo) + ", " + FormatDouble(check.hi) + "]",
                 internal::Describe(node));
          }
        }
      }
    } else {
      // Satisfies<Pred>.
      if (!check.pred(value)) Fail(path, line, check.what, internal::Describe(node));
    }
  }

  /// Index of `key` in entries_ (the first one if duplicated); records `key` as known.
  std::optional<std::size_t> Find(std::string_view key);
  /// 1-based line of the key of entries_[index].
  int EntryLine(std::size_t index) const;
  std::string Path(std::string_view key) const;
  [[noreturn]] void FailMissing(std::string_view key) const;

  std::vector<std::pair<YAML::Node, YAML::Node>> entries_;  // (key, value) in file order
  std::vector<bool> visited_;
  std::vector<std::string> known_keys_;
  std::string prefix_;
  int mapping_line_ = 1;
  YamlLocations* locations_;
};

/// The writing archive: emits the visited fields as a YAML mapping (degrees for VisitDegrees,
/// names for VisitEnum, empty optionals as null). Used for the effective config written next to
/// results; its output reads back to an equal struct.
class YamlWriter {
 public:
  explicit YamlWriter(YAML::Emitter* out) : out_(out) {}

  template <typename T, typename... Checks>
  void Visit(std::string_view key, T* value, const Checks&... /*checks*/) {
    *out_ << YAML::Key << std::string(key) << YAML::Value;
    Write(*value);
  }

  template <typename... Checks>
  void VisitDegrees(std::string_view key, double* radians, const Checks&... /*checks*/) {
    *out_ << YAML::Key << std::string(key) << YAML::Value
          << internal::YamlDegrees(*radians);
  }
  template <typename... Checks>
  void VisitDegrees(std::string_view key, std::optional<double>* radians,
                    const Checks&... /*checks*/) {
    *out_ << YAML::Key << std::string(key) << YAML::Value;
    if (radians->has_value()) {
      *out_ << internal::YamlDegrees(**radians);
    } else {
      *out_ << YAML::Null;
    }
  }

  template <typename E, typename... Checks>
  void VisitEnum(std::string_view key, E* value, const std::vector<EnumName<E>>& names,
                 const Checks&... /*checks*/) {
    for (const auto& n : names) {
      if (n.value == *value) {
        *out_ << YAML::Key << std::string(key) << YAML::Value << std::string(n.name);
        return;
      }
    }
    throw std::invalid_argument("yaml::YamlWriter: key '" + std::string(key) +
                                "' holds an enum value missing from its name table");
  }

 private:
  template <typename T>
  void Write(const T& value) {
    if constexpr (internal::IsOptional<T>::value) {
      if (value.has_value()) {
        Write(*value);
      } else {
        *out_ << YAML::Null;
      }
    } else if constexpr (std::is_same_v<T, bool>) {
      *out_ << (value ? "true" : "false");
    } else if constexpr (std::is_integral_v<T>) {
      *out_ << std::to_string(value);
    } else if constexpr (std::is_floating_point_v<T>) {
      *out_ << internal::YamlDouble(static_cast<double>(value));
    } else if constexpr (std::is_same_v<T, std::string>) {
      *out_ << YAML::DoubleQuoted << value;
    } else if constexpr (std::is_same_v<T, std::filesystem::path>) {
      *out_ << YAML::DoubleQuoted << value.string();
    } else if constexpr (std::is_same_v<T, RawNode>) {
      if (value.present()) {
        *out_ << value.node;
      } else {
        *out_ << YAML::Null;
      }
    } else if constexpr (internal::IsVector<T>::value) {
      constexpr bool kScalars = !internal::HasSerialize<typename T::value_type>::value &&
                                !internal::IsVector<typename T::value_type>::value;
      if constexpr (kScalars) *out_ << YAML::Flow;
      *out_ << YAML::BeginSeq;
      for (const auto& item : value) Write(item);
      *out_ << YAML::EndSeq;
    } else if constexpr (internal::HasSerialize<T>::value) {
      T copy = value;
      *out_ << YAML::BeginMap;
      copy.Serialize(this);
      *out_ << YAML::EndMap;
    } else {
      static_assert(sizeof(T) == 0, "yaml::YamlWriter: unsupported member type");
    }
  }

  YAML::Emitter* out_;
};

// ---- Entry points ------------------------------------------------------------------------------

/// Reads the mapping `node` into *out field by field (members absent from the YAML keep their
/// values). `path` is the dotted key of `node` ("" for a document root).
template <typename T>
void LoadYamlNode(const YAML::Node& node, const std::string& path, YamlLocations* locations,
                  T* out) {
  const int line = node.Mark().is_null() ? 1 : node.Mark().line + 1;
  if (!node.IsMap()) {
    throw YamlError(locations->file(), line, path.empty() ? "<document>" : path, "a mapping",
                    internal::Describe(node));
  }
  YamlReader reader(node, path, line, locations);
  out->Serialize(&reader);
  reader.Finish();
}

/// Reads a subtree kept by a RawNode member into *out, strictly, with the subtree's file and key
/// path in every message. An absent or null subtree leaves *out unchanged.
template <typename T>
void LoadRawNode(const RawNode& raw, T* out) {
  if (!raw.present()) return;
  YamlLocations locations(raw.file);
  LoadYamlNode(raw.node, raw.path, &locations, out);
}

/// Parses YAML text; throws YamlError naming `source_name` on a syntax error.
YAML::Node ParseYamlString(const std::string& text, const std::string& source_name);
/// Reads and parses a YAML file; throws YamlError if it cannot be opened or parsed.
YAML::Node ParseYamlFile(const std::filesystem::path& file);

/// Loads a whole YAML file into *out (starting from its current values). If `locations` is
/// given it receives the line of every key read.
template <typename T>
void LoadYamlFile(const std::filesystem::path& file, T* out, YamlLocations* locations = nullptr) {
  YamlLocations local(file.string());
  YamlLocations* where = locations != nullptr ? locations : &local;
  *where = YamlLocations(file.string());
  LoadYamlNode(ParseYamlFile(file), "", where, out);
}

/// Loads a whole YAML file into a default-constructed T.
template <typename T>
T LoadYamlFile(const std::filesystem::path& file) {
  T value{};
  LoadYamlFile(file, &value);
  return value;
}

/// Loads YAML text into a default-constructed T; `source_name` stands for the file in messages.
template <typename T>
T LoadYamlString(const std::string& text, const std::string& source_name = "<string>") {
  T value{};
  YamlLocations locations(source_name);
  LoadYamlNode(ParseYamlString(text, source_name), "", &locations, &value);
  return value;
}

/// Writes `value` as a YAML document (block style, scalar sequences in flow style).
template <typename T>
std::string SaveYamlString(const T& value) {
  YAML::Emitter out;
  T copy = value;
  out << YAML::BeginMap;
  YamlWriter writer(&out);
  copy.Serialize(&writer);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace merge::yaml
