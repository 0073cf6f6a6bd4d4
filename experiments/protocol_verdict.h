#pragma once
// The verdict across traffic protocols (issue 33): the same planners on the same scenarios in
// replayed, hybrid and reactive traffic, each folder one protocol. Per protocol a leaderboard
// (success and ego failure with Wilson intervals, the rank by ego failure), the agreement of
// every two protocols' rankings (Kendall's tau-b with a percentile-bootstrap interval over
// scenarios), and the headline protocol: the one whose traffic scored best for realism (the
// recorded human as the ego; metrics/realism.h), a tie going to traffic that reacts to the ego.
//
// Why ego failure ranks: it is the one outcome defined the same way under every protocol
// (metrics/run_metrics.h: not a success and not excused; only a replayed vehicle's collision can
// be excused, so in reactive traffic it is 1 - success). The recorded human is not ranked: it
// is the protocols' sanity check, not a planner.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "experiments/inference.h"
#include "experiments/runs_table.h"

namespace merge {

/// One protocol: a results folder of run_experiment and, optionally, the realism score of its
/// traffic (realism.csv of a run of the same traffic with the recorded human as the ego).
struct ProtocolInput {
  std::string name;                    ///< e.g. "replay", "hybrid", "reactive"
  RunsTable runs;                      ///< its runs.csv
  std::optional<double> realism_meta;  ///< the realism meta-score of its traffic
  std::string traffic;  ///< runs.csv's traffic column ("replay", "hybrid", "reactive")
};

/// One planner variant under one protocol.
struct ProtocolStanding {
  std::string variant;
  int runs = 0;
  int scenarios = 0;
  double success = 0.0;      ///< rate
  Interval success_ci;       ///< Wilson 95 %
  double ego_failure = 0.0;  ///< rate
  Interval ego_failure_ci;   ///< Wilson 95 %
  double excused = 0.0;      ///< rate of excused collisions
  int rank = 0;              ///< 1 = fewest ego failures (ties share the best rank)
};

/// Kendall's tau-b of two protocols' rankings, with its bootstrap interval.
struct RankAgreement {
  std::string a, b;  ///< protocol names
  int planners = 0;  ///< variants ranked in both (the human aside)
  double tau = std::numeric_limits<double>::quiet_NaN();
  Interval ci;  ///< percentile bootstrap over scenarios (95 %)
  /// The same for the planners' success rates: the agreement without the attribution rule
  /// (replay counts what the non-reacting log did as the ego's failure).
  double tau_success = std::numeric_limits<double>::quiet_NaN();
  Interval ci_success;
};

struct ProtocolVerdict {
  std::vector<std::string> protocols;                              ///< in input order
  std::map<std::string, std::vector<ProtocolStanding>> standings;  ///< by protocol, by rank
  std::vector<RankAgreement> agreements;  ///< every pair of protocols, in input order
  int scenarios = 0;                      ///< the scenarios every protocol ran
  std::string headline;                   ///< the headline protocol; "" without realism scores
  std::string headline_reason;            ///< one sentence: why it is the headline
};

/// Kendall's tau-b (Kendall 1945: ties in either ranking corrected) of paired values x, y;
/// NaN with fewer than two pairs or when either is constant.
double KendallTauB(const std::vector<double>& x, const std::vector<double>& y);

struct VerdictOptions {
  int bootstrap_resamples = 2000;
  std::uint64_t seed = 33;
  /// Realism scores closer than this count as a tie.
  double realism_tie = 0.001;
};

/// The verdict over `protocols` (at least two). Only scenarios present in every protocol's
/// runs.csv count, and only variants present in every protocol are ranked. Throws
/// std::invalid_argument with fewer than two protocols or no common scenario.
ProtocolVerdict JudgeProtocols(const std::vector<ProtocolInput>& protocols,
                               const VerdictOptions& options = {});

/// verdict.md and verdict.csv (one row per protocol and variant, then the agreements) in out_dir.
void WriteVerdict(const ProtocolVerdict& verdict, const std::filesystem::path& out_dir);

/// The realism meta-score of the traffic in a realism.csv (experiments/realism_report.h): the
/// human variant's row, else the first row that is not the reference. Throws
/// std::runtime_error naming the file when it has neither.
double ReadRealismMeta(const std::filesystem::path& realism_csv);

}  // namespace merge
