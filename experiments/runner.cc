#include "experiments/runner.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "experiments/isolation.h"
#include "experiments/manifest.h"
#include "experiments/progress.h"
#include "experiments/realism_report.h"
#include "experiments/runs_table.h"
#include "experiments/tables.h"
#include "metrics/run_metrics.h"
#include "planners/registry.h"
#include "utilities/seeds.h"

namespace merge {
namespace {

std::string Num(double value) { return yaml::FormatDouble(value); }

// ---- Traces -------------------------------------------------------------------------------------

void WriteEgoTrace(const SimulationTrace& trace, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << "t,x,y,heading,v,a,dtheta,lane,p,d,length,width\n";
  for (const EgoSample& s : trace.ego) {
    out << fmt::format(
        "{:.3f},{:.4f},{:.4f},{:.6f},{:.4f},{:.4f},{:.6f},{},{:.4f},{:.4f},{:.3f},{:.3f}\n", s.t,
        s.x, s.y, s.heading, s.v, s.a, s.dtheta, s.lane, s.p, s.d, s.length, s.width);
  }
}

void WritePlanTrace(const SimulationTrace& trace, const std::filesystem::path& file) {
  // Stats keys differ between planners; the union over the run's calls forms the header.
  std::vector<std::string> keys;
  for (const PlanCall& call : trace.plan_calls) {
    for (const auto& [key, value] : call.stats) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
    }
  }
  // A planner's error message (the call that ended the run as planner_error) in a last column,
  // present only when some call has one.
  const bool messages = std::any_of(trace.plan_calls.begin(), trace.plan_calls.end(),
                                    [](const PlanCall& call) { return !call.message.empty(); });
  std::ofstream out(file);
  out << "t,plan_ms,budget_ms,status,clamped,safety_override,requested_a,requested_dtheta";
  for (const std::string& key : keys) out << ',' << CsvField(key);
  if (messages) out << ",message";
  out << '\n';
  for (const PlanCall& call : trace.plan_calls) {
    const char* status = call.status == PlanCallStatus::kOk        ? "ok"
                         : call.status == PlanCallStatus::kTimeout ? "timeout"
                                                                   : "error";
    out << fmt::format("{:.3f},{:.4f},{:.4f},{},{},{},{:.5f},{:.6f}", call.t, call.plan_ms,
                       call.budget_ms, status, call.clamped ? 1 : 0,
                       call.safety_override ? 1 : 0, call.requested_a, call.requested_dtheta);
    for (const std::string& key : keys) {
      const auto it = call.stats.find(key);
      out << ',' << (it == call.stats.end() ? std::string() : Num(it->second));
    }
    if (messages) out << ',' << CsvField(call.message);
    out << '\n';
  }
}

// The planners' predicted trajectories, one row per point: the call's time, then the point's.
void WritePredictedTrace(const SimulationTrace& trace, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << "call_t,t,x,y\n";
  for (const PlanCall& call : trace.plan_calls) {
    for (const auto& [t, x, y] : call.predicted) {
      out << fmt::format("{:.3f},{:.3f},{:.3f},{:.3f}\n", call.t, call.t + t, x, y);
    }
  }
}

void WriteOthersHeader(std::ofstream& out) {
  out << "t,track_id,x,y,heading,length,width,lane,p,reactive\n";
}

void WriteOtherSample(std::ofstream& out, double t, const AgentSample& a) {
  out << fmt::format("{:.3f},{},{:.4f},{:.4f},{:.6f},{:.3f},{:.3f},{},{:.4f},{}\n", t, a.track_id,
                     a.x, a.y, a.heading, a.length, a.width, a.lane, a.p, a.reactive ? 1 : 0);
}

// The other vehicles of one run (reactive / hybrid traffic differs from run to run).
void WriteOthersTrace(const SimulationTrace& trace, const std::filesystem::path& file) {
  std::ofstream out(file);
  WriteOthersHeader(out);
  for (std::size_t k = 0; k < trace.others.size() && k < trace.ego.size(); ++k) {
    for (const AgentSample& a : trace.others[k]) WriteOtherSample(out, trace.ego[k].t, a);
  }
}

// The scenario's fixed content, once per scenario: the lane boundaries (so the figures need no
// map parser), the replayed vehicles and the recorded human vehicle.
void WriteScenarioTraces(const LoadedScenario& scenario, const std::filesystem::path& dir) {
  {
    std::ofstream out(dir / "lanes.csv");
    out << "lane,boundary,x,y\n";
    const Road& road = scenario.road();
    for (int lane = 0; lane < road.num_lanes(); ++lane) {
      const Lane& l = road.lane(lane);
      const int samples = std::max(2, static_cast<int>(std::ceil(l.length() / 2.0)) + 1);
      for (const char* side : {"left", "right"}) {
        const double sign = std::strcmp(side, "left") == 0 ? 1.0 : -1.0;
        for (int i = 0; i < samples; ++i) {
          const double p = l.length() * i / (samples - 1);
          const Vec2 xy = l.ToGlobal(p, sign * 0.5 * l.Width(p));
          out << fmt::format("{},{},{:.3f},{:.3f}\n", lane, side, xy.x(), xy.y());
        }
      }
    }
  }
  {
    // The recording as replayed (runs with reactive traffic have their own, per run).
    std::ofstream out(dir / "others.csv");
    WriteOthersHeader(out);
    const double dt = scenario.frame_period();
    for (std::size_t k = 0; k < scenario.replay().size(); ++k) {
      for (const AgentSample& a : scenario.replay()[k]) WriteOtherSample(out, k * dt, a);
    }
  }
  {
    std::ofstream out(dir / "recorded_ego.csv");
    out << "t,x,y,heading,v,length,width\n";
    const double dt = scenario.frame_period();
    for (std::size_t k = 0; k < scenario.recorded_ego().size(); ++k) {
      const LoadedScenario::RecordedEgo& e = scenario.recorded_ego()[k];
      if (!e.present) continue;
      out << fmt::format("{:.3f},{:.4f},{:.4f},{:.6f},{:.4f},{:.3f},{:.3f}\n", k * dt, e.x, e.y,
                         e.heading, e.state.v, scenario.ego_length(), scenario.ego_width());
    }
  }
}

// ---- One run ------------------------------------------------------------------------------------

// Wraps a planner as the simulator's controller: Plan() times and guards the call, the result
// becomes the call's record.
Controller MakeController(Planner* planner, double budget_ms) {
  return [planner, budget_ms](const Observation& observation) {
    const PlanResult result = planner->Plan(observation, PlanningBudget{budget_ms});
    ControlDecision decision;
    decision.control = result.control;
    decision.record.t = observation.time;
    decision.record.plan_ms = result.elapsed_ms;
    decision.record.budget_ms = result.budget_ms;  // the runner's budget or the planner's own
    decision.record.status = result.status == PlanStatus::kOk        ? PlanCallStatus::kOk
                             : result.status == PlanStatus::kTimeout ? PlanCallStatus::kTimeout
                                                                     : PlanCallStatus::kError;
    decision.record.deadline_miss = result.elapsed_ms > result.budget_ms;
    decision.record.requested_a = result.control.a;
    decision.record.requested_dtheta = result.control.dtheta;
    decision.record.stats = result.stats;
    decision.record.message = result.message;
    decision.record.predicted.reserve(result.predicted_trajectory.size());
    for (const PlannedPoint& point : result.predicted_trajectory) {
      decision.record.predicted.push_back({point.t, point.x, point.y});
    }
    return decision;
  };
}

struct PlannedRun {
  RunKey key;
  const PlannerVariant* variant = nullptr;
  std::size_t scenario = 0;  // index into the loaded scenarios
};

std::vector<std::string> KeyFields(const RunKey& key, const std::string& config_hash) {
  return {key.planner,
          key.variant,
          key.type,
          key.scenario,
          key.location,
          key.regime,
          key.tier,
          std::to_string(key.run),
          std::to_string(key.run_index),
          std::to_string(key.observation_seed),
          std::to_string(key.planner_seed),
          std::to_string(key.traffic_seed),
          Num(key.control_period),
          config_hash};
}

std::string RowText(const RunKey& key, const std::string& config_hash, const RunMetrics& metrics,
                    const std::string& outcome_override = "") {
  std::vector<std::string> fields = KeyFields(key, config_hash);
  for (auto& [name, value] : MetricsColumns(metrics)) {
    fields.push_back(name == "outcome" && !outcome_override.empty() ? outcome_override : value);
  }
  return CsvLine(fields);
}

// The row of a run whose child crashed or hung: a planner error with no defined numbers.
std::string FailureRowText(const RunKey& key, const std::string& config_hash, const char* outcome) {
  RunMetrics metrics;
  metrics.outcome = RunOutcome::kPlannerError;
  metrics.planner_error = true;
  metrics.ego_failure = true;
  metrics.min_ttc_s = RunMetrics::kNaN;
  metrics.min_thw_s = RunMetrics::kNaN;
  metrics.min_gap_m = RunMetrics::kNaN;
  metrics.duration_s = RunMetrics::kNaN;
  return RowText(key, config_hash, metrics, outcome);
}

// Simulates one run, writes its traces, returns its runs.csv record. `factory_mutex` (null in a
// child process) serialises planner construction: factories read the variant's shared YAML
// params, and yaml-cpp nodes are not guaranteed safe to read from several threads at once.
std::string ExecuteRun(const PlannedRun& planned, const LoadedScenario& scenario,
                       const std::string& config_hash, const std::filesystem::path* trace_dir,
                       std::mutex* factory_mutex) {
  const PlannerVariant& variant = *planned.variant;
  const RunKey& key = planned.key;
  SimulationSettings settings = variant.simulation;
  settings.control_period = variant.control_period;
  settings.traffic_seed = key.traffic_seed;
  SimulationTrace trace;
  if (variant.is_human()) {
    settings.replay_recorded_ego = true;
    trace = RunClosedLoop(scenario, settings, Controller(), key.observation_seed);
  } else {
    // A fresh planner per run: nothing leaks from one run into the next.
    std::unique_ptr<Planner> planner;
    if (factory_mutex != nullptr) {
      const std::lock_guard<std::mutex> lock(*factory_mutex);
      planner = CreatePlanner(variant.entry.type, variant.entry.params);
    } else {
      planner = CreatePlanner(variant.entry.type, variant.entry.params);
    }
    ScenarioContext context{scenario.spec().name,   &scenario.road(),
                            scenario.target_lane(), variant.control_period,
                            settings.limits,        scenario.ego_length(),
                            scenario.ego_width(),   variant.budget_ms};
    planner->Reset(key.planner_seed, context);
    trace = RunClosedLoop(scenario, settings, MakeController(planner.get(), variant.budget_ms),
                          key.observation_seed);
  }
  const RunMetrics metrics = ComputeRunMetrics(trace, MetricsSettings{});
  if (trace_dir != nullptr) {
    const std::string stem = fmt::format("{}_run{:03d}", TraceStem(key.variant), key.run);
    WriteEgoTrace(trace, *trace_dir / (stem + ".csv"));
    if (!trace.plan_calls.empty()) WritePlanTrace(trace, *trace_dir / (stem + "_plan.csv"));
    const bool predicts = std::any_of(trace.plan_calls.begin(), trace.plan_calls.end(),
                                      [](const PlanCall& call) { return !call.predicted.empty(); });
    if (predicts) WritePredictedTrace(trace, *trace_dir / (stem + "_predicted.csv"));
    if (trace.traffic != "replay") WriteOthersTrace(trace, *trace_dir / (stem + "_others.csv"));
  }
  return RowText(key, config_hash, metrics);
}

// ---- runs.csv appends ---------------------------------------------------------------------------

// Appends whole records to runs.csv with one write() each (O_APPEND), so a record is either in the
// file or not, whatever kills the process.
class RowAppender {
 public:
  explicit RowAppender(const std::filesystem::path& file) : file_(file) {
    fd_ = ::open(file.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (fd_ < 0) {
      throw std::runtime_error(
          fmt::format("cannot append to {}: {}", file.string(), std::strerror(errno)));
    }
  }
  ~RowAppender() {
    if (fd_ >= 0) ::close(fd_);
  }
  RowAppender(const RowAppender&) = delete;
  RowAppender& operator=(const RowAppender&) = delete;

  void Append(const std::string& record) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::size_t written = 0;
    while (written < record.size()) {
      const ssize_t n = ::write(fd_, record.data() + written, record.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        throw std::runtime_error(
            fmt::format("cannot write {}: {}", file_.string(), std::strerror(errno)));
      }
      written += static_cast<std::size_t>(n);
    }
  }

