#include "scenarios/scenario.h"

#include <map>

#include "recordings/lanelet2/road_builder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "scenarios/traffic_settings.h"

namespace merge {

namespace fs = std::filesystem;

namespace {

int KeyLine(const YAML::Node& key) { return key.Mark().is_null() ? 0 : key.Mark().line + 1; }

// The optional `labels` mapping: scalar values kept as their text, in file order.
std::vector<std::pair<std::string, std::string>> ReadLabels(const YAML::Node& node,
                                                            yaml::YamlLocations* where) {
  if (!node.IsMap()) {
    where->Fail("labels", "a mapping of label names to values", yaml::internal::Describe(node));
  }
  std::vector<std::pair<std::string, std::string>> labels;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const int line = KeyLine(it->first);
    if (!it->first.IsScalar()) {
      where->Record("labels.<key>", line);
      where->Fail("labels.<key>", "a label name (a scalar key)",
                  yaml::internal::Describe(it->first));
    }
    const std::string key = "labels." + it->first.Scalar();
    where->Record(key, line);
    if (!it->second.IsScalar()) {
      where->Fail(key, "a scalar (text or a number)", yaml::internal::Describe(it->second));
    }
    const std::string name = it->first.Scalar();
    const bool repeated = std::any_of(labels.begin(), labels.end(),
                                      [&](const auto& label) { return label.first == name; });
    if (repeated) where->Fail(key, "each label once", "a repeated label");
    labels.emplace_back(name, it->second.Scalar());
  }
  return labels;
}

ScenarioSpec LoadScenarioDocument(YAML::Node document, const fs::path& yaml_file) {
  ScenarioSpec spec;
  yaml::YamlLocations where(yaml_file.string());
  // The optional `traffic` override and `labels` are taken out before the strict read of the
  // other keys; the override is validated against the default traffic settings.
  if (document.IsMap()) {
    bool traffic = false;
    std::optional<YAML::Node> labels;
    for (auto it = document.begin(); it != document.end(); ++it) {
      if (!it->first.IsScalar()) continue;
      const std::string& key = it->first.Scalar();
      const int line = KeyLine(it->first);
      if (key == "traffic" && !traffic) {
        traffic = true;
        spec.traffic = yaml::RawNode{it->second, yaml_file.string(), "traffic", line};
        where.Record("traffic", line);
      } else if (key == "labels" && !labels) {
        labels = it->second;
        where.Record("labels", line);
      }
    }
    if (traffic) document.remove("traffic");
    if (labels) {
      spec.labels = ReadLabels(*labels, &where);
      document.remove("labels");
    }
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

std::string ScenarioSpec::Label(const std::string& key) const {
  for (const auto& [name, value] : labels) {
    if (name == key) return value;
  }
  return std::string();
}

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
