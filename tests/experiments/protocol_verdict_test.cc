// The verdict across traffic protocols (experiments/protocol_verdict.h): Kendall's tau-b on known
// rankings, the leaderboard by ego failure over the scenarios every protocol ran, the bootstrap
// interval of the rank agreement, and the headline: best realism, a tie to reacting traffic.
#include "experiments/protocol_verdict.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace merge {
namespace {

TEST(KendallTauTest, KnownValues) {
  EXPECT_DOUBLE_EQ(KendallTauB({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0);
  EXPECT_DOUBLE_EQ(KendallTauB({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  // One swapped pair of six: (5 - 1) / 6.
  EXPECT_NEAR(KendallTauB({1, 2, 3, 4}, {1, 3, 2, 4}), 4.0 / 6.0, 1e-12);
  // Ties in x: pairs untied in x 5, in y 6; concordant 5 -> 5 / sqrt(30).
  EXPECT_NEAR(KendallTauB({1, 1, 2, 3}, {1, 2, 3, 4}), 5.0 / std::sqrt(30.0), 1e-12);
  EXPECT_TRUE(std::isnan(KendallTauB({1, 1, 1}, {1, 2, 3})));
  EXPECT_TRUE(std::isnan(KendallTauB({1}, {2})));
  EXPECT_THROW(KendallTauB({1, 2}, {1}), std::invalid_argument);
}

// prefix + number (GCC 12 warns, wrongly, of an overlapping copy in "s" + std::to_string(i)).
std::string Name(const char* prefix, std::size_t number) {
  std::string name = prefix;
  name += std::to_string(number);
  return name;
}

// A runs table of `failures[v][s]` ego failures out of 2 runs per variant v and scenario s.
RunsTable Runs(const std::vector<std::vector<int>>& failures, const std::string& traffic,
               int scenarios_from = 0) {
  RunsTable runs;
  runs.header = {"scenario",    "variant",           "type",   "run", "success",
                 "ego_failure", "excused_collision", "traffic"};
  for (int run = 0; run < 2; ++run) {
    runs.rows.push_back(
        {Name("s", scenarios_from), "human", "human", std::to_string(run), "1", "0", "0", traffic});
  }
  for (std::size_t v = 0; v < failures.size(); ++v) {
    for (std::size_t s = 0; s < failures[v].size(); ++s) {
      for (int run = 0; run < 2; ++run) {
        const bool failed = run < failures[v][s];
        runs.rows.push_back({Name("s", s + scenarios_from), Name("p", v), "t", std::to_string(run),
                             failed ? "0" : "1", failed ? "1" : "0", "0", traffic});
      }
    }
  }
  return runs;
}

TEST(ProtocolVerdictTest, RanksByEgoFailureAndMeasuresTheAgreement) {
  // Three planners over 20 scenarios: p0 fails least, p2 most, in both protocols; in the second
  // p1 and p2 swap.
  const auto make = [](int a, int b, int c) {
    return std::vector<std::vector<int>>{std::vector<int>(20, a), std::vector<int>(20, b),
                                         std::vector<int>(20, c)};
  };
  std::vector<ProtocolInput> protocols(3);
  protocols[0] = {"replay", Runs(make(0, 1, 2), "replay"), 0.710, "replay"};
  protocols[1] = {"hybrid", Runs(make(0, 1, 2), "hybrid"), 0.7101, "hybrid"};
  protocols[2] = {"reactive", Runs(make(0, 2, 1), "reactive"), 0.679, "reactive"};
  const ProtocolVerdict verdict = JudgeProtocols(protocols);
  EXPECT_EQ(verdict.scenarios, 20);
  const std::vector<ProtocolStanding>& replay = verdict.standings.at("replay");
  ASSERT_EQ(replay.size(), 3u);  // the human is not ranked
  EXPECT_EQ(replay[0].variant, "p0");
  EXPECT_EQ(replay[0].rank, 1);
  EXPECT_DOUBLE_EQ(replay[0].ego_failure, 0.0);
  EXPECT_EQ(replay[2].variant, "p2");
  EXPECT_DOUBLE_EQ(replay[2].ego_failure, 1.0);
  EXPECT_EQ(replay[1].runs, 40);
  EXPECT_EQ(replay[1].scenarios, 20);
  EXPECT_DOUBLE_EQ(replay[1].success, 0.5);
  EXPECT_LT(replay[1].success_ci.low, 0.5);
  EXPECT_GT(replay[1].success_ci.high, 0.5);
  ASSERT_EQ(verdict.agreements.size(), 3u);
  EXPECT_EQ(verdict.agreements[0].a, "replay");
  EXPECT_EQ(verdict.agreements[0].b, "hybrid");
  EXPECT_DOUBLE_EQ(verdict.agreements[0].tau, 1.0);
  EXPECT_NEAR(verdict.agreements[1].tau, 1.0 / 3.0, 1e-12);  // replay - reactive
  // Nothing excused here: success ranks as ego failure does.
  EXPECT_NEAR(verdict.agreements[1].tau_success, 1.0 / 3.0, 1e-12);
  // Identical scenarios: every resample gives the same rates, so the interval is the point.
  EXPECT_DOUBLE_EQ(verdict.agreements[1].ci.low, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(verdict.agreements[1].ci.high, 1.0 / 3.0);
  // Replay and hybrid tie within 0.001: the traffic that reacts is the headline.
  EXPECT_EQ(verdict.headline, "hybrid");
  EXPECT_NE(verdict.headline_reason.find("ties"), std::string::npos);

  protocols[2].realism_meta = 0.75;
  EXPECT_EQ(JudgeProtocols(protocols).headline, "reactive");
  for (ProtocolInput& protocol : protocols) protocol.realism_meta.reset();
  EXPECT_EQ(JudgeProtocols(protocols).headline, "");
}

// Replay's excused collisions count against success but not as ego failures: the two rankings
// part where the log runs into a planner.
TEST(ProtocolVerdictTest, ExcusedCollisionsSeparateEgoFailureFromSuccess) {
  std::vector<ProtocolInput> protocols(2);
  protocols[0] = {"replay", Runs({{0, 0}, {1, 1}, {1, 2}}, "replay"), std::nullopt, "replay"};
  protocols[1] = {"hybrid", Runs({{0, 0}, {1, 1}, {1, 2}}, "hybrid"), std::nullopt, "hybrid"};
  // In replay p0 is run into from behind in every run: no success, no ego failure.
  for (auto& row : protocols[0].runs.rows) {
    if (row[1] == "p0") {
      row[4] = "0";
      row[6] = "1";
    }
  }
  const ProtocolVerdict verdict = JudgeProtocols(protocols);
  EXPECT_DOUBLE_EQ(verdict.agreements[0].tau, 1.0);
  // Unsuccessful shares: replay 1, 0.5, 0.75, hybrid 0, 0.5, 0.75: p0 last instead of first.
  EXPECT_NEAR(verdict.agreements[0].tau_success, -1.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(verdict.standings.at("replay")[0].excused, 1.0);
  EXPECT_DOUBLE_EQ(verdict.standings.at("replay")[0].success, 0.0);
}

TEST(ProtocolVerdictTest, TheIntervalWidensWhenScenariosDisagree) {
  // p0 and p1 swap places from scenario to scenario: the point agreement is perfect, the
  // resampled one is not.
  std::vector<std::vector<int>> a(3, std::vector<int>(30)), b(3, std::vector<int>(30));
  for (int s = 0; s < 30; ++s) {
    a[0][s] = s % 2;
    a[1][s] = (s + 1) % 2 + (s % 3 == 0);
    a[2][s] = 2;
    b = a;
  }
  std::vector<ProtocolInput> protocols(2);
  protocols[0] = {"replay", Runs(a, "replay"), std::nullopt, "replay"};
  protocols[1] = {"hybrid", Runs(b, "hybrid"), std::nullopt, "hybrid"};
  const ProtocolVerdict verdict = JudgeProtocols(protocols);
  ASSERT_EQ(verdict.agreements.size(), 1u);
  EXPECT_DOUBLE_EQ(verdict.agreements[0].tau, 1.0);
  EXPECT_DOUBLE_EQ(verdict.agreements[0].ci.high, 1.0);
  EXPECT_LE(verdict.agreements[0].ci.low, 1.0);
  EXPECT_GE(verdict.agreements[0].ci.low, -1.0);
}

TEST(ProtocolVerdictTest, OnlyCommonScenariosCountAndBadInputIsAnError) {
  std::vector<ProtocolInput> protocols(2);
  protocols[0] = {"replay", Runs({{0, 0, 2}, {2, 2, 2}}, "replay"), std::nullopt, "replay"};
  // The second protocol ran s1..s3: s1 and s2 are common.
  protocols[1] = {"hybrid", Runs({{0, 2, 0}, {2, 2, 2}}, "hybrid", 1), std::nullopt, "hybrid"};
  const ProtocolVerdict verdict = JudgeProtocols(protocols);
  EXPECT_EQ(verdict.scenarios, 2);
  EXPECT_DOUBLE_EQ(verdict.standings.at("replay")[0].ego_failure, 0.5);  // s1: 0, s2: 2 of 4
  EXPECT_DOUBLE_EQ(verdict.standings.at("hybrid")[0].ego_failure, 0.5);  // s1: 0, s2: 2

  EXPECT_THROW(JudgeProtocols({protocols[0]}), std::invalid_argument);
  ProtocolInput old = protocols[1];
  old.runs.header[5] = "something_else";  // results from before ego_failure existed
  try {
    JudgeProtocols({protocols[0], old});
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("ego_failure"), std::string::npos);
  }
  ProtocolInput elsewhere = protocols[1];
  for (auto& row : elsewhere.runs.rows) row[0] = "x" + row[0];
  EXPECT_THROW(JudgeProtocols({protocols[0], elsewhere}), std::invalid_argument);
}

TEST(ProtocolVerdictTest, WritesTheVerdictAndReadsRealism) {
  const auto dir = std::filesystem::temp_directory_path() / "merge_protocol_verdict_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    std::ofstream realism(dir / "realism.csv");
    realism << "variant,traffic,meta\nrecorded log (reference),log,0.710\nhuman,hybrid,0.705\n";
  }
  EXPECT_DOUBLE_EQ(ReadRealismMeta(dir / "realism.csv"), 0.705);
  {
    std::ofstream only_reference(dir / "bad.csv");
    only_reference << "variant,traffic,meta\nrecorded log (reference),log,0.710\n";
  }
  EXPECT_THROW(ReadRealismMeta(dir / "bad.csv"), std::runtime_error);

  std::vector<ProtocolInput> protocols(2);
  protocols[0] = {"replay", Runs({{0, 0}, {2, 1}}, "replay"), 0.71, "replay"};
  protocols[1] = {"hybrid", Runs({{0, 1}, {1, 2}}, "hybrid"), 0.705, "hybrid"};
  WriteVerdict(JudgeProtocols(protocols), dir / "out");
  std::ifstream in(dir / "out" / "verdict.md");
  std::stringstream md;
  md << in.rdbuf();
  EXPECT_NE(md.str().find("**Headline protocol: replay**"), std::string::npos) << md.str();
  EXPECT_NE(md.str().find("| 1 | p0 | 2 | 4 | 0.0 % ["), std::string::npos) << md.str();
  EXPECT_NE(md.str().find("| replay – hybrid | 2 | +1.00 ["), std::string::npos) << md.str();
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "verdict.csv"));
}

}  // namespace
}  // namespace merge