 private:
  std::filesystem::path file_;
  int fd_ = -1;
  std::mutex mutex_;
};

double DefaultRunTimeout(const PlannerVariant& variant, const ScenarioSpec& scenario) {
  const double ratio = variant.is_human()
                           ? 1.0
                           : std::max(1.0, variant.budget_ms / (1000.0 * variant.control_period));
  return std::max(60.0, 10.0 * scenario.duration_s * ratio);
}

}  // namespace

std::pair<int, int> ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  int k = 0, n = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used = 0;
    k = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("K");
    const std::string rest = text.substr(slash + 1);
    n = std::stoi(rest, &used);
    if (used != rest.size()) throw std::invalid_argument("N");
  } catch (const std::exception&) {
    throw std::invalid_argument("--shard expects K/N with integers 1 <= K <= N, got '" + text +
                                "'");
  }
  if (n < 1 || k < 1 || k > n) {
    throw std::invalid_argument("--shard expects K/N with 1 <= K <= N, got '" + text + "'");
  }
  return {k - 1, n};
}

std::string TraceStem(const std::string& variant) {
  std::string stem;
  for (const char c : variant) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == '=' || c == '+' || c == '-';
    stem += keep ? c : '_';
  }
  return stem;
}

std::vector<RunKey> EnumerateRuns(const ExperimentConfig& config, int runs, std::uint64_t seed) {
  std::vector<RunKey> keys;
  long long index = 0;
  for (const ScenarioSpec& scenario : config.scenarios) {
    for (const PlannerVariant& variant : config.variants) {
      for (int run = 0; run < runs; ++run) {
        RunKey key;
        key.planner = variant.entry.name;
        key.variant = variant.name;
        key.type = variant.entry.type;
        key.scenario = scenario.name;
        key.location = scenario.Label("location");
        key.regime = scenario.Label("regime");
        key.tier = scenario.Label("tier");
        key.run = run;
        key.run_index = index++;
        key.observation_seed = ObservationSeed(seed, scenario.name, run);
        key.planner_seed = PlannerSeed(seed, variant.entry.name, scenario.name, run);
        key.traffic_seed = TrafficSeed(seed, scenario.name, run);
        // The human reference plans nothing: its period is written as nan.
        key.control_period = variant.is_human() ? std::nan("") : variant.control_period;
        keys.push_back(std::move(key));
      }
    }
  }
  return keys;
}

