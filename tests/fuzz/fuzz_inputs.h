#pragma once
// The inputs of merge-bench's libFuzzer targets: one parse function per reader, used by the fuzz
// targets (tests/fuzz/fuzz_target.cc, one executable per entry of FuzzTargets()) and by the
// regression test that replays the seed corpora and every crashing input found so far
// (tests/fuzz/fuzz_regression_test.cc, in every build).
//
// Contract of each function: the reader either accepts the input, or rejects it with its
// documented error type, whose message names the input:
//   lanelet2_map          MapError               (ParseLanelet2Map, then BuildRoad)
//   exid_recording_meta   RecordingFormatError   (ParseRecordingMeta)
//   exid_tracks_meta      RecordingFormatError   (ParseTracksMeta)
//   exid_tracks           RecordingFormatError   (ParseRecording, all three files)
//   scenario_yaml         yaml::YamlError, or RecordingFormatError / MapError naming a dataset
//                         file the scenario points at (ParseScenario)
//   experiment_config     as scenario_yaml (ParseExperimentConfig, which also constructs every
//                         planner; a planner's params error is a yaml::YamlError)
// A rejection is fine: the function returns Outcome{false, message}. Everything else is a
// finding and leaves the function: an exception of any other type (std::invalid_argument, a
// yaml-cpp exception, std::bad_alloc, ...), a FuzzInvariantError thrown here when an accepted
// result breaks a guarantee its header documents or an error message does not name the input,
// and, outside C++, a crash, hang, leak or sanitizer report. Under libFuzzer an escaping
// exception terminates the process, which the fuzzer reports as a crash with the input.
//
// Input formats:
//   lanelet2_map, exid_recording_meta, exid_tracks_meta, scenario_yaml, experiment_config: the
//     file's bytes.
//   exid_tracks: the three files of one recording, in the order recordingMeta, tracksMeta,
//     tracks, separated by lines holding only "===" (kSectionSeparator); missing sections are
//     empty files.
// The YAML targets resolve relative paths as if the input were a file in the source tree:
// scenario_yaml in configs/scenarios/ (so dataset_dir: ../../data/exid_synthetic works),
// experiment_config in configs/ (so scenarios/scenario1.yaml works).

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "experiments/experiment_config.h"
#include "recordings/exid/exid_recording.h"
#include "recordings/lanelet2/lanelet2_map.h"
#include "recordings/lanelet2/road_builder.h"
#include "scenarios/scenario.h"
#include "utilities/yaml_fields.h"

#ifndef MERGE_SOURCE_DIR
#error "MERGE_SOURCE_DIR (the repository root) must be defined"
#endif

namespace merge::fuzz {

/// What a reader made of one input.
struct Outcome {
  bool accepted = false;
  std::string error;  ///< what() of the documented error when rejected
};

/// A guarantee of a reader broken by an input it accepted or by the message of its rejection.
class FuzzInvariantError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

/// Separates the three files of an exid_tracks input.
inline constexpr std::string_view kSectionSeparator = "\n===\n";

/// The UTM origin of the shipped synthetic recordings (data/exid_synthetic, xUtmOrigin /
/// yUtmOrigin), so seeds derived from its map project near the local origin.
inline constexpr UtmOrigin kFuzzUtmOrigin{300000.0, 5630000.0};

namespace internal {

inline void Require(bool condition, std::string_view what) {
  if (!condition) throw FuzzInvariantError(std::string(what));
}

/// The documented error's message must name the input (its display name).
inline Outcome Rejected(const std::exception& error, std::string_view name) {
  const std::string message = error.what();
  Require(message.find(name) != std::string::npos,
          fmt::format("error message does not name the input '{}': {}", name, message));
  return Outcome{false, message};
}

inline void CheckRecordingMeta(const RecordingMeta& meta) {
  Require(meta.frame_rate > 0.0 && std::isfinite(meta.frame_rate),
          "accepted recordingMeta with a frameRate that is not a positive number");
}

inline void CheckTracksMeta(std::span<const TrackMeta> tracks) {
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    Require(i == 0 || tracks[i - 1].track_id < tracks[i].track_id,
            "tracksMeta not sorted by unique track id");
    Require(tracks[i].initial_frame <= tracks[i].final_frame && tracks[i].num_frames > 0,
            "accepted a track with finalFrame < initialFrame or numFrames <= 0");
    Require(tracks[i].initial_frame >= 0 && tracks[i].final_frame <= kMaxFrame,
            "accepted a frame outside [0, kMaxFrame]");
  }
}

}  // namespace internal

