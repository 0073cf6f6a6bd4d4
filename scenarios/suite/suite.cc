#include "scenarios/suite/suite.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "recordings/exid/exid_recording.h"
#include "utilities/file_io.h"
#include "utilities/seeds.h"
#include "utilities/sampling.h"
#include "scenarios/synthetic/track_writer.h"

namespace merge::suite {
namespace fs = std::filesystem;
using synthetic::LocationParams;
using synthetic::TrafficRegime;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Layout {
  int id;
  const char* name;
  const char* split;
  int lanes;
  double lane_width;
  double parallel;      // acceleration lane before the taper [m]
  double taper;         // [m]
  double radius;        // signed [m], inf straight
  double ramp_length;   // ramp_start -> accel_start [m]
  double ramp_offset;   // lateral distance of the ramp at ramp_start [m]
  double exit_after;    // exit starts this far after the taper's end; 0: no exit [m]
  double heading;       // start heading [rad]
};

LocationParams MakeLocation(const Layout& l) {
  LocationParams p;
  p.location_id = l.id;
  p.location_name = l.name;
  // Each location has its own place in UTM zone 32N (the map files must not overlap by accident).
  p.utm_origin = {300000.0 + 4000.0 * (l.id - 10), 5630000.0 + 3000.0 * (l.id - 10)};
  p.start_point = {60.0, -400.0};
  p.start_heading = l.heading;
  p.num_main_lanes = l.lanes;
  p.lane_width = l.lane_width;
  p.ramp_start = 20.0;
  p.accel_start = p.ramp_start + l.ramp_length;
  p.ramp_offset = l.ramp_offset;
  p.taper_start = p.accel_start + l.parallel;
  p.taper_end = p.taper_start + l.taper;
  p.curve_radius = l.radius;
  p.curve_in = std::max(10.0, p.accel_start - 120.0);
  p.curve_full = p.curve_in + 60.0;
  p.curve_out = p.taper_end + 40.0;
  p.curve_end = p.curve_out + 60.0;
  if (l.exit_after > 0.0) {
    p.exit_start = p.taper_end + l.exit_after;
    p.exit_taper = 50.0;
    p.exit_parallel = 100.0;
    p.exit_ramp_length = 150.0;
    p.exit_offset = 25.0;
    p.road_length = p.exit_end() + 30.0;
  } else {
    // Room downstream: a planner that merges early and drives at the limit stays on the map
    // (its main lanes end there) until the scenario ends.
    p.road_length = p.taper_end + 400.0;
  }
  return p;
}

// "cache/suite/" and "cache/suite" are the same cache (and lock).
fs::path WithoutTrailingSeparator(fs::path root) {
  root = root.lexically_normal();
  return root.has_filename() || !root.has_parent_path() ? root : root.parent_path();
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Number(double value) {
  return std::isfinite(value) ? fmt::format("{:.3f}", value) : std::string();
}

}  // namespace

const std::vector<SuiteLocation>& SuiteLocations() {
  // id, name, split, lanes, width, parallel, taper, radius, ramp length, ramp offset, exit after,
  // heading
  static const std::vector<SuiteLocation> kLocations = [] {
    const Layout layouts[] = {
        {11, "long_straight", "dev", 2, 3.75, 300.0, 60.0, kInfinity, 200.0, 40.0, 0.0, 0.2},
        {12, "short_left_curve", "dev", 2, 3.5, 100.0, 50.0, 600.0, 140.0, 45.0, 0.0, -0.4},
        {13, "three_lane_right_curve", "dev", 3, 3.75, 200.0, 70.0, -800.0, 180.0, 40.0, 0.0,
         0.6},
        {14, "weaving_straight", "dev", 2, 3.75, 150.0, 50.0, kInfinity, 160.0, 35.0, 120.0, 0.0},
        {15, "three_lane_short", "test", 3, 3.5, 80.0, 40.0, kInfinity, 140.0, 50.0, 0.0, -0.2},
        {16, "long_left_curve", "test", 2, 3.6, 250.0, 80.0, 1500.0, 200.0, 30.0, 0.0, 0.4},
        {17, "tight_right_curve", "test", 2, 3.75, 150.0, 60.0, -500.0, 220.0, 25.0, 0.0, 0.9},
        {18, "three_lane_weaving", "test", 3, 3.75, 180.0, 60.0, 900.0, 180.0, 40.0, 150.0,
         -0.6},
    };
    std::vector<SuiteLocation> locations;
    for (const Layout& l : layouts) locations.push_back({MakeLocation(l), l.split});
    return locations;
  }();
  return kLocations;
}

const std::vector<TrafficRegime>& SuiteRegimes() {
  static const std::vector<TrafficRegime> kRegimes = [] {
    std::vector<TrafficRegime> regimes(4);
    TrafficRegime& free = regimes[0];
    free.name = "free";
    free.lane_flow = 600.0;
    free.ramp_flow = 400.0;
    free.car_speed = 33.0;
    free.initial_speed = 30.0;
    free.truck_share = 0.06;
    free.ramp_speed = 24.0;
    TrafficRegime& dense = regimes[1];
    dense.name = "dense";
    dense.lane_flow = 1600.0;
    dense.ramp_flow = 600.0;
    dense.car_speed = 31.0;
    dense.initial_speed = 24.0;
    dense.truck_share = 0.08;
    dense.ramp_speed = 22.0;
    TrafficRegime& congested = regimes[2];
    congested.name = "congested";
    congested.lane_flow = 1800.0;
    congested.ramp_flow = 700.0;
    congested.car_speed = 30.0;
    congested.initial_speed = 7.0;
    congested.truck_share = 0.08;
    congested.ramp_speed = 12.0;
    congested.coop_scale = 1.5;
    congested.bottleneck_speed = 7.0;
    congested.bottleneck_amplitude = 6.0;
    congested.bottleneck_period = 50.0;
    TrafficRegime& trucks = regimes[3];
    trucks.name = "trucks";
    trucks.lane_flow = 1300.0;
    trucks.ramp_flow = 600.0;
    trucks.car_speed = 32.0;
    trucks.initial_speed = 25.0;
    trucks.truck_share = 0.18;
    trucks.platoon_min = 2;
    trucks.platoon_max = 4;
    trucks.ramp_speed = 22.0;
    return regimes;
  }();
  return kRegimes;
}

std::vector<SuiteRecording> SuiteRecordings() {
  std::vector<SuiteRecording> recordings;
  for (int l = 0; l < static_cast<int>(SuiteLocations().size()); ++l) {
    for (int r = 0; r < static_cast<int>(SuiteRegimes().size()); ++r) {
      recordings.push_back({100 + 4 * l + r, l, r});
    }
  }
  return recordings;
}

Difficulty SuiteDifficulty(const mining::MergeRecord& m) {
  Difficulty d;
  if (m.density_veh_per_km >= 40.0) {
    d.points += 2;
  } else if (m.density_veh_per_km >= 20.0) {
    d.points += 1;
  }
  const double gap = std::min(m.front_gap_m.value_or(kInfinity), m.rear_gap_m.value_or(kInfinity));
  if (gap < 12.0) {
    d.points += 2;
  } else if (gap < 25.0) {
    d.points += 1;
  }
  if (m.accel_left_at_merge_m < 0.0) {
    d.points += 2;
  } else if (m.accel_left_at_merge_m < 0.5 * m.accel_lane_parallel_m) {
    d.points += 1;
  }
  if (m.target_lane_mean_speed_mps) {
    const double dv = std::abs(*m.target_lane_mean_speed_mps - m.ego_speed_mps);
    if (dv >= 8.0) {
      d.points += 2;
    } else if (dv >= 4.0) {
      d.points += 1;
    }
  }
  d.tier = d.points <= 2 ? "easy" : d.points <= 4 ? "medium" : "hard";
  return d;
}

void WriteSuiteMaps(const fs::path& dataset) {
  for (const SuiteLocation& location : SuiteLocations()) {
    synthetic::WriteLanelet2Osm(synthetic::SyntheticLocation(location.params),
                                synthetic::MapPathIn(dataset, location.params));
  }
}

GeneratedSuiteRecording GenerateSuiteRecording(const SuiteRecording& spec, const fs::path& dataset,
                                               const SuiteParams& params) {
  const SuiteLocation& location = SuiteLocations()[spec.location];
  const TrafficRegime& regime = SuiteRegimes()[spec.regime];
  const synthetic::SyntheticLocation geometry(location.params);
  const mining::MinerMap miner_map(synthetic::LoadedRoadOf(geometry));
  std::string reasons;
  for (int attempt = 0; attempt < params.max_attempts; ++attempt) {
    std::mt19937_64 rng = sampling::AttemptGenerator(params.seed, spec.recording_id, attempt);
    try {
      synthetic::SuiteRecordingParams sim_params;
      sim_params.recording_id = spec.recording_id;
      sim_params.duration = params.duration_s;
      synthetic::SuiteTraffic traffic(geometry, regime, sim_params, rng);
      traffic.Run();
      synthetic::TrackWriterParams writer;
      writer.recording_id = spec.recording_id;
      writer.frame_rate = sim_params.frame_rate;
      writer.duration = sim_params.duration;
      synthetic::WrittenTracks written =
          synthetic::WriteTracks(geometry, traffic.agents(), writer, rng);
      WriteRecording(written.recording, dataset / "data", spec.recording_id);
      GeneratedSuiteRecording outcome;
      outcome.mined = mining::MineRecording(written.recording, miner_map);
      outcome.attempt = attempt;
      for (const synthetic::MergerRecord& m : traffic.mergers()) {
        ++outcome.mergers;
        if (m.lc_start_time >= 0.0) {
          ++outcome.lane_changes;
          outcome.mean_urgency += m.urgency;
        }
      }
      if (outcome.lane_changes > 0) outcome.mean_urgency /= outcome.lane_changes;
      return outcome;
    } catch (const synthetic::GenerationError& e) {
      reasons += fmt::format("\n  attempt {}: {}", attempt, e.what());
    }
  }
  throw synthetic::GenerationError(fmt::format("suite recording {} ({}, {}): every attempt "
                                               "failed:{}",
                                               spec.recording_id, location.params.location_name,
                                               regime.name, reasons));
}

SuiteBuildResult BuildSuite(const fs::path& root_in, const SuiteParams& params) {
  const auto begin = std::chrono::steady_clock::now();
  const fs::path root = WithoutTrailingSeparator(root_in);
  const fs::path dataset = root / "dataset";
  const fs::path scenarios = root / "scenarios";
  // Everything is made anew: nothing of an earlier or interrupted build may stay behind.
  fs::remove(root / "BUILT");
  fs::remove(root / "manifest.txt");
  fs::remove_all(scenarios);
  fs::remove_all(dataset);
  WriteSuiteMaps(dataset);
  fs::create_directories(scenarios);
  const std::vector<SuiteRecording> recordings = SuiteRecordings();
  std::vector<GeneratedSuiteRecording> outcomes(recordings.size());
  std::vector<std::string> errors(recordings.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  auto worker = [&] {
    for (std::size_t i = next++; i < recordings.size(); i = next++) {
      try {
        outcomes[i] = GenerateSuiteRecording(recordings[i], dataset, params);
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
      const int finished = ++done;
      if (params.progress) {
        try {  // a failing progress line must not take the build (or the process) down
          const double elapsed =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
          const double eta =
              elapsed / finished * (static_cast<double>(recordings.size()) - finished);
          std::lock_guard<std::mutex> lock(progress_mutex);
          const GeneratedSuiteRecording& o = outcomes[i];
          params.progress(fmt::format(
              "suite: {}/{} recordings, {:.0f} s elapsed, ETA {:.0f} s (recording {}: attempt {}, "
              "{} mergers, {} lane changes at mean urgency {:.2f}, {} merges mined)",
              finished, recordings.size(), elapsed, eta, recordings[i].recording_id, o.attempt,
              o.mergers, o.lane_changes, o.mean_urgency, o.mined.merges.size()));
        } catch (...) {
        }
      }
    }
  };
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const unsigned threads = params.threads > 0 ? static_cast<unsigned>(params.threads) : hardware;
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < std::min<unsigned>(threads, recordings.size()); ++k) {
    pool.emplace_back(worker);
  }
  for (std::thread& t : pool) t.join();
  for (const std::string& error : errors) {
    if (!error.empty()) throw synthetic::GenerationError(error);
  }

  // Scenarios and the index, in recording order.
  SuiteBuildResult result;
  result.recordings = static_cast<int>(recordings.size());
  result.skipped.assign(mining::kNumSkipReasons, 0);
  std::string index;
  std::vector<std::string> columns = mining::IndexColumns();
  for (const char* extra : {"site", "regime", "split", "difficulty", "tier"}) {
    columns.emplace_back(extra);
  }
  for (std::size_t i = 0; i < columns.size(); ++i) index += (i > 0 ? "," : "") + columns[i];
  index += '\n';
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    const SuiteLocation& location = SuiteLocations()[recordings[i].location];
    const TrafficRegime& regime = SuiteRegimes()[recordings[i].regime];
    const mining::RecordingMergeResult& mined = outcomes[i].mined;
    result.ramp_tracks += mined.ramp_tracks;
    for (const auto& [reason, count] : mined.skipped) {
      result.skipped[static_cast<int>(reason)] += count;
    }
    for (const mining::MergeRecord& merge : mined.merges) {
      const Difficulty difficulty = SuiteDifficulty(merge);
      const std::string site = fmt::format("L{}_{}", location.params.location_id,
                                           location.params.location_name);
      const std::string name =
          fmt::format("L{}_{}_t{}", location.params.location_id, regime.name, merge.ego_track_id);
      const std::string file = name + ".yaml";
      const std::string description = fmt::format(
          "suite: {} ({}), {} traffic, recording {}, track {}; human's lane change after {:.1f} s; "
          "tier {}",
          site, location.split, regime.name, merge.recording_id, merge.ego_track_id,
          merge.human_merge_time_s, difficulty.tier);
      std::string yaml = mining::MergeScenarioYaml(merge, name, description, "../dataset");
      // Labels (experiments group tables by location, regime and tier); a feature without a
      // value (no leader, no follower) is left out.
      yaml += fmt::format("labels:\n  location: {}\n  regime: {}\n  tier: {}\n  split: {}\n"
                          "  difficulty: {}\n",
                          site, regime.name, difficulty.tier, location.split, difficulty.points);
      if (std::isfinite(merge.density_veh_per_km)) {
        yaml += fmt::format("  density_veh_per_km: {}\n", Number(merge.density_veh_per_km));
      }
      if (merge.target_lane_mean_speed_mps) {
        yaml += fmt::format("  speed_difference_mps: {}\n",
                            Number(*merge.target_lane_mean_speed_mps - merge.ego_speed_mps));
      }
      if (merge.front_gap_m) yaml += fmt::format("  front_gap_m: {}\n", Number(*merge.front_gap_m));
      if (merge.rear_gap_m) yaml += fmt::format("  rear_gap_m: {}\n", Number(*merge.rear_gap_m));
      yaml += fmt::format("  accel_left_at_merge_m: {}\n", Number(merge.accel_left_at_merge_m));
      WriteFileAtomically(scenarios / file, yaml);
      // The miner's row under the suite's scenario name.
      const std::string row = mining::IndexRow(merge, file);
      index += name + row.substr(row.find(',')) +
               fmt::format(",{},{},{},{},{}\n", site, regime.name, location.split,
                           difficulty.points, difficulty.tier);
      ++result.scenarios;
    }
  }
  WriteFileAtomically(scenarios / "index.csv", index);
  const std::string manifest = ManifestText(root);
  WriteFileAtomically(root / "manifest.txt", manifest);
  WriteFileAtomically(root / "BUILT", fmt::format("{:016x}\n", StableHash(manifest)));
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return result;
}

std::uint64_t HashFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::uint64_t hash = kStableHashStart;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto n = static_cast<std::size_t>(in.gcount());
    hash = StableHashAppend(hash, std::string_view(buffer.data(), n));
  }
  return hash;
}