namespace {

// ---- The steps of RunExperiment ----------------------------------------------------------------

// The runs of this invocation: --planners (entries or variant names), --scenarios, the shard.
// Throws for a name the config does not have.
std::vector<const RunKey*> SelectRuns(const ExperimentConfig& config, const RunnerOptions& options,
                                      const std::vector<RunKey>& all_runs) {
  std::set<std::string> wanted_variants;
  for (const std::string& name : options.planners) {
    bool found = false;
    for (const PlannerVariant& v : config.variants) {
      if (v.name == name || v.entry.name == name) {
        wanted_variants.insert(v.name);
        found = true;
      }
    }
    if (!found) {
      std::string valid;
      for (const PlannerVariant& v : config.variants) valid += (valid.empty() ? "" : ", ") + v.name;
      throw std::runtime_error(
          fmt::format("unknown planner '{}' (the config has: {})", name, valid));
    }
  }
  std::set<std::string> wanted_scenarios;
  for (const std::string& name : options.scenarios) {
    bool found = false;
    for (const ScenarioSpec& s : config.scenarios) found = found || s.name == name;
    if (!found) {
      std::string valid;
      for (const ScenarioSpec& s : config.scenarios) valid += (valid.empty() ? "" : ", ") + s.name;
      throw std::runtime_error(
          fmt::format("unknown scenario '{}' (the config has: {})", name, valid));
    }
    wanted_scenarios.insert(name);
  }
  std::vector<const RunKey*> selected;
  for (const RunKey& key : all_runs) {
    if (!wanted_variants.empty() && !wanted_variants.count(key.variant)) continue;
    if (!wanted_scenarios.empty() && !wanted_scenarios.count(key.scenario)) continue;
    if (key.run_index % options.shard_count != options.shard_index) continue;
    selected.push_back(&key);
  }
  return selected;
}

// Two variants whose names give the same trace file name would overwrite each other's traces.
void CheckTraceStems(const ExperimentConfig& config) {
  std::map<std::string, std::string> stems;
  for (const PlannerVariant& v : config.variants) {
    const auto [it, inserted] = stems.emplace(TraceStem(v.name), v.name);
    if (!inserted) {
      throw std::runtime_error(
          fmt::format("variants '{}' and '{}' have the same trace file name '{}'", it->second,
                      v.name, it->first));
    }
  }
}

// What --resume keeps of an earlier runs.csv: its rows, and their run indexes.
struct ResumedRuns {
  RunsTable table;
  std::set<long long> done;
};

// The rows of runs.csv written for this config hash (with --resume; else none). Throws if the
// file belongs to another build, config, or does not match the config's runs.
ResumedRuns ResumeFromRunsCsv(const std::filesystem::path& runs_csv, bool resume,
                              const std::vector<RunKey>& all_runs, const std::string& config_hash) {
  ResumedRuns resumed;
  resumed.table.header = RunsCsvHeader();
  if (!resume || !std::filesystem::exists(runs_csv)) return resumed;
  RunsTable table = ReadRunsCsvTolerant(runs_csv);
  if (!table.header.empty() && table.header != resumed.table.header) {
    throw std::runtime_error(runs_csv.string() +
                             ": its columns differ from this build's (written by another "
                             "version?); cannot resume into it");
  }
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    if (table.Text(r, "config_hash") != config_hash) {
      throw std::runtime_error(fmt::format(
          "{}: row {} was written for config hash {}, this config has {} (the config, runs or "
          "seed changed); resume into a new --out folder",
          runs_csv.string(), r + 2, table.Text(r, "config_hash"), config_hash));
    }
    const long long index = std::stoll(table.Text(r, "run_index"));
    if (index < 0 || index >= static_cast<long long>(all_runs.size()) ||
        all_runs[index].variant != table.Text(r, "variant") ||
        all_runs[index].scenario != table.Text(r, "scenario") ||
        std::to_string(all_runs[index].run) != table.Text(r, "run")) {
      throw std::runtime_error(
          fmt::format("{}: row {} (run_index {}) does not match the config's runs",
                      runs_csv.string(), r + 2, index));
    }
    if (!resumed.done.insert(index).second) {
      throw std::runtime_error(
          fmt::format("{}: run_index {} appears twice", runs_csv.string(), index));
    }
  }
  resumed.table.rows = std::move(table.rows);
  return resumed;
}

