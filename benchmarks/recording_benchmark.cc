// Loading speed of the exiD recording reader. A synthetic recording of about one million rows
// (2000 tracks x 500 frames, values with the dataset's typical precision, one or two lanelets per
// row) is written once with WriteRecording into a temporary folder; BM_ReadRecording then times
// ReadRecording and reports rows/s. BM_StateAt (whole row), BM_RowAtPosition (row index plus
// three columns) and BM_RowsAtFrame time the queries the simulator makes every step.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <random>

#include "recordings/exid/exid_recording.h"
#include "utilities/yaml_fields.h"

namespace merge {
namespace {

namespace fs = std::filesystem;

constexpr int kTracks = 2000;
constexpr int kFramesPerTrack = 500;
constexpr int kRecordingId = 1;

double Round(double value, double scale) { return std::round(value * scale) / scale; }

Recording MakeLargeRecording() {
  const RecordingMeta meta{.recording_id = kRecordingId,
                           .location_id = 7,
                           .frame_rate = 25.0,
                           .speed_limit = -1.0,
                           .weekday = "Tuesday",
                           .start_time = "8",
                           .duration = (kTracks * 10 + kFramesPerTrack) / 25.0,
                           .num_tracks = kTracks,
                           .num_vehicles = kTracks,
                           .x_utm_origin = 352000.0,
                           .y_utm_origin = 5645000.0,
                           .ortho_px_to_meter = 0.0127};
  std::vector<TrackMeta> tracks;
  TrackColumns rows;
  rows.Reserve(static_cast<std::size_t>(kTracks) * kFramesPerTrack);
  std::mt19937_64 rng(20240601);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int t = 0; t < kTracks; ++t) {
    const bool truck = t % 7 == 0;
    const TrackMeta m{t, t * 10, t * 10 + kFramesPerTrack - 1, kFramesPerTrack,
                      truck ? 2.55 : 1.92, truck ? 12.1 : 4.61, truck ? "truck" : "car"};
    tracks.push_back(m);
    const double speed = 20.0 + 8.0 * (t % 5) / 4.0;
    const double lane_y = -3.75 * (t % 3);
    for (int k = 0; k < kFramesPerTrack; ++k) {
      const std::vector<double> offset = {Round(0.2 * noise(rng), 1e4)};
      const std::vector<double> offsets = {offset[0], Round(offset[0] - 3.75, 1e4)};
      const std::vector<double> width = {3.75};
      const std::vector<double> widths = {3.75, 3.5};
      const std::vector<std::int64_t> lanelet = {1000 + k / 100};
      const std::vector<std::int64_t> lanelets = {1000 + k / 100, 1100 + k / 100};
      const std::vector<double> pos = {Round(0.04 * speed * (k % 100), 1e4)};
      const std::vector<double> poss = {pos[0], Round(pos[0] + 0.5, 1e4)};
      const std::vector<double> len = {Round(0.04 * speed * 100, 1e4)};
      const std::vector<double> lens = {len[0], 80.0};
      const bool two = (k % 100) > 95;
      const std::vector<int> no_alongside;
      TrackRow r;
      r.track_id = t;
      r.frame = m.initial_frame + k;
      r.track_lifetime = k;
      r.x_center = Round(-200.0 + 0.04 * speed * k, 1e5);
      r.y_center = Round(lane_y + 0.01 * noise(rng), 1e5);
      r.heading = yaml::DegreesToRadians(Round(359.5 + 0.3 * noise(rng), 1e3));
      r.width = m.width;
      r.length = m.length;
      r.x_velocity = Round(speed + 0.05 * noise(rng), 1e5);
      r.y_velocity = Round(0.05 * noise(rng), 1e5);
      r.x_acceleration = Round(0.1 * noise(rng), 1e5);
      r.y_acceleration = Round(0.05 * noise(rng), 1e5);
      r.lon_velocity = r.x_velocity;
      r.lat_velocity = r.y_velocity;
      r.lon_acceleration = r.x_acceleration;
      r.lat_acceleration = r.y_acceleration;
      r.traveled_distance = Round(0.04 * speed * k, 1e5);
      r.lat_lane_center_offset = two ? offsets : offset;
      r.lane_width = two ? widths : width;
      r.lanelet_id = two ? lanelets : lanelet;
      r.lane_change = 0;
      r.lon_lanelet_pos = two ? poss : pos;
      r.lanelet_length = two ? lens : len;
      r.lead_dhw = Round(30.0 + noise(rng), 1e4);
      r.lead_dv = Round(0.5 * noise(rng), 1e4);
      r.lead_thw = Round(r.lead_dhw / speed, 1e4);
      r.lead_ttc = -1;
      r.lead_id = t > 2 ? t - 3 : -1;
      r.rear_id = t + 3 < kTracks ? t + 3 : -1;
      r.left_alongside_id = no_alongside;
      r.right_alongside_id = no_alongside;
      r.odr_road_id = 3;
      r.odr_section_no = 0;
      r.odr_lane_id = -1 - (t % 3);
      rows.AppendRow(r);
    }
  }
  return Recording(meta, std::move(tracks), std::move(rows));
}

/// Writes the large recording once per process and removes it at exit.
class LargeRecordingFiles {
 public:
  LargeRecordingFiles()
      : dir_(fs::temp_directory_path() /
             ("merge_recording_benchmark_" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    WriteRecording(MakeLargeRecording(), dir_, kRecordingId);
  }
  ~LargeRecordingFiles() { fs::remove_all(dir_); }
  RecordingFiles files() const { return RecordingFilesIn(dir_, kRecordingId); }
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

const LargeRecordingFiles& Files() {
  static const LargeRecordingFiles files;  // removed at exit
  return files;
}

void BM_ReadRecording(benchmark::State& state) {
  const RecordingFiles files = Files().files();
  std::size_t rows = 0;
  for (auto _ : state) {
    Recording r = ReadRecording(files);
    rows = r.num_rows();
    benchmark::DoNotOptimize(r.rows().x_center.data());
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(rows),
                                                    benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB"] = static_cast<double>(fs::file_size(files.tracks)) / 1e6;
}
BENCHMARK(BM_ReadRecording)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_WriteRecording(benchmark::State& state) {
  const Recording r = ReadRecording(Files().files());
  const fs::path out = Files().dir() / "write";
  for (auto _ : state) WriteRecording(r, out, kRecordingId);
  state.counters["rows_per_s"] =
      benchmark::Counter(static_cast<double>(r.num_rows()),
                         benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WriteRecording)->Unit(benchmark::kMillisecond)->UseRealTime();

const Recording& Loaded() {
  static const Recording r = ReadRecording(Files().files());
  return r;
}

void BM_StateAt(benchmark::State& state) {
  const Recording& r = Loaded();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> track(0, kTracks - 1);
  std::uniform_int_distribution<int> offset(0, kFramesPerTrack - 1);
  for (auto _ : state) {
    const int t = track(rng);
    auto s = r.StateAt(t, t * 10 + offset(rng));
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_StateAt);

// The simulator's access pattern: the row, then the few columns it needs.
void BM_RowAtPosition(benchmark::State& state) {
  const Recording& r = Loaded();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> track(0, kTracks - 1);
  std::uniform_int_distribution<int> offset(0, kFramesPerTrack - 1);
  double sum = 0.0;
  for (auto _ : state) {
    const int t = track(rng);
    const std::optional<std::size_t> row = r.RowAt(t, t * 10 + offset(rng));
    sum += r.rows().x_center[*row] + r.rows().y_center[*row] + r.rows().heading[*row];
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(BM_RowAtPosition);

void BM_RowsAtFrame(benchmark::State& state) {
  const Recording& r = Loaded();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> frame(r.first_frame(), r.last_frame());
  double sum = 0.0;
  for (auto _ : state) {
    for (std::uint32_t row : r.RowsAtFrame(frame(rng))) sum += r.rows().x_center[row];
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(BM_RowsAtFrame);

}  // namespace
}  // namespace merge

BENCHMARK_MAIN();
