// Speed of the merge miner (scenarios/mining/merge_miner.h) on a recording of one million
// tracks.csv rows, against Python's csv module reading the same file.
//
// The recording is the shipped recording 94 (data/exid_synthetic, location 7: a dense target
// lane and one merger) repeated back to back in time, with fresh track ids, until it has about
// one million rows: a recording of ~60 minutes with one merge every 48 s, written with all 36
// columns by WriteRecording into a temporary dataset beside a copy of the location's map.
//
// BM_MineLargeRecording times DatasetMiner::Mine (reading the columns the miner needs, then
// mining) on one core and reports:
//   rows_per_s     rows mined per second
//   python_csv_s   wall time of `python3 -c 'for row in csv.reader(f): pass'` on the same file
//                  (measured once, the best of two)
//   vs_python      mining time / python_csv_s (the requirement: at most 0.5)
//   peak_rss_x     peak resident memory of mining it once in a fresh process / the file's size
//                  (at most 3)
//   merges         merges found (the copies of track 18: one per copy)
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <limits>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "recordings/exid/exid_recording.h"
#include "scenarios/mining/merge_miner.h"

namespace merge {
namespace {

namespace fs = std::filesystem;

constexpr int kSourceRecording = 94;
constexpr int kRecordingId = 1;
constexpr std::size_t kTargetRows = 1'000'000;

class LargeDataset {
 public:
  LargeDataset()
      : root_(fs::temp_directory_path() /
              ("merge_miner_benchmark_" + std::to_string(::getpid()))) {
    fs::remove_all(root_);
    const fs::path source = fs::path(MERGE_SOURCE_DIR) / "data/exid_synthetic";
    fs::create_directories(root_ / "maps");
    fs::copy(source / "maps", root_ / "maps", fs::copy_options::recursive);
    const Recording base = ReadRecording(source / "data", kSourceRecording);
    const int span = base.last_frame() + 1;
    const int copies = static_cast<int>((kTargetRows + base.num_rows() - 1) / base.num_rows());
    RecordingMeta meta = base.meta();
    meta.recording_id = kRecordingId;
    meta.duration = copies * span / meta.frame_rate;
    meta.num_tracks = meta.num_vehicles = copies * static_cast<int>(base.tracks().size());
    std::vector<TrackMeta> tracks;
    TrackColumns rows;
    rows.Reserve(base.num_rows() * copies);
    const int id_stride = base.tracks().back().track_id + 1;
    for (int copy = 0; copy < copies; ++copy) {
      for (const TrackMeta& t : base.tracks()) {
        TrackMeta m = t;
        m.track_id += copy * id_stride;
        m.initial_frame += copy * span;
        m.final_frame += copy * span;
        tracks.push_back(m);
      }
      for (std::size_t r = 0; r < base.num_rows(); ++r) {
        TrackRow row = base.rows().Row(r);
        row.track_id += copy * id_stride;
        row.frame += copy * span;
        // Neighbour ids refer to the same copy.
        for (int* id : {&row.lead_id, &row.rear_id, &row.left_lead_id, &row.left_rear_id,
                        &row.right_lead_id, &row.right_rear_id}) {
          if (*id >= 0) *id += copy * id_stride;
        }
        rows.AppendRow(row);  // alongside lists stay as they are: the miner does not read them
      }
    }
    copies_ = copies;
    WriteRecording(Recording(meta, std::move(tracks), std::move(rows), base.has_odr_columns()),
                   root_ / "data", kRecordingId);
  }
  ~LargeDataset() { fs::remove_all(root_); }
  const fs::path& root() const { return root_; }
  int copies() const { return copies_; }
  fs::path tracks_file() const { return RecordingFilesIn(root_ / "data", kRecordingId).tracks; }

 private:
  fs::path root_;
  int copies_ = 0;
};

const LargeDataset& Dataset() {
  static const LargeDataset dataset;  // removed at exit
  return dataset;
}

// Wall time of Python's csv module reading the file (best of two); NaN without python3.
double PythonCsvSeconds(const fs::path& file) {
  double best = std::numeric_limits<double>::quiet_NaN();
  const std::string command = fmt::format(
      "python3 -c 'import csv,sys\nwith open(sys.argv[1], newline=\"\") as f:\n"
      "    for row in csv.reader(f): pass' '{}'",
      file.string());
  for (int attempt = 0; attempt < 2; ++attempt) {
    const auto begin = std::chrono::steady_clock::now();
    if (std::system(command.c_str()) != 0) return std::numeric_limits<double>::quiet_NaN();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    if (!(seconds >= best)) best = seconds;
  }
  return best;
}

// Peak resident memory of mining the recording once in a fresh process (this binary re-run
// with --mine-once, so the memory of building the dataset does not count) [bytes]; NaN on error.
double MiningPeakRssBytes(const fs::path& root) {
  const std::string command = fmt::format("'{}' --mine-once '{}'",
                                          fs::read_symlink("/proc/self/exe").string(),
                                          root.string());
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return std::numeric_limits<double>::quiet_NaN();
  long kilobytes = -1;
  if (std::fscanf(pipe, "%ld", &kilobytes) != 1) kilobytes = -1;
  if (::pclose(pipe) != 0 || kilobytes < 0) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(kilobytes) * 1024.0;
}

void BM_MineLargeRecording(benchmark::State& state) {
  const LargeDataset& dataset = Dataset();
  mining::DatasetMiner miner(dataset.root(), mining::MinerParams());
  std::size_t merges = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    const auto begin = std::chrono::steady_clock::now();
    const mining::RecordingMergeResult result = miner.Mine(kRecordingId);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    merges = result.merges.size();
    benchmark::DoNotOptimize(result.merges.data());
  }
  const double per_iteration = seconds / static_cast<double>(state.iterations());
  const double file_bytes = static_cast<double>(fs::file_size(dataset.tracks_file()));
  const double python = PythonCsvSeconds(dataset.tracks_file());
  const double rows = static_cast<double>(
      ReadRecording(RecordingFilesIn(dataset.root() / "data", kRecordingId),
                    ReadOptions{{"trackId"}})
          .num_rows());
  state.counters["rows"] = rows;
  state.counters["rows_per_s"] = rows / per_iteration;
  state.counters["MB"] = file_bytes / 1e6;
  state.counters["merges"] = static_cast<double>(merges);
  state.counters["copies"] = dataset.copies();
  state.counters["python_csv_s"] = python;
  state.counters["vs_python"] = per_iteration / python;
  state.counters["peak_rss_x"] = MiningPeakRssBytes(dataset.root()) / file_bytes;
}
BENCHMARK(BM_MineLargeRecording)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The read alone (the miner's columns), to see where the time goes.
void BM_ReadMinerColumns(benchmark::State& state) {
  const RecordingFiles files = RecordingFilesIn(Dataset().root() / "data", kRecordingId);
  ReadOptions options;
  options.columns = mining::MinerColumns();
  for (auto _ : state) {
    const Recording recording = ReadRecording(files, options);
    benchmark::DoNotOptimize(recording.rows().x_center.data());
  }
}
BENCHMARK(BM_ReadMinerColumns)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// --mine-once ROOT: mine recording 1 of ROOT once and print the peak resident set [KiB].
int MineOnce(const char* root) {
  mining::DatasetMiner miner(root, mining::MinerParams());
  const mining::RecordingMergeResult result = miner.Mine(kRecordingId);
  benchmark::DoNotOptimize(result.merges.data());
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("%ld\n", static_cast<long>(usage.ru_maxrss));
  return 0;
}

}  // namespace
}  // namespace merge

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--mine-once") return merge::MineOnce(argv[2]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
