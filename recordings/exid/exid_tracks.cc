// Reading ExiD's tracks CSV and cross-checking it against the meta files (exid_recording.h).
#include "recordings/exid/exid_recording.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <vector>

#include "recordings/csv_cursor.h"
#include "recordings/exid/exid_tracks_meta_lines.h"
#include "utilities/yaml_fields.h"

namespace merge {

namespace fs = std::filesystem;

using csv::CsvCursor;
using csv::FileName;
using csv::MappedFile;
using csv::ParseDoubleCell;
using csv::ParseIntCell;
using csv::ParseListCell;
using csv::ParseSizeCell;
using csv::Quote;
using csv::Trim;
using exid_internal::ParseTracksMetaWithLines;
using exid_internal::TracksMetaWithLines;

namespace {

// What to do with one column of tracks.csv.
enum class Sink : std::uint8_t {
  kSkip,
  kRecordingId,
  kInt,         // integer, required
  kId,          // integer, empty -> -1
  kDouble,      // number, required
  kSize,        // number > 0, required (width, length)
  kDoubleOrNan, // number, empty -> NaN
  kHeading,     // degrees -> radians
  kListDouble,
  kListInt64,
  kListInt,
};

struct ColumnSink {
  Sink kind = Sink::kSkip;
  std::vector<int>* ints = nullptr;
  std::vector<double>* doubles = nullptr;
  ListColumn<double>* list_doubles = nullptr;
  ListColumn<std::int64_t>* list_int64s = nullptr;
  ListColumn<int>* list_ints = nullptr;
};

struct TrackParseState {
  bool seen = false;
  int first_frame = 0;
  int last_frame = 0;
  std::size_t first_line = 0;
  std::size_t last_line = 0;
  std::size_t rows = 0;
};

// The tracks.csv columns bound to their destinations in a TrackColumns.
struct BoundColumns {
  std::vector<ColumnSink> sinks;  // one per header column
  int c_track = -1, c_frame = -1;  // the columns every row is checked by
  bool has_odr_road = false, has_odr_section = false, has_odr_lane = false;
  bool has_odr() const { return has_odr_road || has_odr_section || has_odr_lane; }
};

// Binds every column of the header to its destination in *rows (columns not in
// options.columns, when that is given, are skipped: their cells are not parsed).
BoundColumns BindTrackColumns(const CsvCursor& csv, const ReadOptions& options,
                              TrackColumns* rows) {
  BoundColumns bound;
  std::vector<ColumnSink>& sinks = bound.sinks;
  sinks.resize(csv.header().size());
  auto bind = [&](std::string_view name, Sink kind, auto* target, bool required = true) {
    const int c = required ? csv.Require(name) : csv.Find(name);
    if (c < 0) return false;
    ColumnSink& s = sinks[c];
    s.kind = kind;
    using Target = std::remove_pointer_t<decltype(target)>;
    if constexpr (std::is_same_v<Target, std::vector<int>>) s.ints = target;
    if constexpr (std::is_same_v<Target, std::vector<double>>) s.doubles = target;
    if constexpr (std::is_same_v<Target, ListColumn<double>>) s.list_doubles = target;
    if constexpr (std::is_same_v<Target, ListColumn<std::int64_t>>) s.list_int64s = target;
    if constexpr (std::is_same_v<Target, ListColumn<int>>) s.list_ints = target;
    return true;
  };
  // trackId and frame first: a file without them fails on them, whatever else it lacks.
  bound.c_track = csv.Require("trackId");
  bound.c_frame = csv.Require("frame");
  bind("recordingId", Sink::kRecordingId, static_cast<std::vector<int>*>(nullptr));
  bind("trackId", Sink::kInt, &rows->track_id);
  bind("frame", Sink::kInt, &rows->frame);
  bind("trackLifetime", Sink::kInt, &rows->track_lifetime);
  bind("xCenter", Sink::kDouble, &rows->x_center);
  bind("yCenter", Sink::kDouble, &rows->y_center);
  bind("heading", Sink::kHeading, &rows->heading);
  bind("width", Sink::kSize, &rows->width);
  bind("length", Sink::kSize, &rows->length);
  bind("xVelocity", Sink::kDouble, &rows->x_velocity);
  bind("yVelocity", Sink::kDouble, &rows->y_velocity);
  bind("xAcceleration", Sink::kDouble, &rows->x_acceleration);
  bind("yAcceleration", Sink::kDouble, &rows->y_acceleration);
  bind("lonVelocity", Sink::kDouble, &rows->lon_velocity);
  bind("latVelocity", Sink::kDouble, &rows->lat_velocity);
  bind("lonAcceleration", Sink::kDouble, &rows->lon_acceleration);
  bind("latAcceleration", Sink::kDouble, &rows->lat_acceleration);
  bind("traveledDistance", Sink::kDouble, &rows->traveled_distance);
  bind("latLaneCenterOffset", Sink::kListDouble, &rows->lat_lane_center_offset);
  bind("laneWidth", Sink::kListDouble, &rows->lane_width);
  bind("laneletId", Sink::kListInt64, &rows->lanelet_id);
  bind("laneChange", Sink::kInt, &rows->lane_change);
  bind("lonLaneletPos", Sink::kListDouble, &rows->lon_lanelet_pos);
  bind("laneletLength", Sink::kListDouble, &rows->lanelet_length);
  bind("leadDHW", Sink::kDoubleOrNan, &rows->lead_dhw);
  bind("leadDV", Sink::kDoubleOrNan, &rows->lead_dv);
  bind("leadTHW", Sink::kDoubleOrNan, &rows->lead_thw);
  bind("leadTTC", Sink::kDoubleOrNan, &rows->lead_ttc);
  bind("leadId", Sink::kId, &rows->lead_id);
  bind("rearId", Sink::kId, &rows->rear_id);
  bind("leftLeadId", Sink::kId, &rows->left_lead_id);
  bind("leftRearId", Sink::kId, &rows->left_rear_id);
  bind("leftAlongsideId", Sink::kListInt, &rows->left_alongside_id);
  bind("rightLeadId", Sink::kId, &rows->right_lead_id);
  bind("rightRearId", Sink::kId, &rows->right_rear_id);
  bind("rightAlongsideId", Sink::kListInt, &rows->right_alongside_id);
  bound.has_odr_road = bind("odrRoadId", Sink::kId, &rows->odr_road_id, false);
  bound.has_odr_section = bind("odrSectionNo", Sink::kId, &rows->odr_section_no, false);
  bound.has_odr_lane = bind("odrLaneId", Sink::kId, &rows->odr_lane_id, false);
  if (!options.columns.empty()) {
    for (std::size_t c = 0; c < sinks.size(); ++c) {
      const std::string_view name = csv.header()[c];
      if (name == "trackId" || name == "frame" || name == "recordingId" ||
          std::find(options.columns.begin(), options.columns.end(), name) !=
              options.columns.end()) {
        continue;
      }
      sinks[c].kind = Sink::kSkip;
    }
  }
  return bound;
}

// Track id -> index into the (id-sorted) tracksMeta entries: a table when ids are small.
class TrackIndexOf {
 public:
  explicit TrackIndexOf(const std::vector<TrackMeta>& metas) {
    if (!metas.empty() && metas.front().track_id >= 0 &&
        static_cast<std::size_t>(metas.back().track_id) < 4 * metas.size() + 1024) {
      dense_.assign(static_cast<std::size_t>(metas.back().track_id) + 1, -1);
      for (std::size_t i = 0; i < metas.size(); ++i)
        dense_[metas[i].track_id] = static_cast<int>(i);
    } else {
      for (std::size_t i = 0; i < metas.size(); ++i)
        sparse_[metas[i].track_id] = static_cast<int>(i);
    }
  }
  // -1 for an id not in tracksMeta.
  int operator()(int id) const {
    if (!dense_.empty()) {
      return (id >= 0 && static_cast<std::size_t>(id) < dense_.size()) ? dense_[id] : -1;
    }
    auto it = sparse_.find(id);
    return it == sparse_.end() ? -1 : it->second;
  }

