#include "utilities/yaml_fields.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>

namespace merge::yaml {
namespace {

namespace fs = std::filesystem;

enum class Mode { kFast, kExact };

const std::vector<EnumName<Mode>> kModeNames = {{"fast", Mode::kFast}, {"exact", Mode::kExact}};

struct Inner {
  double gain = 1.0;
  std::vector<int> steps = {1, 2};

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("gain", &gain, Positive());
    a->Visit("steps", &steps, NonNegative());
  }
  bool operator==(const Inner&) const = default;
};

struct Config {
  std::string name = "default";
  int count = 3;
  std::int64_t big = 0;
  unsigned int workers = 1;
  bool verbose = false;
  double rate = 0.5;
  double max_heading = 0.1;  // [rad], degrees in the file
  std::optional<double> limit;
  std::optional<int> seed = 5;
  fs::path out = "results";
  Mode mode = Mode::kFast;
  int even = 2;
  Inner inner;
  std::vector<Inner> stages;
  std::vector<std::string> tags;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("name", &name, NonEmpty());
    a->Visit("count", &count, InRange{0, 100});
    a->Visit("big", &big);
    a->Visit("workers", &workers);
    a->Visit("verbose", &verbose);
    a->Visit("rate", &rate, Positive());
    a->VisitDegrees("max_heading_deg", &max_heading, InRange{0.0, 90.0});
    a->Visit("limit", &limit, NonNegative());
    a->Visit("seed", &seed);
    a->Visit("out", &out);
    a->VisitEnum("mode", &mode, kModeNames);
    a->Visit("even", &even, Satisfies{[](int v) { return v % 2 == 0; }, "an even number"});
    a->Visit("inner", &inner);
    a->Visit("stages", &stages);
    a->Visit("tags", &tags);
  }
  bool operator==(const Config&) const = default;
};

struct WithRequired {
  double duration_s = 0.0;
  std::string id;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("id", &id, Required());
    a->Visit("duration_s", &duration_s, Required(), Positive());
  }
};

/// Expects LoadYamlString<T>(text) to throw YamlError with exactly `message`.
template <typename T = Config>
void ExpectError(const std::string& text, const std::string& message) {
  try {
    LoadYamlString<T>(text, "cfg.yaml");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const YamlError& e) {
    EXPECT_EQ(std::string(e.what()), message) << "for:\n" << text;
  }
}

TEST(YamlFieldsTest, EmptyMappingKeepsEveryDefault) {
  EXPECT_EQ(LoadYamlString<Config>("{}"), Config{});
}

TEST(YamlFieldsTest, ReadsEveryMemberType) {
  const Config c = LoadYamlString<Config>(R"(
name: merge run
count: 42
big: 9000000000
workers: 8
verbose: true
rate: 2.5e-1
max_heading_deg: 45
limit: 3.5
seed: ~
out: /tmp/out dir
mode: exact
even: -4
inner:
  gain: 0.25
  steps: [3, 0, 7]
stages:
  - gain: 2
  - steps: []
tags: [a, "b c", '12']
)");
  EXPECT_EQ(c.name, "merge run");
  EXPECT_EQ(c.count, 42);
  EXPECT_EQ(c.big, 9000000000LL);
  EXPECT_EQ(c.workers, 8u);
  EXPECT_TRUE(c.verbose);
  EXPECT_EQ(c.rate, 0.25);
  EXPECT_DOUBLE_EQ(c.max_heading, std::numbers::pi / 4);
  EXPECT_EQ(c.limit, 3.5);
  EXPECT_FALSE(c.seed.has_value());
  EXPECT_EQ(c.out, fs::path("/tmp/out dir"));
  EXPECT_EQ(c.mode, Mode::kExact);
  EXPECT_EQ(c.even, -4);
  EXPECT_EQ(c.inner.gain, 0.25);
  EXPECT_EQ(c.inner.steps, (std::vector<int>{3, 0, 7}));
  ASSERT_EQ(c.stages.size(), 2u);
  EXPECT_EQ(c.stages[0].gain, 2.0);
  EXPECT_EQ(c.stages[0].steps, (std::vector<int>{1, 2}));  // default of the element
  EXPECT_EQ(c.stages[1].gain, 1.0);
  EXPECT_TRUE(c.stages[1].steps.empty());
  EXPECT_EQ(c.tags, (std::vector<std::string>{"a", "b c", "12"}));
}

TEST(YamlFieldsTest, AbsentKeysKeepTheirDefaultsPresentOnesOverride) {
  const Config c = LoadYamlString<Config>("count: 7\ninner:\n  gain: 3\n");
  Config expected;
  expected.count = 7;
  expected.inner.gain = 3;
  EXPECT_EQ(c, expected);
}