// The scenarios that will run, loaded (and checked) before anything is written: a bad scenario
// must not cost results. Sets every planned run's scenario slot.
std::vector<std::shared_ptr<const LoadedScenario>> LoadSelectedScenarios(
    const ExperimentConfig& config, const std::vector<const RunKey*>& selected,
    std::vector<PlannedRun>* todo) {
  std::vector<std::shared_ptr<const LoadedScenario>> scenarios;
  std::map<std::string, std::size_t> scenario_slot;
  {
    // Consecutive scenarios of one recording read it once; it is freed before the runs start.
    RecordingCache recordings;
    for (const ScenarioSpec& spec : config.scenarios) {
      const bool needed = std::any_of(selected.begin(), selected.end(), [&](const RunKey* key) {
        return key->scenario == spec.name;
      });
      if (!needed) continue;
      scenario_slot[spec.name] = scenarios.size();
      // Calibrated drivers if any planner variant drives this scenario's traffic by them.
      const TrafficSettings* traffic = &config.simulation.traffic;
      for (const PlannerVariant& variant : config.variants) {
        if (ApplyTrafficOverride(variant.simulation.traffic, spec.traffic).NeedsCalibration()) {
          traffic = &variant.simulation.traffic;
        }
      }
      scenarios.push_back(LoadedScenario::Load(spec, &recordings, *traffic));
    }
  }
  for (PlannedRun& p : *todo) p.scenario = scenario_slot.at(p.key.scenario);
  return scenarios;
}

