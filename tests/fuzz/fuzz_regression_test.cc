// Replays, in every build (no fuzzer needed), the inputs of the fuzz targets through the same
// parse functions the libFuzzer targets run (tests/fuzz/fuzz_inputs.h):
//   tests/fuzz/corpus/<target>/       the seeds: valid inputs made from the shipped files
//                                     (scripts/make_fuzz_corpus.py); each must be accepted.
//   tests/fuzz/regressions/<target>/  inputs that once crashed a fuzz target or broke one of its
//                                     invariants; named accepted_* or rejected_*, which each
//                                     must still be (a rejection with the documented error type,
//                                     its message naming the input). regressions/README.md lists
//                                     what each one found.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <typeinfo>
#include <vector>

#include "tests/fuzz/fuzz_inputs.h"

namespace merge::fuzz {
namespace {

namespace fs = std::filesystem;

const fs::path kFuzzDir = fs::path(MERGE_SOURCE_DIR) / "tests" / "fuzz";

std::vector<fs::path> FilesIn(const fs::path& folder) {
  std::vector<fs::path> files;
  if (!fs::is_directory(folder)) return files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string ReadBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Runs the target on `file`; fails the test (instead of escaping) on an unexpected exception.
std::optional<Outcome> RunTarget(const FuzzTarget& target, const fs::path& file) {
  const std::string data = ReadBytes(file);
  try {
    return target.parse(data);
  } catch (const FuzzInvariantError& e) {
    ADD_FAILURE() << file << ": broken invariant: " << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << file << ": unexpected exception " << typeid(e).name() << ": " << e.what();
  } catch (...) {
    ADD_FAILURE() << file << ": unexpected exception of a non-std type";
  }
  return std::nullopt;
}

class FuzzRegressionTest : public ::testing::TestWithParam<FuzzTarget> {};

TEST_P(FuzzRegressionTest, EverySeedIsAccepted) {
  const std::vector<fs::path> seeds = FilesIn(kFuzzDir / "corpus" / GetParam().name);
  ASSERT_FALSE(seeds.empty()) << "no seeds in tests/fuzz/corpus/" << GetParam().name;
  for (const fs::path& seed : seeds) {
    const std::optional<Outcome> outcome = RunTarget(GetParam(), seed);
    if (outcome) {
      EXPECT_TRUE(outcome->accepted) << seed << ": " << outcome->error;
    }
  }
}

TEST_P(FuzzRegressionTest, EveryRegressionInputKeepsItsOutcome) {
  for (const fs::path& input : FilesIn(kFuzzDir / "regressions" / GetParam().name)) {
    const std::string name = input.filename().string();
    const bool expect_accepted = name.starts_with("accepted_");
    ASSERT_TRUE(expect_accepted || name.starts_with("rejected_"))
        << input << ": a regression input is named accepted_* or rejected_*";
    const std::optional<Outcome> outcome = RunTarget(GetParam(), input);
    if (!outcome) continue;
    EXPECT_EQ(outcome->accepted, expect_accepted) << input << ": " << outcome->error;
    if (!outcome->accepted) {
      EXPECT_FALSE(outcome->error.empty()) << input;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzRegressionTest, ::testing::ValuesIn(FuzzTargets().begin(),
                                                                          FuzzTargets().end()),
                         [](const ::testing::TestParamInfo<FuzzTarget>& info) {
                           return std::string(info.param.name);
                         });

TEST(FuzzInputsTest, SectionsSplitAtSeparatorLines) {
  const auto sections = SplitSections("a,b\n1,2\n===\nc\n3\n===\nd\n4\n");
  EXPECT_EQ(sections[0], "a,b\n1,2\n");
  EXPECT_EQ(sections[1], "c\n3\n");
  EXPECT_EQ(sections[2], "d\n4\n");
  const auto one = SplitSections("only\n");
  EXPECT_EQ(one[0], "only\n");
  EXPECT_TRUE(one[1].empty());
  EXPECT_TRUE(one[2].empty());
  // A fourth section stays part of the third file.
  EXPECT_EQ(SplitSections("a\n===\nb\n===\nc\n===\nd")[2], "c\n===\nd");
}

TEST(FuzzInputsTest, ADocumentedRejectionIsAnOutcomeAndNamesTheInput) {
  const Outcome outcome = ParseRecordingMetaInput("recordingId,locationId\n1,2\n");
  EXPECT_FALSE(outcome.accepted);
  EXPECT_NE(outcome.error.find("fuzz_recordingMeta.csv"), std::string::npos) << outcome.error;
  EXPECT_NE(outcome.error.find("frameRate"), std::string::npos) << outcome.error;
}

// The API side of the exid_tracks finding (regressions/exid_tracks/rejected_frame*): a recording
// assembled in code is refused, instead of an int overflow or an 8 GB frame index, when its
// frames span more than kMaxFrame + 1 frames.
TEST(FuzzFindingsTest, RecordingRefusesAFrameSpanBeyondTheFrameIndexLimit) {
  auto make = [](int first_frame, int last_frame) {
    std::vector<TrackMeta> tracks(2);
    TrackColumns rows;
    for (int t = 0; t < 2; ++t) {
      const int frame = t == 0 ? first_frame : last_frame;
      tracks[t] = TrackMeta{t, frame, frame, 1, 2.0, 4.5, "car"};
      TrackRow row;
      row.track_id = t;
      row.frame = frame;
      rows.AppendRow(row);
    }
    return Recording(RecordingMeta{}, tracks, std::move(rows));
  };
  EXPECT_EQ(make(0, kMaxFrame).last_frame(), kMaxFrame);
  EXPECT_THROW(make(0, kMaxFrame + 1), std::invalid_argument);
  EXPECT_THROW(make(std::numeric_limits<int>::min(), std::numeric_limits<int>::max()),
               std::invalid_argument);
}

}  // namespace
}  // namespace merge::fuzz