std::string ManifestText(const fs::path& root) {
  std::vector<std::string> lines;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    const std::string relative = entry.path().lexically_relative(root).generic_string();
    const std::string extension = entry.path().extension().string();
    if (relative == "manifest.txt" || relative == "BUILT" || extension == ".tmp" ||
        extension == ".lock") {
      continue;
    }
    lines.push_back(fmt::format("{:016x} {} {}", HashFile(entry.path()), entry.file_size(),
                                relative));
  }
  std::sort(lines.begin(), lines.end(), [](const std::string& a, const std::string& b) {
    return a.substr(a.find(' ', 17) + 1) < b.substr(b.find(' ', 17) + 1);
  });
  std::string text;
  for (const std::string& line : lines) text += line + '\n';
  return text;
}

std::vector<std::string> CompareManifest(const std::string& expected_manifest,
                                         const fs::path& root) {
  auto parse = [](const std::string& text) {
    std::map<std::string, std::string> entries;  // path -> "hash size"
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      const std::size_t second = line.find(' ', 17);
      if (second == std::string::npos) continue;
      entries[line.substr(second + 1)] = line.substr(0, second);
    }
    return entries;
  };
  const auto expected = parse(expected_manifest);
  const auto actual = parse(ManifestText(root));
  std::vector<std::string> differences;
  for (const auto& [path, value] : expected) {
    const auto it = actual.find(path);
    if (it == actual.end()) {
      differences.push_back(path + ": missing");
    } else if (it->second != value) {
      differences.push_back(fmt::format("{}: {} instead of {}", path, it->second, value));
    }
  }
  for (const auto& [path, value] : actual) {
    if (!expected.count(path)) differences.push_back(path + ": not in the manifest");
  }
  return differences;
}