 private:
  std::unordered_map<int, int> sparse_;
  std::vector<int> dense_;
};

// Parses one cell into its bound destination.
inline void ParseTrackCell(const CsvCursor& csv, std::size_t c, std::string_view cell,
                           const ColumnSink& s, int recording_id,
                           const std::string& recording_meta_name) {
  switch (s.kind) {
    case Sink::kSkip:
      break;
    case Sink::kRecordingId: {
      const int id = ParseIntCell(csv, c, cell);
      if (id != recording_id) {
        csv.FailCell(c, fmt::format("expected {} (recordingId of {}), got {}", recording_id,
                                    FileName(recording_meta_name), Quote(cell)));
      }
      break;
    }
    case Sink::kInt:
      s.ints->push_back(ParseIntCell(csv, c, cell));
      break;
    case Sink::kId:
      s.ints->push_back(Trim(cell).empty() ? -1 : ParseIntCell(csv, c, cell));
      break;
    case Sink::kDouble:
      s.doubles->push_back(ParseDoubleCell(csv, c, cell));
      break;
    case Sink::kSize:
      s.doubles->push_back(ParseSizeCell(csv, c, cell));
      break;
    case Sink::kDoubleOrNan:
      s.doubles->push_back(Trim(cell).empty() ? std::numeric_limits<double>::quiet_NaN()
                                              : ParseDoubleCell(csv, c, cell, true));
      break;
    case Sink::kHeading:
      s.doubles->push_back(yaml::DegreesToRadians(ParseDoubleCell(csv, c, cell)));
      break;
    case Sink::kListDouble:
      ParseListCell(csv, c, cell, s.list_doubles);
      break;
    case Sink::kListInt64:
      ParseListCell(csv, c, cell, s.list_int64s);
      break;
    case Sink::kListInt:
      ParseListCell(csv, c, cell, s.list_ints);
      break;
  }
}

// Every row of tracks.csv into *rows, each checked as it is read: its track is in tracksMeta
// and its frames increase. Returns what was seen of each track (by tracksMeta index).
std::vector<TrackParseState> ParseTrackRows(CsvCursor* csv, const BoundColumns& bound,
                                            const std::vector<TrackMeta>& metas,
                                            int recording_id, const RecordingTexts& texts,
                                            TrackColumns* rows) {
  const int c_track = bound.c_track;
  const int c_frame = bound.c_frame;
  const std::string meta_name = FileName(texts.tracks_meta_name);
  const TrackIndexOf find_track(metas);
  std::vector<TrackParseState> state(metas.size());
  int last_track_id = std::numeric_limits<int>::min();
  int last_track_index = -1;
  while (csv->NextRow()) {
    const auto& f = csv->fields();
    for (std::size_t c = 0; c < f.size(); ++c) {
      ParseTrackCell(*csv, c, f[c], bound.sinks[c], recording_id, texts.recording_meta_name);
    }

    const int track_id = rows->track_id.back();
    const int frame = rows->frame.back();
    if (frame < 0 || frame > kMaxFrame) {
      csv->FailCell(c_frame, fmt::format("expected a frame number in [0, {}], got {}", kMaxFrame,
                                         frame));
    }
    if (track_id != last_track_id) {
      last_track_index = find_track(track_id);
      last_track_id = track_id;
      if (last_track_index < 0) {
        csv->FailCell(c_track, fmt::format("track {} is not in {}", track_id, meta_name));
      }
    }
    TrackParseState& t = state[last_track_index];
    if (!t.seen) {
      t.seen = true;
      t.first_frame = frame;
      t.first_line = csv->line();
    } else if (frame <= t.last_frame) {
      csv->FailCell(c_frame, fmt::format("frames of track {} out of order: expected a frame "
                                         "after {} (line {}), got {}",
                                         track_id, t.last_frame, t.last_line, frame));
    }
    t.last_frame = frame;
    t.last_line = csv->line();
    ++t.rows;
  }
  return state;
}

// Each track's rows agree with its tracksMeta entry: it has rows, its first and last frames
// and its row count are the meta's.
void CheckTracksAgainstMeta(const CsvCursor& csv, const TracksMetaWithLines& tracks_meta,
                            const std::vector<TrackParseState>& state,
                            const RecordingTexts& texts) {
  const std::string meta_name = FileName(texts.tracks_meta_name);
  const std::string tracks_name = FileName(texts.tracks_name);
  const auto& metas = tracks_meta.tracks;
  for (std::size_t i = 0; i < metas.size(); ++i) {
    const TrackMeta& m = metas[i];
    const TrackParseState& t = state[i];
    if (!t.seen) {
      throw RecordingFormatError(texts.tracks_meta_name, tracks_meta.lines[i], "trackId",
                                 fmt::format("track {} has no rows in {}", m.track_id,
                                             tracks_name));
    }
    if (t.first_frame != m.initial_frame) {
      csv.Fail(t.first_line, "frame",
               fmt::format("first frame of track {} is {}, but {} line {} says initialFrame {}",
                           m.track_id, t.first_frame, meta_name, tracks_meta.lines[i],
                           m.initial_frame));
    }
    if (t.last_frame != m.final_frame) {
      csv.Fail(t.last_line, "frame",
               fmt::format("last frame of track {} is {}, but {} line {} says finalFrame {}",
                           m.track_id, t.last_frame, meta_name, tracks_meta.lines[i],
                           m.final_frame));
    }
    if (t.rows != static_cast<std::size_t>(m.num_frames)) {
      throw RecordingFormatError(
          texts.tracks_meta_name, tracks_meta.lines[i], "numFrames",
          fmt::format("track {} has numFrames {}, but {} has {} rows for it", m.track_id,
                      m.num_frames, tracks_name, t.rows));
    }
  }
}

// Absent optional odr* columns read as -1 (when selected).
void FillAbsentOdrColumns(const BoundColumns& bound, const ReadOptions& options,
                          TrackColumns* rows) {
  const std::size_t n = rows->size();
  const auto selected = [&](std::string_view name) {
    return options.columns.empty() ||
           std::find(options.columns.begin(), options.columns.end(), name) != options.columns.end();
  };
  if (!bound.has_odr_road && selected("odrRoadId")) rows->odr_road_id.assign(n, -1);
  if (!bound.has_odr_section && selected("odrSectionNo")) rows->odr_section_no.assign(n, -1);
  if (!bound.has_odr_lane && selected("odrLaneId")) rows->odr_lane_id.assign(n, -1);
}

}  // namespace

Recording ReadRecording(const RecordingFiles& files, const ReadOptions& options) {
  const MappedFile recording_meta(files.recording_meta);
  const MappedFile tracks_meta(files.tracks_meta);
  const MappedFile tracks(files.tracks);
  return ParseRecording({recording_meta.text(), tracks_meta.text(), tracks.text(),
                         files.recording_meta.string(), files.tracks_meta.string(),
                         files.tracks.string()},
                        options);
}

Recording ParseRecording(const RecordingTexts& texts, const ReadOptions& options) {
  RecordingMeta meta = ParseRecordingMeta(texts.recording_meta, texts.recording_meta_name);
  TracksMetaWithLines tracks_meta =
      ParseTracksMetaWithLines(texts.tracks_meta, texts.tracks_meta_name, meta.recording_id);

  const std::string_view text = texts.tracks;
  CsvCursor csv(text, texts.tracks_name);
  TrackColumns rows;
  rows.Reserve(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')));
  const BoundColumns bound = BindTrackColumns(csv, options, &rows);
  const std::vector<TrackParseState> state =
      ParseTrackRows(&csv, bound, tracks_meta.tracks, meta.recording_id, texts, &rows);
  CheckTracksAgainstMeta(csv, tracks_meta, state, texts);
  FillAbsentOdrColumns(bound, options, &rows);
  return Recording(std::move(meta), std::move(tracks_meta.tracks), std::move(rows),
                   bound.has_odr());
}

Recording ReadRecording(const fs::path& data_folder, int recording_id) {
  return ReadRecording(RecordingFilesIn(data_folder, recording_id));
}

}  // namespace merge