// The per-vehicle calibration of every recording the runs use (calibrated traffic only): one
// table, the recordings in the order the scenarios name them. No file when no scenario has one.
void WriteCalibrationReport(const std::vector<std::shared_ptr<const LoadedScenario>>& scenarios,
                            const std::filesystem::path& file) {
  std::vector<const DriverCalibration*> calibrations;
  std::set<std::string> seen;
  for (const auto& scenario : scenarios) {
    const DriverCalibration* calibration = scenario->calibration();
    if (calibration != nullptr && seen.insert(calibration->key).second) {
      calibrations.push_back(calibration);
    }
  }
  if (!calibrations.empty()) WriteCalibrationCsv(calibrations, file);
}

// What the manifest records of this invocation.
SessionInfo MakeSessionInfo(const RunnerOptions& options, int jobs,
                            const std::vector<PlannedRun>& todo, std::size_t resumed_runs,
                            const std::vector<std::shared_ptr<const LoadedScenario>>& scenarios) {
  SessionInfo session;
  session.jobs = jobs;
  session.isolate = options.isolate;
  session.shard_index = options.shard_index;
  session.shard_count = options.shard_count;
  session.runs_to_do = static_cast<int>(todo.size());
  session.resumed_runs = static_cast<int>(resumed_runs);
  session.planners = options.planners;
  session.scenarios = options.scenarios;
  if (options.isolate) {
    double limit = 0.0;
    for (const PlannedRun& p : todo) {
      limit = std::max(limit, options.run_timeout_s.value_or(
                                  DefaultRunTimeout(*p.variant, scenarios[p.scenario]->spec())));
    }
    session.run_timeout_s = options.run_timeout_s.value_or(limit);
  }
  return session;
}