SuiteCacheLock::SuiteCacheLock(const fs::path& root_in) {
  // A file beside the cache: parallel commands (shards of one experiment) build it once and the
  // others wait.
  const fs::path root = WithoutTrailingSeparator(root_in);
  if (root.has_parent_path()) fs::create_directories(root.parent_path());
  const std::string path = root.string() + ".lock";
  fd_ = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open " + path);
  if (::flock(fd_, LOCK_EX) != 0) {
    ::close(fd_);
    throw std::runtime_error("cannot lock " + path);
  }
}

SuiteCacheLock::~SuiteCacheLock() {
  ::flock(fd_, LOCK_UN);
  ::close(fd_);
}

void EnsureSuite(const fs::path& root_in, const fs::path& expected_manifest,
                 const SuiteParams& params) {
  const fs::path root = WithoutTrailingSeparator(root_in);
  const std::string manifest = ReadText(expected_manifest);
  const std::string stamp = fmt::format("{:016x}\n", StableHash(manifest));
  const SuiteCacheLock lock(root);
  if (fs::exists(root / "BUILT") && ReadText(root / "BUILT") == stamp) return;
  BuildSuite(root, params);
  const std::vector<std::string> differences = CompareManifest(manifest, root);
  if (!differences.empty()) {
    fs::remove(root / "BUILT");
    std::string shown;
    for (std::size_t i = 0; i < std::min<std::size_t>(5, differences.size()); ++i) {
      shown += "\n  " + differences[i];
    }
    throw std::runtime_error(fmt::format(
        "the suite generated in {} differs from {} in {} files (a different compiler or "
        "standard library?):{}",
        root.string(), expected_manifest.string(), differences.size(), shown));
  }
}

}  // namespace merge::suite
