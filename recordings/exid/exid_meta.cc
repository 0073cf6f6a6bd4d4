// Reading ExiD's recordingMeta and tracksMeta CSVs (exid_recording.h).
#include "recordings/exid/exid_recording.h"

#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "recordings/csv_cursor.h"
#include "recordings/exid/exid_tracks_meta_lines.h"

namespace merge {

namespace fs = std::filesystem;

using csv::CsvCursor;
using csv::MappedFile;
using csv::ParseDoubleCell;
using csv::ParseIntCell;
using csv::ParseSizeCell;
using csv::Quote;
using csv::Trim;

namespace exid_internal {

TracksMetaWithLines ParseTracksMetaWithLines(std::string_view text, const std::string& file_name,
                                             int expected_recording_id) {
  CsvCursor csv(text, file_name);
  const int c_recording = csv.Require("recordingId");
  const int c_track = csv.Require("trackId");
  const int c_initial = csv.Require("initialFrame");
  const int c_final = csv.Require("finalFrame");
  const int c_num = csv.Require("numFrames");
  const int c_width = csv.Require("width");
  const int c_length = csv.Require("length");
  const int c_class = csv.Require("class");

  std::vector<std::pair<TrackMeta, std::size_t>> rows;
  while (csv.NextRow()) {
    const auto& f = csv.fields();
    const int recording_id = ParseIntCell(csv, c_recording, f[c_recording]);
    if (expected_recording_id >= 0 && recording_id != expected_recording_id) {
      csv.FailCell(c_recording, fmt::format("expected {} (the recording's id), got {}",
                                            expected_recording_id, Quote(f[c_recording])));
    }
    TrackMeta meta;
    meta.track_id = ParseIntCell(csv, c_track, f[c_track]);
    meta.initial_frame = ParseIntCell(csv, c_initial, f[c_initial]);
    meta.final_frame = ParseIntCell(csv, c_final, f[c_final]);
    meta.num_frames = ParseIntCell(csv, c_num, f[c_num]);
    meta.width = ParseSizeCell(csv, c_width, f[c_width]);
    meta.length = ParseSizeCell(csv, c_length, f[c_length]);
    meta.class_name = std::string(Trim(f[c_class]));
    for (const auto& [column, frame] : {std::pair{c_initial, meta.initial_frame},
                                        std::pair{c_final, meta.final_frame}}) {
      if (frame < 0 || frame > kMaxFrame) {
        csv.FailCell(column, fmt::format("expected a frame number in [0, {}], got {}", kMaxFrame,
                                         frame));
      }
    }
    if (meta.final_frame < meta.initial_frame) {
      csv.FailCell(c_final, fmt::format("expected a frame >= initialFrame {}, got {}",
                                        meta.initial_frame, meta.final_frame));
    }
    if (meta.num_frames <= 0) {
      csv.FailCell(c_num, fmt::format("expected a positive count, got {}", meta.num_frames));
    }
    rows.emplace_back(std::move(meta), csv.line());
  }
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
    return a.first.track_id < b.first.track_id;
  });
  TracksMetaWithLines out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i > 0 && rows[i].first.track_id == rows[i - 1].first.track_id) {
      const std::size_t line = std::max(rows[i].second, rows[i - 1].second);
      const std::size_t other = std::min(rows[i].second, rows[i - 1].second);
      csv.Fail(line, "trackId",
               fmt::format("track {} appears twice (also on line {})", rows[i].first.track_id,
                           other));
    }
    out.tracks.push_back(std::move(rows[i].first));
    out.lines.push_back(rows[i].second);
  }
  return out;
}

}  // namespace exid_internal

using exid_internal::ParseTracksMetaWithLines;

// ---- Reading -----------------------------------------------------------------------------------

RecordingMeta ReadRecordingMeta(const fs::path& file) {
  const MappedFile mapped(file);
  return ParseRecordingMeta(mapped.text(), file.string());
}

RecordingMeta ParseRecordingMeta(std::string_view text, const std::string& source_name) {
  CsvCursor csv(text, source_name);
  const int c_recording = csv.Require("recordingId");
  const int c_location = csv.Require("locationId");
  const int c_frame_rate = csv.Require("frameRate");
  const int c_speed_limit = csv.Require("speedLimit");
  const int c_x_origin = csv.Require("xUtmOrigin");
  const int c_y_origin = csv.Require("yUtmOrigin");
  const int c_px = csv.Require("orthoPxToMeter");
  if (!csv.NextRow()) csv.Fail(2, "", "expected one data row, got none");
  const auto& f = csv.fields();
  RecordingMeta m;
  m.recording_id = ParseIntCell(csv, c_recording, f[c_recording]);
  m.location_id = ParseIntCell(csv, c_location, f[c_location]);
  m.frame_rate = ParseDoubleCell(csv, c_frame_rate, f[c_frame_rate]);
  if (!(m.frame_rate > 0.0)) {
    csv.FailCell(c_frame_rate, fmt::format("expected a number > 0, got {}",
                                           Quote(f[c_frame_rate])));
  }
  m.speed_limit = ParseDoubleCell(csv, c_speed_limit, f[c_speed_limit]);
  m.x_utm_origin = ParseDoubleCell(csv, c_x_origin, f[c_x_origin]);
  m.y_utm_origin = ParseDoubleCell(csv, c_y_origin, f[c_y_origin]);
  m.ortho_px_to_meter = ParseDoubleCell(csv, c_px, f[c_px]);
  auto optional_string = [&](std::string_view name, std::string* out) {
    const int c = csv.Find(name);
    if (c >= 0) *out = std::string(Trim(f[c]));
  };
  auto optional_int = [&](std::string_view name, int* out) {
    const int c = csv.Find(name);
    if (c >= 0) *out = ParseIntCell(csv, c, f[c]);
  };
  auto optional_double = [&](std::string_view name, double* out) {
    const int c = csv.Find(name);
    if (c >= 0) *out = ParseDoubleCell(csv, c, f[c]);
  };
  optional_string("weekday", &m.weekday);
  optional_string("startTime", &m.start_time);
  optional_double("duration", &m.duration);
  optional_int("numTracks", &m.num_tracks);
  optional_int("numVehicles", &m.num_vehicles);
  optional_int("numVRUs", &m.num_vrus);
  optional_double("latLocation", &m.lat_location);
  optional_double("lonLocation", &m.lon_location);
  if (csv.NextRow()) csv.Fail(csv.line(), "", "expected exactly one data row, got a second one");
  return m;
}

std::vector<TrackMeta> ReadTracksMeta(const fs::path& file, int expected_recording_id) {
  const MappedFile mapped(file);
  return ParseTracksMetaWithLines(mapped.text(), file.string(), expected_recording_id).tracks;
}

std::vector<TrackMeta> ParseTracksMeta(std::string_view text, const std::string& source_name,
                                       int expected_recording_id) {
  return ParseTracksMetaWithLines(text, source_name, expected_recording_id).tracks;
}

}  // namespace merge
