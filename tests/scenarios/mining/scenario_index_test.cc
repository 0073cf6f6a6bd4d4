// The scenario index (index.csv) reader and the filter expressions over its columns: columns by
// name, line numbers, every error naming the file and line; the filter's grammar, precedence,
// numeric / text / empty-cell semantics, and errors at the position of the problem.
#include "scenarios/mining/scenario_index.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "utilities/yaml_fields.h"

namespace merge {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("merge_scenario_index_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path WriteFile(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::binary) << text;
  return file;
}

// Columns in an unusual order, one the miner may add later (tier), a missing value (empty cell).
const char* const kIndex =
    "recording,scenario,tier,location,file,density_veh_per_km,front_gap_m,truck_bounds_gap,"
    "ego_class\n"
    "1,r01_t1,easy,2,scenarios/r01_t1.yaml,25.5,12,false,car\n"
    "\n"
    "1,r01_t2,hard,2.0,scenarios/r01_t2.yaml,10,,true,truck\r\n"
    "07,r07_t3,hard,3,/abs/r07_t3.yaml,30,4.5,True,car\n"
    "7,r07_t4,medium,3,r07_t4.yaml,-1e1,8,FALSE,car\n";

ScenarioIndex TestIndex(const std::string& name = "index") {
  return ReadScenarioIndex(WriteFile(TempDir(name) / "index.csv", kIndex));
}

// The scenario names of the rows `filter` selects.
std::vector<std::string> Selected(const ScenarioIndex& index, const std::string& filter) {
  std::vector<std::string> names;
  for (const std::size_t row : ScenarioFilter::Parse(filter).Select(index)) {
    names.push_back(index.Cell(index.rows[row], "scenario"));
  }
  return names;
}

using Names = std::vector<std::string>;

// ---- Reading ------------------------------------------------------------------------------------

TEST(ScenarioIndexTest, ReadsColumnsByNameWithLineNumbers) {
  const ScenarioIndex index = TestIndex();
  ASSERT_EQ(index.columns.size(), 9u);
  EXPECT_EQ(index.columns[1], "scenario");
  EXPECT_EQ(index.Column("file"), 4u);
  EXPECT_FALSE(index.Column("no_such_column").has_value());
  ASSERT_EQ(index.rows.size(), 4u);
  // The empty line 3 is skipped; the '\r' of line 4 is not part of the last cell.
  EXPECT_EQ(index.rows[0].line, 2);
  EXPECT_EQ(index.rows[1].line, 4);
  EXPECT_EQ(index.rows[3].line, 6);
  EXPECT_EQ(index.Cell(index.rows[1], "ego_class"), "truck");
  EXPECT_EQ(index.Cell(index.rows[1], "front_gap_m"), "");
  EXPECT_THROW(index.Cell(index.rows[0], "nope"), std::out_of_range);
  // `file` is relative to the index's folder unless absolute.
  EXPECT_EQ(index.ScenarioFile(index.rows[0]), index.file.parent_path() / "scenarios/r01_t1.yaml");
  EXPECT_EQ(index.ScenarioFile(index.rows[2]), fs::path("/abs/r07_t3.yaml"));
  EXPECT_EQ(index.ColumnList().rfind("recording, scenario, tier,", 0), 0u);
}

TEST(ScenarioIndexTest, TrimsSpacesAroundCells) {
  const fs::path file =
      WriteFile(TempDir("trim") / "index.csv", "scenario , file,  speed\n  a , a.yaml ,\t30 \n");
  const ScenarioIndex index = ReadScenarioIndex(file);
  EXPECT_EQ(index.columns, (Names{"scenario", "file", "speed"}));
  EXPECT_EQ(index.rows[0].cells, (Names{"a", "a.yaml", "30"}));
}

// what() of the error ReadScenarioIndex throws for `text`, as index.csv.
std::string ReadError(const std::string& name, const std::string& text) {
  const fs::path file = WriteFile(TempDir(name) / "index.csv", text);
  try {
    ReadScenarioIndex(file);
  } catch (const yaml::YamlError& error) {
    return error.what();
  }
  ADD_FAILURE() << "accepted: " << text;
  return "";
}

TEST(ScenarioIndexTest, ErrorsNameTheFileAndLine) {
  const std::string wrong_fields =
      ReadError("wrong_fields", "scenario,file,x\na,a.yaml,1\nb,b.yaml\n");
  EXPECT_NE(wrong_fields.find("index.csv:3: expected 3 fields"), std::string::npos) << wrong_fields;
  EXPECT_NE(wrong_fields.find("got 2"), std::string::npos) << wrong_fields;

  const std::string too_many = ReadError("too_many", "scenario,file\n\na,a.yaml,extra\n");
  EXPECT_NE(too_many.find("index.csv:3: expected 2 fields"), std::string::npos) << too_many;

  const std::string no_scenario = ReadError("no_scenario", "name,file\na,a.yaml\n");
  EXPECT_NE(no_scenario.find("index.csv:1: header: expected a column 'scenario', got the columns "
                             "name, file"),
            std::string::npos)
      << no_scenario;

  const std::string no_file = ReadError("no_file", "scenario,path\na,a.yaml\n");
  EXPECT_NE(no_file.find("index.csv:1: header: expected a column 'file'"), std::string::npos)
      << no_file;

  const std::string duplicate_column =
      ReadError("duplicate_column", "\nscenario,file,x,x\na,a.yaml,1,2\n");
  EXPECT_NE(duplicate_column.find("index.csv:2: header: expected each column name once, got 'x' "
                                  "as columns 3 and 4"),
            std::string::npos)
      << duplicate_column;

  const std::string empty_name = ReadError("empty_name", "scenario,,file\n");
  EXPECT_NE(empty_name.find("index.csv:1: header: expected a name for column 2"), std::string::npos)
      << empty_name;

  const std::string duplicate_scenario =
      ReadError("duplicate_scenario", "scenario,file\na,a.yaml\nb,b.yaml\na,c.yaml\n");
  EXPECT_NE(duplicate_scenario.find("index.csv:4: column 'scenario': expected a unique scenario "
                                    "name, got 'a' again (first on line 2)"),
            std::string::npos)
      << duplicate_scenario;

  const std::string empty_cell = ReadError("empty_cell", "scenario,file\na,\n");
  EXPECT_NE(empty_cell.find("index.csv:2: column 'file': expected a scenario file, got an empty "
                            "cell"),
            std::string::npos)
      << empty_cell;

  const std::string empty = ReadError("empty", "\n\n");
  EXPECT_NE(empty.find("index.csv: expected a header line"), std::string::npos) << empty;
}

TEST(ScenarioIndexTest, MissingFileIsAnErrorNamingIt) {
  const fs::path missing = TempDir("missing") / "no_index.csv";
  try {
    ReadScenarioIndex(missing);
    FAIL() << "accepted a missing file";
  } catch (const yaml::YamlError& error) {
    EXPECT_EQ(std::string(error.what()),
              missing.string() + ": cannot open the file (missing or unreadable)");
  }
  EXPECT_THROW(ReadScenarioIndex(missing.parent_path()), yaml::YamlError);
}

// ---- Filter semantics ---------------------------------------------------------------------------

TEST(ScenarioFilterTest, ComparesNumbersNumericallyAndTextAsText) {
  const ScenarioIndex index = TestIndex();
  // "2" and "2.0" are the same number; "07" and "7" too.
  EXPECT_EQ(Selected(index, "location == 2"), (Names{"r01_t1", "r01_t2"}));
  EXPECT_EQ(Selected(index, "recording == 7"), (Names{"r07_t3", "r07_t4"}));
  EXPECT_EQ(Selected(index, "density_veh_per_km > 20"), (Names{"r01_t1", "r07_t3"}));
  EXPECT_EQ(Selected(index, "density_veh_per_km >= 25.5"), (Names{"r01_t1", "r07_t3"}));
  EXPECT_EQ(Selected(index, "density_veh_per_km < -9.5"), (Names{"r07_t4"}));
  EXPECT_EQ(Selected(index, "density_veh_per_km <= 1e1"), (Names{"r01_t2", "r07_t4"}));
  EXPECT_EQ(Selected(index, "-10 == density_veh_per_km"), (Names{"r07_t4"}));
  EXPECT_EQ(Selected(index, "location != 3"), (Names{"r01_t1", "r01_t2"}));
  // A quoted literal is text: "07" matches the cell 07 only.
  EXPECT_EQ(Selected(index, "recording == \"07\""), (Names{"r07_t3"}));
  EXPECT_EQ(Selected(index, "tier == \"hard\""), (Names{"r01_t2", "r07_t3"}));
  EXPECT_EQ(Selected(index, "tier == 'hard'"), (Names{"r01_t2", "r07_t3"}));
  EXPECT_EQ(Selected(index, "'medium' == tier"), (Names{"r07_t4"}));
  EXPECT_EQ(Selected(index, "ego_class != 'car'"), (Names{"r01_t2"}));
  // Text comparison is exact.
  EXPECT_EQ(Selected(index, "tier == 'Hard'"), Names{});
  // Two columns.
  EXPECT_EQ(Selected(index, "front_gap_m < density_veh_per_km"), (Names{"r01_t1", "r07_t3"}));
}

TEST(ScenarioFilterTest, TrueAndFalseIgnoreCase) {
  const ScenarioIndex index = TestIndex();
  EXPECT_EQ(Selected(index, "truck_bounds_gap == true"), (Names{"r01_t2", "r07_t3"}));
  EXPECT_EQ(Selected(index, "truck_bounds_gap == false"), (Names{"r01_t1", "r07_t4"}));
  EXPECT_EQ(Selected(index, "not truck_bounds_gap == true"), (Names{"r01_t1", "r07_t4"}));
  EXPECT_EQ(Selected(index, "truck_bounds_gap != false"), (Names{"r01_t2", "r07_t3"}));
}

TEST(ScenarioFilterTest, EmptyCellsEqualOnlyTheEmptyString) {
  const ScenarioIndex index = TestIndex();
  // r01_t2 has no front gap: every ordering and == with a value is false, != is not ==.
  EXPECT_EQ(Selected(index, "front_gap_m < 100"), (Names{"r01_t1", "r07_t3", "r07_t4"}));
  EXPECT_EQ(Selected(index, "front_gap_m >= 0"), (Names{"r01_t1", "r07_t3", "r07_t4"}));
  EXPECT_EQ(Selected(index, "front_gap_m == 12"), (Names{"r01_t1"}));
  EXPECT_EQ(Selected(index, "front_gap_m != 12"), (Names{"r01_t2", "r07_t3", "r07_t4"}));
  EXPECT_EQ(Selected(index, "not front_gap_m < 100"), (Names{"r01_t2"}));
  EXPECT_EQ(Selected(index, "front_gap_m == ''"), (Names{"r01_t2"}));
  EXPECT_EQ(Selected(index, "front_gap_m != \"\""), (Names{"r01_t1", "r07_t3", "r07_t4"}));
}

TEST(ScenarioFilterTest, NotBindsTighterThanAndWhichBindsTighterThanOr) {
  const ScenarioIndex index = TestIndex();
  // ((location == 2) and (tier == 'easy')) or (recording == 7 and front_gap_m < 5)
  EXPECT_EQ(
      Selected(index, "location == 2 and tier == 'easy' or recording == 7 and front_gap_m < 5"),
      (Names{"r01_t1", "r07_t3"}));
  EXPECT_EQ(Selected(index, "location == 2 and (tier == 'easy' or tier == 'hard')"),
            (Names{"r01_t1", "r01_t2"}));
  EXPECT_EQ(
      Selected(index, "(tier == \"hard\" or front_gap_m < 10) and not truck_bounds_gap == true"),
      (Names{"r07_t4"}));
  EXPECT_EQ(Selected(index, "not location == 2 and tier == 'hard'"), (Names{"r07_t3"}));
  EXPECT_EQ(Selected(index, "not (location == 2 and tier == 'hard')"),
            (Names{"r01_t1", "r07_t3", "r07_t4"}));
  EXPECT_EQ(Selected(index, "not not location == 3"), (Names{"r07_t3", "r07_t4"}));
  EXPECT_EQ(Selected(index, "((location == 3))and(tier=='hard')"), (Names{"r07_t3"}));
  EXPECT_EQ(Selected(index, "location == 9 or location == 2 or location == 8"),
            (Names{"r01_t1", "r01_t2"}));
}

TEST(ScenarioFilterTest, DefaultFilterMatchesEveryRow) {
  const ScenarioIndex index = TestIndex();
  const ScenarioFilter all;
  EXPECT_TRUE(all.empty());
  EXPECT_EQ(all.Select(index).size(), index.rows.size());
}

TEST(ScenarioFilterTest, ListsItsColumnsInOrderOfUse) {
  const ScenarioFilter filter = ScenarioFilter::Parse("(b == 1 or a < 2) and not b != c and 3 > a");
  EXPECT_EQ(filter.Columns(), (Names{"b", "a", "c"}));
  EXPECT_EQ(filter.text(), "(b == 1 or a < 2) and not b != c and 3 > a");
}

// ---- Filter errors ------------------------------------------------------------------------------

// The FilterError Parse throws for `text`.
FilterError ParseError(const std::string& text) {
  try {
    ScenarioFilter::Parse(text);
  } catch (const FilterError& error) {
    return error;
  }
  ADD_FAILURE() << "parsed: " << text;
  return FilterError(0, "");
}

TEST(ScenarioFilterTest, ParseErrorsGiveThePositionOfTheProblem) {
  struct Case {
    std::string text;
    std::size_t column;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"", 1, "expected a comparison such as 'location == 2', got an empty filter"},
      {"   ", 4, "got an empty filter"},
      {"location = 2", 10, "expected '==' to compare, got a single '='"},
      {"location == 2 && tier == 'a'", 15, "or one of the words and, or, not, got '&'"},
      {"!(location == 2)", 1, "got '!'"},
      {"location ==", 12,
       "expected a column, a number, a string, true or false after '==', got "
       "the end of the filter"},
      {"location 2", 10, "expected a comparison (==, !=, <, <=, >, >=) after 'location', got '2'"},
      {"truck_bounds_gap", 17, "after 'truck_bounds_gap', got the end of the filter"},
      {"location == 2 tier == 'a'", 15,
       "expected 'and', 'or' or the end of the filter, got 'tier'"},
      {"location == 2)", 14, "a ')' that closes no '('"},
      {"(location == 2 or x == 1", 25, "expected ')' to close the '(' at column 1, got the end"},
      {"location == 2 and", 18,
       "expected a column, a number, a string, true or false, got the end"},
      {"and location == 2", 1, "got 'and'"},
      {"tier == 'hard", 9, "expected a closing ' for the string opened here"},
      {"tier < 'hard'", 8, "'<' compares numbers, got the string 'hard'"},
      {"true >= truck_bounds_gap", 1, "'>=' compares numbers, got true"},
      {"gap > 2x", 7, "expected a number, got '2x'"},
      {"gap > 1.2.3", 7, "expected a number, got '1.2.3'"},
      {"gap > 1e", 7, "expected a number, got '1e'"},
      {"gap > 1e999", 7, "expected a finite number, got '1e999'"},
      {"gap > 5 ; x", 9, "got ';'"},
      {"a == 1 AND b == 2", 8, "got 'AND'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const FilterError error = ParseError(c.text);
    EXPECT_EQ(error.column(), c.column) << error.what();
    EXPECT_NE(error.message().find(c.message), std::string::npos) << error.what();
    EXPECT_EQ(std::string(error.what()).rfind("column " + std::to_string(c.column) + ": ", 0), 0u)
        << error.what();
  }
}

TEST(ScenarioFilterTest, DeepNestingIsAnErrorNotAStackOverflow) {
  const FilterError parens = ParseError(std::string(100000, '(') + "a == 1");
  EXPECT_NE(parens.message().find("nested parentheses"), std::string::npos) << parens.what();
  std::string nots;
  for (int i = 0; i < 5000; ++i) nots += "not ";
  const FilterError not_chain = ParseError(nots + "a == 1");
  EXPECT_NE(not_chain.message().find("nested"), std::string::npos) << not_chain.what();
  // A long flat chain is fine.
  std::string chain = "location == 0";
  for (int i = 1; i < 20000; ++i) chain += " or location == " + std::to_string(i);
  EXPECT_EQ(Selected(TestIndex(), chain).size(), 4u);
}

TEST(ScenarioFilterTest, UnknownColumnIsNamedWithTheAvailableOnes) {
  const ScenarioIndex index = TestIndex();
  const ScenarioFilter filter = ScenarioFilter::Parse("location == 2 and densty > 20 or nope == 1");
  try {
    filter.Validate(index);
    FAIL() << "accepted an unknown column";
  } catch (const FilterError& error) {
    EXPECT_EQ(error.column(), 19u);
    EXPECT_EQ(error.message(),
              "unknown column 'densty' (the columns of index.csv: recording, scenario, tier, "
              "location, file, density_veh_per_km, front_gap_m, truck_bounds_gap, ego_class)");
  }
  EXPECT_THROW(filter.Select(index), FilterError);
}

TEST(ScenarioFilterTest, OrderingOnTextIsAnErrorNamingTheRow) {
  const ScenarioIndex index = TestIndex();
  const ScenarioFilter filter = ScenarioFilter::Parse("location == 3 and ego_class > 1");
  try {
    filter.Select(index);
    FAIL() << "compared 'car' > 1";
  } catch (const FilterError& error) {
    EXPECT_EQ(error.column(), 19u);
    EXPECT_NE(error.message().find("'>' compares numbers, got 'car' in column 'ego_class' at " +
                                   index.file.string() + ":5"),
              std::string::npos)
        << error.what();
  }
  // Rows the `and` rules out first are not evaluated; == on text is fine.
  EXPECT_EQ(Selected(index, "location == 9 and ego_class > 1"), Names{});
  EXPECT_EQ(Selected(index, "ego_class == 1"), Names{});
}

}  // namespace
}  // namespace merge