// Where the runs of ExecuteRuns report to: runs.csv, the manifest and the progress line.
struct RunSinks {
  RowAppender* appender;
  ManifestWriter* manifest;
  ProgressReporter* progress;
};

// Runs every planned run on `workers` threads (each run single-threaded; in a child process with
// --isolate), appending each record to runs.csv as it finishes.
void ExecuteRuns(const ExperimentConfig& config, const RunnerOptions& options,
                 const std::vector<PlannedRun>& todo,
                 const std::vector<std::shared_ptr<const LoadedScenario>>& scenarios,
                 const std::string& config_hash, const std::filesystem::path& out_dir, int workers,
                 const RunSinks& sinks) {
  std::mutex factory_mutex;
  auto run_one = [&](const PlannedRun& planned) {
    const LoadedScenario& scenario = *scenarios[planned.scenario];
    const std::filesystem::path trace_dir = out_dir / "traces" / planned.key.scenario;
    const std::filesystem::path* traces = config.write_traces ? &trace_dir : nullptr;
    const auto start = std::chrono::steady_clock::now();
    std::string record;
    RunFailure failure;
    bool failed = false;
    if (options.isolate) {
      const double limit =
          options.run_timeout_s.value_or(DefaultRunTimeout(*planned.variant, scenario.spec()));
      const ChildResult child = RunInChild(
          [&] { return ExecuteRun(planned, scenario, config_hash, traces, nullptr); }, limit);
      if (child.status == ChildStatus::kError) {
        throw std::runtime_error(fmt::format("run {} of {} on {}: {}", planned.key.run,
                                             planned.key.variant, planned.key.scenario,
                                             child.detail));
      }
      if (child.status == ChildStatus::kOk) {
        record = child.output;
      } else {
        const char* outcome =
            child.status == ChildStatus::kCrash ? "planner_crash" : "planner_hang";
        record = FailureRowText(planned.key, config_hash, outcome);
        failure = {planned.key.run_index, planned.key.variant, planned.key.scenario,
                   planned.key.run, outcome, child.detail};
        failed = true;
      }
    } else {
      record = ExecuteRun(planned, scenario, config_hash, traces, &factory_mutex);
    }
    sinks.appender->Append(record);
    sinks.manifest->RunDone(failed ? &failure : nullptr);
    sinks.progress->RunDone(
        planned.key.planner,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  };

  if (workers == 1) {
    for (const PlannedRun& planned : todo) run_one(planned);
    return;
  }
  // Lift TBB's default cap (the hardware threads) so that --jobs above the core count is
  // honoured.
  const tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism,
                                        static_cast<std::size_t>(workers));
  tbb::task_arena arena(workers);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, todo.size(), 1),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t i = range.begin(); i != range.end(); ++i) run_one(todo[i]);
                      });
  });
}

}  // namespace

