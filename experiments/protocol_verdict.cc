#include "experiments/protocol_verdict.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "metrics/statistics.h"
#include "utilities/file_io.h"

namespace merge {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Per variant and scenario: runs, successes, ego failures, excused collisions.
struct Counts {
  int runs = 0, successes = 0, ego_failures = 0, excused = 0;
  Counts& operator+=(const Counts& other) {
    runs += other.runs;
    successes += other.successes;
    ego_failures += other.ego_failures;
    excused += other.excused;
    return *this;
  }
};

using CountsByScenario = std::map<std::string, Counts>;  // scenario -> counts

// variant -> scenario -> counts, the recorded human aside.
std::map<std::string, CountsByScenario> CountRuns(const ProtocolInput& protocol) {
  const RunsTable& runs = protocol.runs;
  for (const char* column : {"scenario", "variant", "type", "success", "ego_failure"}) {
    if (runs.Column(column) < 0) {
      throw std::invalid_argument(fmt::format(
          "protocol '{}': runs.csv has no column '{}' (results from before the verdict's "
          "attribution rule: re-run the experiment)",
          protocol.name, column));
    }
  }
  const bool has_excused = runs.Column("excused_collision") >= 0;
  std::map<std::string, CountsByScenario> counts;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    if (runs.Text(r, "type") == "human") continue;
    Counts& c = counts[runs.Text(r, "variant")][runs.Text(r, "scenario")];
    ++c.runs;
    c.successes += runs.Number(r, "success") > 0.5;
    c.ego_failures += runs.Number(r, "ego_failure") > 0.5;
    if (has_excused) c.excused += runs.Number(r, "excused_collision") > 0.5;
  }
  return counts;
}

std::set<std::string> ScenariosOf(const RunsTable& runs) {
  std::set<std::string> out;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) out.insert(runs.Text(r, "scenario"));
  return out;
}

// The ego-failure rate (or, by_success, the share of runs that were not a success) of each
// variant over `scenarios` (with multiplicity: a bootstrap resample repeats scenarios).
std::vector<double> FailureRates(const std::map<std::string, CountsByScenario>& counts,
                                 const std::vector<std::string>& variants,
                                 const std::vector<std::string>& scenarios,
                                 bool by_success = false) {
  std::vector<double> rates;
  for (const std::string& variant : variants) {
    Counts total;
    const CountsByScenario& by_scenario = counts.at(variant);
    for (const std::string& scenario : scenarios) {
      const auto found = by_scenario.find(scenario);
      if (found != by_scenario.end()) total += found->second;
    }
    const int failed = by_success ? total.runs - total.successes : total.ego_failures;
    rates.push_back(total.runs > 0 ? static_cast<double>(failed) / total.runs : kNaN);
  }
  return rates;
}

// Reacting traffic breaks a realism tie: only it can answer what the ego does.
int Reactivity(const std::string& traffic) { return traffic == "replay" ? 0 : 1; }

}  // namespace

double KendallTauB(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) throw std::invalid_argument("KendallTauB: x and y differ in size");
  const std::size_t n = x.size();
  long concordant_minus_discordant = 0, pairs_untied_x = 0, pairs_untied_y = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = x[i] - x[j];
      const double dy = y[i] - y[j];
      if (dx != 0.0) ++pairs_untied_x;
      if (dy != 0.0) ++pairs_untied_y;
      if (dx != 0.0 && dy != 0.0) concordant_minus_discordant += (dx > 0) == (dy > 0) ? 1 : -1;
    }
  }
  if (pairs_untied_x == 0 || pairs_untied_y == 0) return kNaN;
  return concordant_minus_discordant /
         std::sqrt(static_cast<double>(pairs_untied_x) * static_cast<double>(pairs_untied_y));
}