TEST(YamlFieldsTest, UnknownKeysAreRejectedWithTheirLine) {
  ExpectError("count: 1\nrat: 0.5\n",
              "cfg.yaml:2: key 'rat': expected one of the keys name, count, big, workers, "
              "verbose, rate, max_heading_deg, limit, seed, out, mode, even, inner, stages, "
              "tags, got an unknown key");
  ExpectError("inner:\n  gain: 1\n  gian: 2\n",
              "cfg.yaml:3: key 'inner.gian': expected one of the keys gain, steps, got an "
              "unknown key");
  ExpectError("stages:\n  - gain: 1\n  - {steps: [1], extra: 0}\n",
              "cfg.yaml:3: key 'stages[1].extra': expected one of the keys gain, steps, got an "
              "unknown key");
}

TEST(YamlFieldsTest, WrongTypesAreRejected) {
  ExpectError("\ncount: 1.5\n", "cfg.yaml:2: key 'count': expected an integer, got '1.5'");
  ExpectError("count: '3'\n", "cfg.yaml:1: key 'count': expected an integer, got string '3'");
  ExpectError("count: 99999999999\n",
              "cfg.yaml:1: key 'count': expected an integer, got '99999999999'");
  ExpectError("rate: \"0.5\"\n", "cfg.yaml:1: key 'rate': expected a number, got string '0.5'");
  ExpectError("rate: fast\n", "cfg.yaml:1: key 'rate': expected a number, got 'fast'");
  ExpectError("rate:\n", "cfg.yaml:1: key 'rate': expected a number, got null");
  ExpectError("rate: [1]\n", "cfg.yaml:1: key 'rate': expected a number, got a sequence");
  ExpectError("name: {a: 1}\n", "cfg.yaml:1: key 'name': expected a string, got a mapping");
  ExpectError("verbose: yes\n", "cfg.yaml:1: key 'verbose': expected true or false, got 'yes'");
  ExpectError("workers: -1\n",
              "cfg.yaml:1: key 'workers': expected a non-negative integer, got '-1'");
  ExpectError("inner: 3\n", "cfg.yaml:1: key 'inner': expected a mapping, got '3'");
  ExpectError("tags: x\n", "cfg.yaml:1: key 'tags': expected a sequence, got 'x'");
  ExpectError("mode: slow\n", "cfg.yaml:1: key 'mode': expected one of fast, exact, got 'slow'");
  ExpectError("inner:\n  steps: [1, x]\n",
              "cfg.yaml:2: key 'inner.steps[1]': expected an integer, got 'x'");
}

TEST(YamlFieldsTest, BadValuesAreRejected) {
  ExpectError("rate: -1\n", "cfg.yaml:1: key 'rate': expected a number > 0, got '-1'");
  ExpectError("rate: 0\n", "cfg.yaml:1: key 'rate': expected a number > 0, got '0'");
  ExpectError("count: 101\n", "cfg.yaml:1: key 'count': expected a number in [0, 100], got '101'");
  ExpectError("name: ''\n", "cfg.yaml:1: key 'name': expected a non-empty value, got string ''");
  ExpectError("limit: -0.5\n", "cfg.yaml:1: key 'limit': expected a number >= 0, got '-0.5'");
  ExpectError("even: 3\n", "cfg.yaml:1: key 'even': expected an even number, got '3'");
  ExpectError("max_heading_deg: 120\n",
              "cfg.yaml:1: key 'max_heading_deg': expected a number in [0, 90], got '120'");
  ExpectError("inner:\n  steps: [4, -2]\n",
              "cfg.yaml:2: key 'inner.steps[1]': expected a number >= 0, got '-2'");
  ExpectError("stages:\n  - gain: 1\n  - gain: -3\n",
              "cfg.yaml:3: key 'stages[1].gain': expected a number > 0, got '-3'");
}

TEST(YamlFieldsTest, RequiredKeysAndDuplicates) {
  ExpectError<WithRequired>("id: a\n",
                            "cfg.yaml:1: key 'duration_s': expected a value (the key is "
                            "required), got no such key");
  ExpectError<WithRequired>("id: a\nduration_s: -2\n",
                            "cfg.yaml:2: key 'duration_s': expected a number > 0, got '-2'");
  EXPECT_EQ(LoadYamlString<WithRequired>("id: a\nduration_s: 2\n").duration_s, 2.0);
  ExpectError("count: 1\nrate: 2\ncount: 3\n",
              "cfg.yaml:3: key 'count': expected each key once, got a duplicate (first on "
              "line 1)");
}