std::filesystem::path RunExperiment(const ExperimentConfig& config, const RunnerOptions& options) {
  // ---- Plan the runs.
  const int runs = options.runs.value_or(config.runs);
  const std::uint64_t seed = options.seed.value_or(config.seed);
  if (runs < 1) throw std::runtime_error("--runs must be at least 1");
  if (options.shard_count < 1 || options.shard_index < 0 ||
      options.shard_index >= options.shard_count) {
    throw std::runtime_error("invalid shard");
  }
  if (options.run_timeout_s && !(*options.run_timeout_s > 0)) {
    throw std::runtime_error("--run-timeout must be positive");
  }
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int jobs = options.jobs > 0 ? options.jobs : hardware;
  const std::vector<RunKey> all_runs = EnumerateRuns(config, runs, seed);
  const std::vector<const RunKey*> selected = SelectRuns(config, options, all_runs);
  CheckTraceStems(config);
  const std::string config_hash = ConfigHash(config, runs, seed);

  // ---- Resume: the runs already in runs.csv are not run again.
  const std::filesystem::path out_dir =
      options.out_dir.empty() ? std::filesystem::path("results") / config.name : options.out_dir;
  const std::filesystem::path runs_csv = out_dir / "runs.csv";
  const ResumedRuns resumed = ResumeFromRunsCsv(runs_csv, options.resume, all_runs, config_hash);
  std::map<std::string, const PlannerVariant*> variant_by_name;
  for (const PlannerVariant& v : config.variants) variant_by_name[v.name] = &v;
  std::vector<PlannedRun> todo;
  for (const RunKey* key : selected) {
    if (resumed.done.count(key->run_index)) continue;
    PlannedRun planned;
    planned.key = *key;
    planned.variant = variant_by_name.at(key->variant);
    todo.push_back(std::move(planned));
  }

  // ---- Load and check the scenarios, then start the results folder.
  const std::vector<std::shared_ptr<const LoadedScenario>> scenarios =
      LoadSelectedScenarios(config, selected, &todo);
  std::filesystem::create_directories(out_dir);
  WriteCalibrationReport(scenarios, out_dir / "calibration.csv");
  // Start runs.csv afresh, or rewrite the resumed rows (dropping a record cut short).
  WriteRunsCsv(resumed.table, runs_csv);
  if (config.write_traces) {
    for (const auto& scenario : scenarios) {
      const std::filesystem::path dir = out_dir / "traces" / scenario->spec().name;
      std::filesystem::create_directories(dir);
      WriteScenarioTraces(*scenario, dir);
    }
  }
  // The manifest records the reference the tables use (make_tables reads it from there).
  ExperimentConfig manifest_config = config;
  if (!options.reference.empty()) manifest_config.reference = options.reference;
  ManifestWriter manifest(
      out_dir / "manifest.yaml", manifest_config, seed, runs, config_hash,
      static_cast<long long>(all_runs.size()), static_cast<long long>(selected.size()),
      MakeSessionInfo(options, jobs, todo, resumed.done.size(), scenarios), options.resume);

  // ---- Execute.
  RowAppender appender(runs_csv);
  std::map<std::string, int> runs_per_planner;
  for (const PlannedRun& p : todo) ++runs_per_planner[p.key.planner];
  const int workers = std::max(1, std::min<int>(jobs, static_cast<int>(todo.size())));
  ProgressReporter progress(runs_per_planner, static_cast<int>(resumed.done.size()), workers,
                            options.progress);
  ExecuteRuns(config, options, todo, scenarios, config_hash, out_dir, workers,
              RunSinks{&appender, &manifest, &progress});
  progress.Finish();

  // ---- Summarise: the canonical runs.csv (sorted by run_index) and every table.
  RunsTable final_runs = ReadRunsCsv(runs_csv);
  final_runs.SortByRunIndex();
  WriteRunsCsv(final_runs, runs_csv);
  TablesOptions tables;
  tables.reference = options.reference.empty() ? config.ReferenceVariant() : options.reference;
  const PaperTableOptions paper = config.PaperTables();
  WriteTables(final_runs, out_dir, tables, &paper);
  if (config.realism) WriteRealism(scenarios, out_dir);
  manifest.Finish(final_runs);
  return out_dir;
}

}  // namespace merge