ProtocolVerdict JudgeProtocols(const std::vector<ProtocolInput>& protocols,
                               const VerdictOptions& options) {
  if (protocols.size() < 2) {
    throw std::invalid_argument("the verdict needs at least two protocols (results folders)");
  }
  ProtocolVerdict verdict;
  std::vector<std::map<std::string, CountsByScenario>> counts;
  std::set<std::string> common_scenarios = ScenariosOf(protocols.front().runs);
  for (const ProtocolInput& protocol : protocols) {
    verdict.protocols.push_back(protocol.name);
    counts.push_back(CountRuns(protocol));
    const std::set<std::string> own = ScenariosOf(protocol.runs);
    std::set<std::string> both;
    std::set_intersection(common_scenarios.begin(), common_scenarios.end(), own.begin(), own.end(),
                          std::inserter(both, both.end()));
    common_scenarios = both;
  }
  if (common_scenarios.empty()) {
    throw std::invalid_argument("the protocols' results have no scenario in common");
  }
  const std::vector<std::string> scenarios(common_scenarios.begin(), common_scenarios.end());
  verdict.scenarios = static_cast<int>(scenarios.size());

  // The variants every protocol ran, in the first protocol's order of appearance.
  std::vector<std::string> variants;
  {
    const RunsTable& first = protocols.front().runs;
    for (std::size_t r = 0; r < first.rows.size(); ++r) {
      const std::string& variant = first.Text(r, "variant");
      if (first.Text(r, "type") == "human") continue;
      if (std::find(variants.begin(), variants.end(), variant) != variants.end()) continue;
      const bool everywhere = std::all_of(counts.begin(), counts.end(),
                                          [&](const auto& c) { return c.count(variant) > 0; });
      if (everywhere) variants.push_back(variant);
    }
  }

  std::vector<std::vector<double>> rates, unsuccessful;  // per protocol, per variant
  for (std::size_t p = 0; p < protocols.size(); ++p) {
    rates.push_back(FailureRates(counts[p], variants, scenarios));
    unsuccessful.push_back(FailureRates(counts[p], variants, scenarios, true));
    std::vector<ProtocolStanding> standings;
    for (std::size_t v = 0; v < variants.size(); ++v) {
      Counts total;
      int ran = 0;
      for (const std::string& scenario : scenarios) {
        const CountsByScenario& by_scenario = counts[p].at(variants[v]);
        const auto found = by_scenario.find(scenario);
        if (found == by_scenario.end()) continue;
        total += found->second;
        ++ran;
      }
      ProtocolStanding standing;
      standing.variant = variants[v];
      standing.runs = total.runs;
      standing.scenarios = ran;
      if (total.runs > 0) {
        standing.success = static_cast<double>(total.successes) / total.runs;
        standing.ego_failure = static_cast<double>(total.ego_failures) / total.runs;
        standing.excused = static_cast<double>(total.excused) / total.runs;
      }
      standing.success_ci = WilsonInterval(total.successes, total.runs);
      standing.ego_failure_ci = WilsonInterval(total.ego_failures, total.runs);
      standings.push_back(standing);
    }
    for (ProtocolStanding& s : standings) {
      s.rank = 1 + static_cast<int>(std::count_if(
                       standings.begin(), standings.end(),
                       [&](const ProtocolStanding& o) { return o.ego_failure < s.ego_failure; }));
    }
    std::stable_sort(standings.begin(), standings.end(),
                     [](const auto& a, const auto& b) { return a.rank < b.rank; });
    verdict.standings[protocols[p].name] = std::move(standings);
  }

  // Bootstrap over scenarios: one resample serves every pair of protocols (paired by scenario).
  std::mt19937_64 generator(options.seed);
  const std::uint64_t n = scenarios.size();
  const std::size_t pairs = protocols.size() * (protocols.size() - 1) / 2;
  std::vector<std::vector<double>> taus(pairs), taus_success(pairs);
  std::vector<std::string> resample(scenarios.size());
  for (int b = 0; b < options.bootstrap_resamples; ++b) {
    for (std::string& scenario : resample) scenario = scenarios[UniformIndex(generator, n)];
    std::vector<std::vector<double>> resampled, resampled_success;
    for (std::size_t p = 0; p < protocols.size(); ++p) {
      resampled.push_back(FailureRates(counts[p], variants, resample));
      resampled_success.push_back(FailureRates(counts[p], variants, resample, true));
    }
    std::size_t pair = 0;
    for (std::size_t i = 0; i < protocols.size(); ++i) {
      for (std::size_t j = i + 1; j < protocols.size(); ++j, ++pair) {
        const double tau = KendallTauB(resampled[i], resampled[j]);
        if (!std::isnan(tau)) taus[pair].push_back(tau);
        const double by_success = KendallTauB(resampled_success[i], resampled_success[j]);
        if (!std::isnan(by_success)) taus_success[pair].push_back(by_success);
      }
    }
  }
  std::size_t pair = 0;
  for (std::size_t i = 0; i < protocols.size(); ++i) {
    for (std::size_t j = i + 1; j < protocols.size(); ++j, ++pair) {
      RankAgreement agreement;
      agreement.a = protocols[i].name;
      agreement.b = protocols[j].name;
      agreement.planners = static_cast<int>(variants.size());
      agreement.tau = KendallTauB(rates[i], rates[j]);
      if (!taus[pair].empty()) {
        agreement.ci = {Percentile(taus[pair], 0.025), Percentile(taus[pair], 0.975)};
      }
      agreement.tau_success = KendallTauB(unsuccessful[i], unsuccessful[j]);
      if (!taus_success[pair].empty()) {
        agreement.ci_success = {Percentile(taus_success[pair], 0.025),
                                Percentile(taus_success[pair], 0.975)};
      }
      verdict.agreements.push_back(agreement);
    }
  }

  // The headline: the best realism; a tie goes to traffic that reacts to the ego.
  const ProtocolInput* best = nullptr;
  bool tied = false;
  for (const ProtocolInput& protocol : protocols) {
    if (!protocol.realism_meta) continue;
    if (best == nullptr) {
      best = &protocol;
      continue;
    }
    const double gap = *protocol.realism_meta - *best->realism_meta;
    if (gap > options.realism_tie) {
      best = &protocol;
      tied = false;
    } else if (std::abs(gap) <= options.realism_tie) {
      tied = true;
      if (Reactivity(protocol.traffic) > Reactivity(best->traffic)) best = &protocol;
    }
  }
  if (best != nullptr) {
    verdict.headline = best->name;
    verdict.headline_reason =
        tied ? fmt::format(
                   "its traffic ties for the best realism score ({:.3f}) and reacts to "
                   "the ego",
                   *best->realism_meta)
             : fmt::format("its traffic has the best realism score ({:.3f})", *best->realism_meta);
  }
  return verdict;
}

