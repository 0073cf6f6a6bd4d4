// The ExiD dataset's column lists, file names and folder layout (exid_recording.h).
#include "recordings/exid/exid_recording.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <string>
#include <system_error>
#include <vector>

namespace merge {

namespace fs = std::filesystem;

namespace {

constexpr std::array<std::string_view, 15> kRecordingMetaColumns = {
    "recordingId", "locationId",  "frameRate",   "speedLimit",  "weekday",
    "startTime",   "duration",    "numTracks",   "numVehicles", "numVRUs",
    "latLocation", "lonLocation", "xUtmOrigin",  "yUtmOrigin",  "orthoPxToMeter"};

constexpr std::array<std::string_view, 8> kTracksMetaColumns = {
    "recordingId", "trackId", "initialFrame", "finalFrame",
    "numFrames",   "width",   "length",       "class"};

constexpr std::array<std::string_view, 39> kTracksColumns = {
    "recordingId",      "trackId",         "frame",           "trackLifetime",
    "xCenter",          "yCenter",         "heading",         "width",
    "length",           "xVelocity",       "yVelocity",       "xAcceleration",
    "yAcceleration",    "lonVelocity",     "latVelocity",     "lonAcceleration",
    "latAcceleration",  "traveledDistance", "latLaneCenterOffset", "laneWidth",
    "laneletId",        "laneChange",      "lonLaneletPos",   "laneletLength",
    "leadDHW",          "leadDV",          "leadTHW",         "leadTTC",
    "leadId",           "rearId",          "leftLeadId",      "leftRearId",
    "leftAlongsideId",  "rightLeadId",     "rightRearId",     "rightAlongsideId",
    "odrRoadId",        "odrSectionNo",    "odrLaneId"};

}  // namespace

std::span<const std::string_view> RecordingMetaColumns() { return kRecordingMetaColumns; }
std::span<const std::string_view> TracksMetaColumns() { return kTracksMetaColumns; }
std::span<const std::string_view> TracksColumns() { return kTracksColumns; }

std::string RecordingPrefix(int recording_id) { return fmt::format("{:02d}", recording_id); }

RecordingFiles RecordingFilesIn(const fs::path& data_folder, int recording_id) {
  const std::string prefix = RecordingPrefix(recording_id);
  return RecordingFiles{data_folder / (prefix + "_recordingMeta.csv"),
                        data_folder / (prefix + "_tracksMeta.csv"),
                        data_folder / (prefix + "_tracks.csv")};
}

// ---- Dataset layout ----------------------------------------------------------------------------

fs::path LocateLanelet2Map(const fs::path& dataset_root, int location_id) {
  const fs::path maps = dataset_root / "maps" / "lanelet2";
  const std::string prefix = fmt::format("{}_", location_id);
  const std::string file_name = fmt::format("location{}.osm", location_id);
  std::error_code ec;
  if (!fs::is_directory(maps, ec)) {
    throw RecordingFormatError(maps.string(), 0, "",
                               fmt::format("missing folder (looked for the lanelet2 map of "
                                           "location {}: {}_<name>/{})",
                                           location_id, location_id, file_name));
  }
  std::vector<fs::path> found;
  for (const auto& entry : fs::directory_iterator(maps, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.rfind(prefix, 0) == 0 &&
        fs::is_regular_file(entry.path() / file_name)) {
      found.push_back(entry.path() / file_name);
    }
  }
  if (found.empty()) {
    throw RecordingFormatError(maps.string(), 0, "",
                               fmt::format("no lanelet2 map for location {} (expected {}<name>/{})",
                                           location_id, prefix, file_name));
  }
  if (found.size() > 1) {
    std::sort(found.begin(), found.end());
    throw RecordingFormatError(
        maps.string(), 0, "",
        fmt::format("two lanelet2 maps for location {}: {} and {}", location_id,
                    found[0].string(), found[1].string()));
  }
  return found.front();
}

DatasetRecording LocateRecording(const fs::path& dataset_root, int recording_id) {
  DatasetRecording out;
  out.files = RecordingFilesIn(dataset_root / "data", recording_id);
  for (const fs::path* file :
       {&out.files.recording_meta, &out.files.tracks_meta, &out.files.tracks}) {
    std::error_code ec;
    if (!fs::is_regular_file(*file, ec)) {
      throw RecordingFormatError(file->string(), 0, "",
                                 fmt::format("missing file (recording {} of the dataset at {})",
                                             recording_id, dataset_root.string()));
    }
  }
  out.meta = ReadRecordingMeta(out.files.recording_meta);
  if (out.meta.recording_id != recording_id) {
    throw RecordingFormatError(out.files.recording_meta.string(), 2, "recordingId",
                               fmt::format("expected {} (from the file name), got {}",
                                           recording_id, out.meta.recording_id));
  }
  out.map = LocateLanelet2Map(dataset_root, out.meta.location_id);
  return out;
}

}  // namespace merge