TEST(YamlFieldsTest, DocumentAndSyntaxErrors) {
  ExpectError("- 1\n- 2\n",
              "cfg.yaml:1: key '<document>': expected a mapping, got a sequence");
  try {
    LoadYamlString<Config>("count: 1\nrate: [1, 2\n", "cfg.yaml");
    ADD_FAILURE() << "syntax error not reported";
  } catch (const YamlError& e) {
    EXPECT_THAT(e.what(), ::testing::StartsWith("cfg.yaml:"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("invalid YAML"));
  }
  try {
    LoadYamlFile<Config>("/nonexistent/dir/cfg.yaml");
    ADD_FAILURE() << "missing file not reported";
  } catch (const YamlError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/nonexistent/dir/cfg.yaml: cannot open the file (missing or unreadable)");
    EXPECT_EQ(e.file(), "/nonexistent/dir/cfg.yaml");
  }
}

TEST(YamlFieldsTest, OptionalsAcceptNull) {
  Config c = LoadYamlString<Config>("limit: null\nseed: 11\n");
  EXPECT_FALSE(c.limit.has_value());
  EXPECT_EQ(c.seed, 11);
  c = LoadYamlString<Config>("seed: null\n");
  EXPECT_FALSE(c.seed.has_value());
}

TEST(YamlFieldsTest, FileLoadingRecordsTheLineOfEveryKey) {
  const fs::path file =
      fs::temp_directory_path() / ("merge_yaml_test_" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream out(file);
    out << "# comment\nname: x\ninner:\n  gain: 2\nstages:\n  - gain: 4\n";
  }
  Config c;
  YamlLocations where;
  LoadYamlFile(file, &c, &where);
  EXPECT_EQ(c.inner.gain, 2.0);
  EXPECT_EQ(where.file(), file.string());
  EXPECT_EQ(where.Line("name"), 2);
  EXPECT_EQ(where.Line("inner"), 3);
  EXPECT_EQ(where.Line("inner.gain"), 4);
  EXPECT_EQ(where.Line("stages[0].gain"), 6);
  EXPECT_EQ(where.Line("count"), 0);
  try {
    where.Fail("inner.gain", "a gain below 1", "'2'");
    ADD_FAILURE();
  } catch (const YamlError& e) {
    EXPECT_EQ(std::string(e.what()),
              file.string() + ":4: key 'inner.gain': expected a gain below 1, got '2'");
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.key(), "inner.gain");
  }
  fs::remove(file);
}

TEST(YamlFieldsTest, SavedYamlReadsBackEqual) {
  Config c;
  c.name = "null";  // must stay a string
  c.count = 17;
  c.big = -5;
  c.workers = 3;
  c.verbose = true;
  c.rate = 0.1 + 0.2;  // needs 17 digits
  c.max_heading = DegreesToRadians(12.5);
  c.limit = 1e-9;
  c.seed = std::nullopt;
  c.out = "a/b";
  c.mode = Mode::kExact;
  c.even = 8;
  c.inner.steps = {};
  c.stages = {Inner{3.0, {1}}, Inner{}};
  c.tags = {"x", "true", ""};
  const std::string text = SaveYamlString(c);
  EXPECT_THAT(text, ::testing::HasSubstr("max_heading_deg: 12.5\n"));
  EXPECT_THAT(text, ::testing::HasSubstr("seed: ~\n"));
  EXPECT_EQ(LoadYamlString<Config>(text), c) << text;
}

TEST(YamlFieldsTest, FormatDegreesGivesBackTheDecimalText) {
  // Every heading with up to three decimals in [-360, 360] comes back as the same text.
  for (int milli = -360000; milli <= 360000; milli += 7) {
    const double degrees = milli / 1000.0;
    EXPECT_EQ(FormatDegrees(DegreesToRadians(degrees)), FormatDouble(degrees)) << degrees;
  }
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> any(-720.0, 720.0);
  for (int i = 0; i < 20000; ++i) {
    const double radians = DegreesToRadians(any(rng));
    const std::string text = FormatDegrees(radians);
    EXPECT_EQ(DegreesToRadians(std::stod(text)), radians) << text;
  }
  EXPECT_EQ(FormatDegrees(std::numbers::pi), "180");
  EXPECT_EQ(FormatDouble(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(FormatDouble(300000.0), "300000");
  EXPECT_EQ(FormatDouble(-0.000125), "-0.000125");
  EXPECT_EQ(FormatDouble(1e-9), "1e-09");
  EXPECT_EQ(FormatDouble(2.5e20), "2.5e+20");
  EXPECT_EQ(FormatDouble(0.0), "0");
}

}  // namespace
}  // namespace merge::yaml