inline Outcome ParseLanelet2MapInput(std::string_view data) {
  constexpr std::string_view kName = "fuzz_input.osm";
  try {
    const Lanelet2Map map = ParseLanelet2Map(std::string(data), std::string(kName), kFuzzUtmOrigin);
    internal::Require(!map.lanelets.empty(), "accepted a map without lanelets");
    for (const auto& [id, lanelet] : map.lanelets) {
      internal::Require(map.LeftBound(id).size() >= 2 && map.RightBound(id).size() >= 2,
                        "accepted a lanelet bound with fewer than two points");
    }
    const Road road = BuildRoad(map);
    internal::Require(road.num_lanes() > 0, "built a road without lanes");
    for (const auto& [id, lanelet] : map.lanelets) {
      internal::Require(road.LaneOfLanelet(id).has_value(), "a lanelet belongs to no lane");
    }
    for (const Lane& lane : road.lanes()) {
      internal::Require(std::isfinite(lane.length()) && lane.length() > 0.0,
                        "built a lane whose length is not a positive number");
      for (const double p : {0.0, 0.5 * lane.length(), lane.length()}) {
        internal::Require(lane.Position(p).allFinite() && std::isfinite(lane.Width(p)) &&
                              lane.PositionFast(p).allFinite() && std::isfinite(lane.WidthFast(p)),
                          "a lane's centre or width is not finite on [0, length]");
      }
      const LanePoint on_lane = lane.Project(lane.Position(0.5 * lane.length()));
      internal::Require(std::isfinite(on_lane.p) && std::isfinite(on_lane.d),
                        "projecting a lane's own centre point gave a non-finite result");
    }
    return Outcome{true, ""};
  } catch (const MapError& e) {
    return internal::Rejected(e, kName);
  }
}

inline Outcome ParseRecordingMetaInput(std::string_view data) {
  constexpr std::string_view kName = "fuzz_recordingMeta.csv";
  try {
    internal::CheckRecordingMeta(ParseRecordingMeta(data, std::string(kName)));
    return Outcome{true, ""};
  } catch (const RecordingFormatError& e) {
    return internal::Rejected(e, kName);
  }
}

inline Outcome ParseTracksMetaInput(std::string_view data) {
  constexpr std::string_view kName = "fuzz_tracksMeta.csv";
  try {
    internal::CheckTracksMeta(ParseTracksMeta(data, std::string(kName)));
    return Outcome{true, ""};
  } catch (const RecordingFormatError& e) {
    return internal::Rejected(e, kName);
  }
}

/// Splits an exid_tracks input into its three sections.
inline std::array<std::string_view, 3> SplitSections(std::string_view data) {
  std::array<std::string_view, 3> sections{};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t end = i < 2 ? data.find(kSectionSeparator) : std::string_view::npos;
    if (end == std::string_view::npos) {
      sections[i] = data;
      break;
    }
    sections[i] = data.substr(0, end + 1);  // keep the section's final newline
    data.remove_prefix(end + kSectionSeparator.size());
  }
  return sections;
}