namespace {

std::string Percent(double rate) {
  return std::isnan(rate) ? "–" : fmt::format("{:.0f} %", 100 * rate);
}

std::string PercentWithInterval(double rate, const Interval& ci) {
  if (std::isnan(rate)) return "–";
  return fmt::format("{:.1f} % [{:.1f}, {:.1f}]", 100 * rate, 100 * ci.low, 100 * ci.high);
}

std::string Signed(double value) { return std::isnan(value) ? "–" : fmt::format("{:+.2f}", value); }

}  // namespace

void WriteVerdict(const ProtocolVerdict& verdict, const std::filesystem::path& out_dir) {
  std::filesystem::create_directories(out_dir);
  std::ostringstream md;
  md << "# The verdict across traffic protocols\n\n"
     << "The same planners on the same " << verdict.scenarios
     << " scenarios under each protocol. Ranked by ego failure (not a success and not excused: "
        "a collision that a replayed vehicle caused by running into the ego from behind, or by "
        "touching it while it stood below 0.05 m/s, is reported but not the ego's failure, "
        "nuPlan's rule for log replay); rates with 95 % Wilson intervals; the recorded human "
        "is not ranked.\n\n";
  if (!verdict.headline.empty()) {
    md << "**Headline protocol: " << verdict.headline << "** — " << verdict.headline_reason
       << ".\n\n";
  } else {
    md << "No headline protocol: no realism score was given (compare_protocols --realism).\n\n";
  }
  for (const std::string& protocol : verdict.protocols) {
    md << "## " << protocol << (protocol == verdict.headline ? " (headline)" : "") << "\n\n"
       << "| rank | planner | scenarios | runs | ego failure | success | excused |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const ProtocolStanding& s : verdict.standings.at(protocol)) {
      md << "| " << s.rank << " | " << s.variant << " | " << s.scenarios << " | " << s.runs << " | "
         << PercentWithInterval(s.ego_failure, s.ego_failure_ci) << " | "
         << PercentWithInterval(s.success, s.success_ci) << " | " << Percent(s.excused) << " |\n";
    }
    md << "\n";
  }
  md << "## Rank agreement\n\n"
     << "Kendall's tau-b of the planners' ego-failure rates under two protocols (1: the same "
        "order, 0: unrelated, -1: reversed), with a 95 % percentile-bootstrap interval over "
        "scenarios (every protocol resampled with the same scenarios); beside it the same for "
        "their success rates, where replay counts what its log did to the ego as a failure.\n\n"
     << "| protocols | planners | tau-b, ego failure [95 % CI] | tau-b, success [95 % CI] |\n"
     << "|---|---|---|---|\n";
  for (const RankAgreement& a : verdict.agreements) {
    md << "| " << a.a << " – " << a.b << " | " << a.planners << " | " << Signed(a.tau) << " ["
       << Signed(a.ci.low) << ", " << Signed(a.ci.high) << "] | " << Signed(a.tau_success) << " ["
       << Signed(a.ci_success.low) << ", " << Signed(a.ci_success.high) << "] |\n";
  }
  WriteFileAtomically(out_dir / "verdict.md", md.str());

  std::ostringstream csv;
  csv << "kind,protocol,other,variant,rank,scenarios,runs,ego_failure_rate,ego_failure_ci_low,"
         "ego_failure_ci_high,success_rate,success_ci_low,success_ci_high,excused_rate,tau_b,"
         "tau_b_ci_low,tau_b_ci_high,headline,tau_b_success,tau_b_success_ci_low,"
         "tau_b_success_ci_high\n";
  for (const std::string& protocol : verdict.protocols) {
    for (const ProtocolStanding& s : verdict.standings.at(protocol)) {
      csv << fmt::format("standing,{},,{},{},{},{},{},{},{},{},{},{},{},,,,{},,,\n", protocol,
                         s.variant, s.rank, s.scenarios, s.runs, s.ego_failure,
                         s.ego_failure_ci.low, s.ego_failure_ci.high, s.success, s.success_ci.low,
                         s.success_ci.high, s.excused, protocol == verdict.headline ? 1 : 0);
    }
  }
  for (const RankAgreement& a : verdict.agreements) {
    csv << fmt::format("agreement,{},{},,,,,,,,,,,,{},{},{},,{},{},{}\n", a.a, a.b, a.tau, a.ci.low,
                       a.ci.high, a.tau_success, a.ci_success.low, a.ci_success.high);
  }
  WriteFileAtomically(out_dir / "verdict.csv", csv.str());
}

double ReadRealismMeta(const std::filesystem::path& realism_csv) {
  const RunsTable table = ReadRunsCsv(realism_csv);
  if (table.Column("variant") < 0 || table.Column("meta") < 0) {
    throw std::runtime_error(realism_csv.string() +
                             ": not a realism.csv (needs the columns variant and meta)");
  }
  std::optional<double> first;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const std::string& variant = table.Text(r, "variant");
    if (variant == "recorded log (reference)") continue;
    if (variant == "human") return table.Number(r, "meta");
    if (!first) first = table.Number(r, "meta");
  }
  if (!first) {
    throw std::runtime_error(realism_csv.string() +
                             ": has no scored traffic (only the reference row)");
  }
  return *first;
}

}  // namespace merge
