#pragma once
// The scenario suite: generated locations x traffic regimes, every merge in them a scenario, each
// with difficulty features and a tier, split by location into dev (tune here) and test (report
// only).
//
//   8 locations (SuiteLocations): acceleration lanes of 80-300 m, tapers of 40-80 m, left and
//     right curves (radius 500 m and up) and straight roads, 2 and 3 main lanes, lane widths
//     3.5-3.75 m, ramps joining at different angles, two with an exit close behind the entry
//     (weaving). Four are dev, four test.
//   4 regimes (SuiteRegimes): free flow (600 veh/h per main lane); dense (1,600 veh/h per main
//     lane plus 600 from the ramp: about 1,900 veh/h/lane past the entry of a two-lane road,
//     close to capacity); congested stop-and-go (1,800 veh/h per lane against a bottleneck past
//     the map whose desired speed oscillates between 1 and 13 m/s: queues and waves, 0 to about
//     57 km/h at the merge); heavy-vehicle platoons (18 % trucks in the right lane, in platoons
//     of 2-4). Ramp flows 400-700 veh/h.
//   One recording per (location, regime): recording id 100 + 4 * location + regime, 120 s at
//     25 Hz (synthetic/suite_traffic.h, written through the drone pipeline of
//     synthetic/track_writer.h).
//
// Every merge the miner (mining/merge_miner.h) finds is a scenario named
// L<location id>_<regime>_t<track> (e.g. L14_congested_t37), with the labels location, regime,
// tier, split, and the
// difficulty features in its YAML and in index.csv (mining columns + site, regime, split,
// difficulty, tier). Difficulty (SuiteDifficulty): points for
//   target-lane density   >= 20 veh/km: 1, >= 40: 2
//   smallest gap the human accepted (front or rear, bumper to bumper)   < 25 m: 1, < 12 m: 2
//   acceleration lane left at the human's lane change  < 50 % of its parallel part: 1, in the
//     taper (< 0): 2
//   speed difference |target-lane mean - human at the start|   >= 4 m/s: 1, >= 8 m/s: 2
// tier easy (0-2 points), medium (3-4), hard (5 and more).
//
// Layout below the cache root: dataset/ (maps/ and data/ as ExiD ships them), scenarios/
// (YAMLs and index.csv), manifest.txt (hash, size, path of every file), BUILT (the manifest's
// hash once the build is complete).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "scenarios/mining/merge_miner.h"
#include "scenarios/synthetic/location.h"
#include "scenarios/synthetic/suite_traffic.h"

namespace merge::suite {

struct SuiteLocation {
  synthetic::LocationParams params;
  std::string split;  ///< dev or test
};

const std::vector<SuiteLocation>& SuiteLocations();
const std::vector<synthetic::TrafficRegime>& SuiteRegimes();

struct SuiteRecording {
  int recording_id = 0;
  int location = 0;  ///< index into SuiteLocations()
  int regime = 0;    ///< index into SuiteRegimes()
};
std::vector<SuiteRecording> SuiteRecordings();

struct SuiteParams {
  std::uint64_t seed = 20261221;
  double duration_s = 120.0;  ///< per recording
  int threads = 0;           ///< 0: every core
  int max_attempts = 8;      ///< seeds tried per recording when boxes overlap
  /// Progress lines (recordings done / total, elapsed) go here when set.
  std::function<void(const std::string&)> progress;
};

/// Difficulty points of a mined merge (see the header comment) and its tier.
struct Difficulty {
  int points = 0;
  std::string tier;  ///< easy, medium, hard
};
Difficulty SuiteDifficulty(const mining::MergeRecord& merge);

/// Writes the eight locations' lanelet2 maps below dataset_root (maps/lanelet2/...).
void WriteSuiteMaps(const std::filesystem::path& dataset_root);

/// What generating one recording gave.
struct GeneratedSuiteRecording {
  mining::RecordingMergeResult mined;  ///< the miner's merges in it
  int attempt = 0;       ///< the seed attempt that had no overlapping boxes
  int mergers = 0;       ///< merging vehicles simulated (warm-up included)
  int lane_changes = 0;  ///< of them, changed lanes
  double mean_urgency = 0.0;  ///< of those lane changes (suite_traffic.h)
};
/// Generates one recording of the suite and writes it to dataset_root/data (its map must be
/// written separately, WriteSuiteMaps). Attempt k seeds std::seed_seq{seed & 0xffffffff,
/// seed >> 32, recording_id, k};
/// attempts whose simulation has overlapping boxes are discarded. Throws
/// synthetic::GenerationError when all params.max_attempts fail.
GeneratedSuiteRecording GenerateSuiteRecording(const SuiteRecording& recording,
                                               const std::filesystem::path& dataset_root,
                                               const SuiteParams& params = {});

struct SuiteBuildResult {
  int recordings = 0;
  int ramp_tracks = 0;
  int scenarios = 0;
  std::vector<int> skipped;  ///< per mining::SkipReason
  double seconds = 0.0;
};

/// Generates the suite into `root` (created; existing files replaced): maps, recordings,
/// scenario YAMLs, index.csv and manifest.txt, then BUILT. Deterministic in params.seed (and
/// duration_s): the same files on every machine. Throws synthetic::GenerationError when a
/// recording fails all its attempts, std::runtime_error for I/O errors.
SuiteBuildResult BuildSuite(const std::filesystem::path& root, const SuiteParams& params = {});

/// 64-bit FNV-1a (StableHash) of a file's bytes, read in chunks.
std::uint64_t HashFile(const std::filesystem::path& file);
/// "HASH SIZE PATH" lines (16 hex digits, bytes, path relative to root with '/'), sorted by
/// path, for every regular file below root except manifest.txt, BUILT and leftovers of an
/// interrupted write (*.tmp) or lock (*.lock).
std::string ManifestText(const std::filesystem::path& root);
/// The differences between a manifest and the files below root (empty: identical).
std::vector<std::string> CompareManifest(const std::string& expected_manifest,
                                         const std::filesystem::path& root);

/// The suite's cache as a command needs it: if root/BUILT does not name `expected_manifest`'s
/// hash, builds the suite there and checks it against the manifest (under an exclusive lock on
/// root + ".lock", so that parallel commands build it once). Throws std::runtime_error
/// naming the first differing files when the generated suite is not the committed one.
void EnsureSuite(const std::filesystem::path& root, const std::filesystem::path& expected_manifest,
                 const SuiteParams& params = {});

/// The exclusive lock EnsureSuite holds on root + ".lock" (a file beside the cache folder), for
/// other writers of a cache (generate_suite). Throws std::runtime_error if it cannot be taken.
class SuiteCacheLock {
 public:
  explicit SuiteCacheLock(const std::filesystem::path& root);
  ~SuiteCacheLock();
  SuiteCacheLock(const SuiteCacheLock&) = delete;
  SuiteCacheLock& operator=(const SuiteCacheLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace merge::suite
