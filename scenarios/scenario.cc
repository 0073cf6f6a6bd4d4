#include "scenarios/scenario.h"

#include <map>

#include "scenarios/road_builder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "scenarios/traffic_model.h"

namespace merge {

namespace fs = std::filesystem;

namespace {

ScenarioSpec LoadScenarioDocument(YAML::Node document, const fs::path& yaml_file) {
  ScenarioSpec spec;
  yaml::YamlLocations where(yaml_file.string());
  // The optional `traffic` override is taken out before the strict read of the other keys and
  // validated against the default traffic settings.
  if (document.IsMap()) {
    for (auto it = document.begin(); it != document.end(); ++it) {
      if (!it->first.IsScalar() || it->first.Scalar() != "traffic") continue;
      const int line = it->first.Mark().is_null() ? 0 : it->first.Mark().line + 1;
      spec.traffic = yaml::RawNode{it->second, yaml_file.string(), "traffic", line};
      where.Record("traffic", line);
      break;
    }
    if (spec.traffic.node.IsDefined()) document.remove("traffic");
  }
  yaml::LoadYamlNode(document, "", &where, &spec);
  ApplyTrafficOverride(TrafficSettings{}, spec.traffic);
  spec.source_file = yaml_file;

  fs::path root = spec.dataset_dir;
  if (root.is_relative()) root = yaml_file.parent_path() / root;
  std::error_code ec;
  root = fs::absolute(root, ec).lexically_normal();
  const std::string dir_text = fmt::format("'{}'", spec.dataset_dir.string());
  if (!fs::is_directory(root / "data", ec)) {
    where.Fail("dataset_dir", "a dataset folder holding data/ and maps/",
               fmt::format("{} (no folder {})", dir_text, (root / "data").string()));
  }
  const RecordingFiles files = RecordingFilesIn(root / "data", spec.recording_id);
  for (const fs::path* f : {&files.recording_meta, &files.tracks_meta, &files.tracks}) {
    if (!fs::is_regular_file(*f, ec)) {
      where.Fail("recording_id",
                 fmt::format("a recording of the dataset at {}", root.string()),
                 fmt::format("{} (missing file {})", spec.recording_id, f->string()));
    }
  }
  try {
    spec.dataset = LocateRecording(root, spec.recording_id);
  } catch (const RecordingFormatError& e) {
    where.Fail("dataset_dir", "a dataset folder with the recording's files and lanelet2 map",
               fmt::format("{} ({})", dir_text, e.what()));
  }

  const std::vector<TrackMeta> tracks =
      ReadTracksMeta(spec.dataset.files.tracks_meta, spec.recording_id);
  auto ego = std::find_if(tracks.begin(), tracks.end(), [&](const TrackMeta& t) {
    return t.track_id == spec.ego_track_id;
  });
  if (ego == tracks.end()) {
    where.Fail("ego_track_id",
               fmt::format("a track of recording {} ({} tracks in {})", spec.recording_id,
                           tracks.size(), spec.dataset.files.tracks_meta.string()),
               std::to_string(spec.ego_track_id));
  }
  spec.ego = *ego;
  if (spec.start_frame < ego->initial_frame || spec.start_frame > ego->final_frame) {
    where.Fail("start_frame",
               fmt::format("a frame in [{}, {}], where ego track {} exists", ego->initial_frame,
                           ego->final_frame, ego->track_id),
               std::to_string(spec.start_frame));
  }
  const double frame_rate = spec.dataset.meta.frame_rate;
  // In double: a huge duration_s must fail the check below, not overflow the int frame.
  const double end_frame = spec.start_frame + std::round(spec.duration_s * frame_rate);
  int last_frame = 0;
  for (const TrackMeta& t : tracks) last_frame = std::max(last_frame, t.final_frame);
  if (!(end_frame <= last_frame)) {
    where.Fail("duration_s",
               fmt::format("at most {} s (the recording's last frame is {}, start_frame {}, "
                           "{} Hz)",
                           yaml::FormatDouble((last_frame - spec.start_frame) / frame_rate),
                           last_frame, spec.start_frame, yaml::FormatDouble(frame_rate)),
               yaml::FormatDouble(spec.duration_s));
  }
  spec.end_frame = static_cast<int>(end_frame);
  spec.dataset_dir = root;
  spec.locations = where;
  return spec;
}

}  // namespace

ScenarioSpec LoadScenario(const fs::path& yaml_file) {
  return LoadScenarioDocument(yaml::ParseYamlFile(yaml_file), yaml_file);
}

ScenarioSpec ParseScenario(const std::string& yaml_text, const fs::path& source_file) {
  return LoadScenarioDocument(yaml::ParseYamlString(yaml_text, source_file.string()), source_file);
}

int TargetLane(const ScenarioSpec& spec, const Road& road) {
  const std::optional<int> lane = road.LaneOfLanelet(spec.target_lanelet_id);
  if (!lane) {
    const yaml::YamlLocations where = spec.locations.file().empty()
                                          ? yaml::YamlLocations(spec.source_file.string())
                                          : spec.locations;
    where.Fail("target_lanelet_id",
               fmt::format("a lanelet of {} ({} lanes)", spec.dataset.map.string(),
                           road.num_lanes()),
               std::to_string(spec.target_lanelet_id));
  }
  return *lane;
}

void CheckScenarioMaps(const std::vector<ScenarioSpec>& scenarios) {
  std::map<std::string, Road> roads;
  for (const ScenarioSpec& spec : scenarios) {
    const RecordingMeta& meta = spec.dataset.meta;
    const std::string key =
        fmt::format("{}@{},{}", spec.dataset.map.string(), meta.x_utm_origin, meta.y_utm_origin);
    auto it = roads.find(key);
    if (it == roads.end()) {
      try {
        it = roads.emplace(key, LoadRoad(spec.dataset.map.string(), meta.x_utm_origin,
                                         meta.y_utm_origin).road).first;
      } catch (const MapError& error) {
        throw MapError(fmt::format("{}: scenario '{}': {}", spec.source_file.string(), spec.name,
                                   error.what()));
      }
    }
    TargetLane(spec, it->second);
  }
}

}  // namespace merge