inline Outcome ParseTracksInput(std::string_view data) {
  const std::array<std::string_view, 3> sections = SplitSections(data);
  RecordingTexts texts{sections[0], sections[1], sections[2], "fuzz_recordingMeta.csv",
                       "fuzz_tracksMeta.csv", "fuzz_tracks.csv"};
  try {
    const Recording recording = ParseRecording(texts);
    internal::CheckRecordingMeta(recording.meta());
    internal::CheckTracksMeta(recording.tracks());
    // Every index of the recording must agree with its rows.
    std::size_t rows = 0;
    for (std::size_t i = 0; i < recording.tracks().size(); ++i) {
      const TrackMeta& track = recording.tracks()[i];
      const RowRange range = recording.TrackRows(static_cast<int>(i));
      internal::Require(range.size() == static_cast<std::size_t>(track.num_frames),
                        "a track's row range disagrees with numFrames");
      rows += range.size();
      for (const int frame : {track.initial_frame, track.final_frame}) {
        const std::optional<std::size_t> row = recording.RowAt(track.track_id, frame);
        internal::Require(row.has_value() && *row >= range.begin && *row < range.end &&
                              recording.rows().track_id[*row] == track.track_id &&
                              recording.rows().frame[*row] == frame,
                          "RowAt disagrees with the rows");
        internal::Require(recording.StateAt(track.track_id, frame).has_value(),
                          "StateAt misses a row");
      }
      internal::Require(!recording.RowAt(track.track_id, track.final_frame + 1).has_value(),
                        "RowAt finds a row after the track's final frame");
    }
    internal::Require(rows == recording.num_rows(), "track row ranges do not cover the rows");
    std::size_t at_frames = 0;
    for (int frame = recording.first_frame(); frame <= recording.last_frame(); ++frame) {
      for (const std::uint32_t row : recording.RowsAtFrame(frame)) {
        internal::Require(row < recording.num_rows() && recording.rows().frame[row] == frame,
                          "RowsAtFrame lists a row of another frame");
      }
      at_frames += recording.RowsAtFrame(frame).size();
    }
    internal::Require(at_frames == recording.num_rows(), "RowsAtFrame does not cover the rows");
    internal::Require(recording.RowsAtFrame(recording.last_frame() + 1).empty() &&
                          recording.RowsAtFrame(recording.first_frame() - 1).empty(),
                      "RowsAtFrame lists rows outside the recording");
    return Outcome{true, ""};
  } catch (const RecordingFormatError& e) {
    internal::Require(e.file() == texts.recording_meta_name || e.file() == texts.tracks_meta_name ||
                          e.file() == texts.tracks_name,
                      fmt::format("error names no input file: {}", e.what()));
    return Outcome{false, e.what()};
  }
}

inline Outcome ParseScenarioInput(std::string_view data) {
  const std::filesystem::path source =
      std::filesystem::path(MERGE_SOURCE_DIR) / "configs" / "scenarios" / "fuzz_input.yaml";
  try {
    const ScenarioSpec spec = ParseScenario(std::string(data), source);
    internal::Require(spec.duration_s > 0.0 && spec.end_frame >= spec.start_frame &&
                          spec.start_frame >= spec.ego.initial_frame &&
                          spec.start_frame <= spec.ego.final_frame,
                      "accepted a scenario whose frames are outside its ego track");
    return Outcome{true, ""};
  } catch (const yaml::YamlError& e) {
    return internal::Rejected(e, source.string());
  } catch (const RecordingFormatError& e) {
    return Outcome{false, e.what()};
  } catch (const MapError& e) {
    return Outcome{false, e.what()};
  }
}

inline Outcome ParseExperimentConfigInput(std::string_view data) {
  const std::filesystem::path source =
      std::filesystem::path(MERGE_SOURCE_DIR) / "configs" / "fuzz_input.yaml";
  try {
    const ExperimentConfig config = ParseExperimentConfig(std::string(data), source);
    internal::Require(!config.variants.empty() || config.planners.empty(),
                      "accepted planners but expanded no variant");
    return Outcome{true, ""};
  } catch (const yaml::YamlError& e) {
    // The config's own errors name it; a scenario file's errors name that file.
    internal::Require(!e.file().empty(), fmt::format("error names no file: {}", e.what()));
    return Outcome{false, e.what()};
  } catch (const RecordingFormatError& e) {
    return Outcome{false, e.what()};
  } catch (const MapError& e) {
    return Outcome{false, e.what()};
  }
}

/// One fuzz target: its name (the executable is <name>_fuzzer, its seeds tests/fuzz/corpus/<name>/,
/// its crashing inputs tests/fuzz/regressions/<name>/) and its parse function.
struct FuzzTarget {
  std::string_view name;
  Outcome (*parse)(std::string_view data);
};

/// GoogleTest prints a parameterised case's FuzzTarget by its name.
inline void PrintTo(const FuzzTarget& target, std::ostream* out) { *out << target.name; }

inline std::span<const FuzzTarget> FuzzTargets() {
  static constexpr std::array<FuzzTarget, 6> kTargets = {{
      {"lanelet2_map", &ParseLanelet2MapInput},
      {"exid_recording_meta", &ParseRecordingMetaInput},
      {"exid_tracks_meta", &ParseTracksMetaInput},
      {"exid_tracks", &ParseTracksInput},
      {"scenario_yaml", &ParseScenarioInput},
      {"experiment_config", &ParseExperimentConfigInput},
  }};
  return kTargets;
}

}  // namespace merge::fuzz
