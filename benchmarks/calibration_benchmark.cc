// The driver calibration's cost (issue 33: a 120 s suite recording in under 2 s on one core): the
// fit of every track of one recording, without the cache. The recording is the suite's 120 s
// recording 101 (a dense location) when the suite cache has been built (cache/suite, by
// run_experiment or generate_suite), else the shipped recording 94 (the paper's dense scenario).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "recordings/exid/exid_recording.h"
#include "recordings/lanelet2/road_builder.h"
#include "simulation/driver_calibration.h"

namespace merge {
namespace {

struct Input {
  Recording recording;
  Road road;
};

const Input& TheInput() {
  static const Input input = [] {
    const std::filesystem::path source(MERGE_SOURCE_DIR);
    const std::filesystem::path suite = source / "cache" / "suite" / "dataset";
    const bool have_suite = std::filesystem::exists(suite / "data" / "101_tracks.csv");
    const DatasetRecording dataset = LocateRecording(
        have_suite ? suite : source / "data" / "exid_synthetic", have_suite ? 101 : 94);
    Input in;
    in.recording = ReadRecording(dataset.files);
    in.road =
        LoadRoad(dataset.map.string(), dataset.meta.x_utm_origin, dataset.meta.y_utm_origin).road;
    return in;
  }();
  return input;
}

void BM_CalibrateRecording(benchmark::State& state) {
  const Input& input = TheInput();
  DriverCalibration calibration;
  for (auto _ : state) {
    calibration = CalibrateDrivers(input.recording, input.road);
    benchmark::DoNotOptimize(calibration);
  }
  double rmse = 0.0;
  for (const CalibratedDriver& d : calibration.drivers) rmse += d.fitted() ? d.position_rmse : 0.0;
  state.counters["recording"] = input.recording.meta().recording_id;
  state.counters["duration_s"] = input.recording.meta().duration;
  state.counters["tracks"] = static_cast<double>(calibration.drivers.size());
  state.counters["fitted"] = calibration.num_fitted();
  state.counters["mean_rmse_m"] = rmse / std::max(1, calibration.num_fitted());
}
BENCHMARK(BM_CalibrateRecording)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace merge

BENCHMARK_MAIN();
