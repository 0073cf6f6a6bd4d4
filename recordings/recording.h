#pragma once
// A recording as every format's reader produces it: recording-wide values, one meta entry per
// track, and every track's states frame by frame as columns, with the indexes "state of track T at
// frame F" and "tracks present at frame F" that the scenario loader, the merge miner and the
// simulator use. The columns are the drone datasets' (ExiD's names, which highD shares), in SI
// units in the recording's local frame; a format that lacks a column leaves it empty or NaN.
// Readers: recordings/exid/ (ExiD).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace merge {

/// A recording file that cannot be read or is inconsistent. what() is
/// "FILE:LINE: column 'NAME': MESSAGE" (without ":LINE" or the column when they do not apply).
class RecordingFormatError : public std::runtime_error {
 public:
  RecordingFormatError(std::string file, std::size_t line, std::string column,
                       const std::string& message);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }  ///< 1-based (the header is line 1); 0 if none
  const std::string& column() const { return column_; }

 private:
  std::string file_;
  std::size_t line_ = 0;
  std::string column_;
};

/// XX_recordingMeta.csv.
struct RecordingMeta {
  int recording_id = 0;
  int location_id = 0;
  double frame_rate = 25.0;         ///< frameRate [Hz]
  double speed_limit = -1.0;        ///< speedLimit [m/s]; -1 where the motorway has none
  std::string weekday;              ///< weekday, verbatim
  std::string start_time;           ///< startTime, verbatim (hour of day in the dataset)
  double duration = 0.0;            ///< duration [s]
  int num_tracks = 0;               ///< numTracks
  int num_vehicles = 0;             ///< numVehicles
  int num_vrus = 0;                 ///< numVRUs
  double lat_location = 0.0;        ///< latLocation [deg] WGS84, approximate
  double lon_location = 0.0;        ///< lonLocation [deg] WGS84, approximate
  double x_utm_origin = 0.0;        ///< xUtmOrigin [m] UTM 32N easting of the local origin
  double y_utm_origin = 0.0;        ///< yUtmOrigin [m] UTM 32N northing of the local origin
  double ortho_px_to_meter = 0.0;   ///< orthoPxToMeter [m/px] of the background image
};

/// Object class of tracksMeta's "class" column.
enum class ObjectClass { kCar, kVan, kTruck, kBus, kTrailer, kMotorcycle, kBicycle, kPedestrian,
                         kOther };

/// "car" -> kCar, ...; anything unknown -> kOther.
ObjectClass ParseObjectClass(std::string_view name);

/// The largest frame number the reader accepts (frames count from 0; 111 h at 25 Hz). It bounds
/// the memory of Recording's frame index (4 bytes per frame of the recording's span).
inline constexpr int kMaxFrame = 10'000'000;

/// XX_tracksMeta.csv, one per track.
struct TrackMeta {
  int track_id = -1;
  int initial_frame = 0;            ///< first frame with a row in tracks.csv
  int final_frame = 0;              ///< last frame with a row in tracks.csv
  int num_frames = 0;               ///< rows in tracks.csv
  double width = 0.0;               ///< [m]
  double length = 0.0;              ///< [m]
  std::string class_name = "car";   ///< "class", verbatim ("car", "van", "truck", ...)

  ObjectClass object_class() const { return ParseObjectClass(class_name); }
};

/// A column of variable-length lists stored flat: row r owns values[offsets[r], offsets[r+1]).
template <typename T>
struct ListColumn {
  std::vector<std::uint32_t> offsets{0};
  std::vector<T> values;

  std::size_t size() const { return offsets.size() - 1; }
  std::span<const T> operator[](std::size_t row) const {
    return std::span<const T>(values.data() + offsets[row], offsets[row + 1] - offsets[row]);
  }
  void Append(std::span<const T> list) {
    values.insert(values.end(), list.begin(), list.end());
    offsets.push_back(static_cast<std::uint32_t>(values.size()));
  }
  void Clear() {
    offsets.assign(1, 0);
    values.clear();
  }
};

/// One row of XX_tracks.csv (the state of one track at one frame). The list members view the
/// owning TrackColumns (or, when appending, the caller's arrays).
struct TrackRow {
  int track_id = -1;
  int frame = 0;
  int track_lifetime = 0;           ///< frames since the track's initial frame
  double x_center = 0.0;            ///< [m]
  double y_center = 0.0;            ///< [m]
  double heading = 0.0;             ///< [rad] (degrees in the file)
  double width = 0.0;               ///< [m]
  double length = 0.0;              ///< [m]
  double x_velocity = 0.0;          ///< [m/s]
  double y_velocity = 0.0;          ///< [m/s]
  double x_acceleration = 0.0;      ///< [m/s^2]
  double y_acceleration = 0.0;      ///< [m/s^2]
  double lon_velocity = 0.0;        ///< [m/s]
  double lat_velocity = 0.0;        ///< [m/s]
  double lon_acceleration = 0.0;    ///< [m/s^2]
  double lat_acceleration = 0.0;    ///< [m/s^2]
  double traveled_distance = 0.0;   ///< [m]
  std::span<const double> lat_lane_center_offset;  ///< [m], one per lanelet
  std::span<const double> lane_width;              ///< [m], one per lanelet
  std::span<const std::int64_t> lanelet_id;        ///< lanelet2 ids of the overlapped lanelets
  int lane_change = 0;              ///< 1 at the frame a lane change completes, else 0
  std::span<const double> lon_lanelet_pos;         ///< [m], one per lanelet
  std::span<const double> lanelet_length;          ///< [m], one per lanelet
  double lead_dhw = 0.0;            ///< distance headway to the lead vehicle [m]
  double lead_dv = 0.0;             ///< velocity difference to the lead vehicle [m/s]
  double lead_thw = 0.0;            ///< time headway [s]
  double lead_ttc = 0.0;            ///< time to collision [s]
  int lead_id = -1;
  int rear_id = -1;
  int left_lead_id = -1;
  int left_rear_id = -1;
  std::span<const int> left_alongside_id;
  int right_lead_id = -1;
  int right_rear_id = -1;
  std::span<const int> right_alongside_id;
  int odr_road_id = -1;             ///< OpenDRIVE road (optional column)
  int odr_section_no = -1;          ///< OpenDRIVE lane section (optional column)
  int odr_lane_id = -1;             ///< OpenDRIVE lane (optional column)
};

/// XX_tracks.csv as structure of arrays, one entry per row. Members are named after the
/// dataset's columns and carry TrackRow's units (heading in radians).
struct TrackColumns {
  std::vector<int> track_id, frame, track_lifetime;
  std::vector<double> x_center, y_center, heading, width, length;
  std::vector<double> x_velocity, y_velocity, x_acceleration, y_acceleration;
  std::vector<double> lon_velocity, lat_velocity, lon_acceleration, lat_acceleration;
  std::vector<double> traveled_distance;
  ListColumn<double> lat_lane_center_offset, lane_width;
  ListColumn<std::int64_t> lanelet_id;
  std::vector<int> lane_change;
  ListColumn<double> lon_lanelet_pos, lanelet_length;
  std::vector<double> lead_dhw, lead_dv, lead_thw, lead_ttc;
  std::vector<int> lead_id, rear_id, left_lead_id, left_rear_id;
  ListColumn<int> left_alongside_id;
  std::vector<int> right_lead_id, right_rear_id;
  ListColumn<int> right_alongside_id;
  std::vector<int> odr_road_id, odr_section_no, odr_lane_id;

  std::size_t size() const { return frame.size(); }
  /// Whether every column has one entry per row. A column may be empty (absent) when it was not
  /// read (ReadOptions::columns); Row() gives TrackRow's defaults for it.
  bool Complete() const;
  /// The entry count of every member column, in declaration order (trackId and frame first).
  std::array<std::size_t, 38> ColumnSizes() const;
  void Reserve(std::size_t rows);
  void AppendRow(const TrackRow& row);
  TrackRow Row(std::size_t row) const;
};

/// Rows [begin, end) of one track in TrackColumns.
struct RowRange {
  std::size_t begin = 0;
  std::size_t end = 0;
  std::size_t size() const { return end - begin; }
};

/// A loaded recording: meta data, per-track meta, and all rows grouped by track (tracks in
/// ascending id, frames ascending within a track), with indexes for "state of track T at frame
/// F" and "tracks present at frame F".
class Recording {
 public:
  Recording() = default;

  /// Assembles a recording (reader, synthetic generator, tests). Rows may come in any track
  /// order; they are grouped by track here. Throws std::invalid_argument if a row names a track
  /// missing from `tracks`, a track id repeats, frames within a track do not strictly increase,
  /// or a track's rows disagree with its initial_frame / final_frame / num_frames, or the frames
  /// of all tracks span more than kMaxFrame + 1 frames.
  /// `has_odr_columns` says whether the file has (and the writer writes) the odr* columns.
  Recording(RecordingMeta meta, std::vector<TrackMeta> tracks, TrackColumns rows,
            bool has_odr_columns = true);

  const RecordingMeta& meta() const { return meta_; }
  /// All tracks, ascending id.
  const std::vector<TrackMeta>& tracks() const { return tracks_; }
  const TrackColumns& rows() const { return rows_; }
  std::size_t num_rows() const { return rows_.size(); }
  bool has_odr_columns() const { return has_odr_columns_; }

  /// Index into tracks() of the track with this id, or -1.
  int TrackIndex(int track_id) const;
  /// The track's meta, or nullptr.
  const TrackMeta* FindTrack(int track_id) const;
  /// Rows of tracks()[track_index].
  RowRange TrackRows(int track_index) const { return track_rows_[track_index]; }

  /// Row of track `track_id` at `frame`, or std::nullopt if it has no row there.
  std::optional<std::size_t> RowAt(int track_id, int frame) const;
  /// State of track `track_id` at `frame`, or std::nullopt.
  std::optional<TrackRow> StateAt(int track_id, int frame) const;

  /// Smallest initial and largest final frame over all tracks (0, -1 when empty).
  int first_frame() const { return first_frame_; }
  int last_frame() const { return last_frame_; }
  /// Rows of every track present at `frame`, in track order (empty outside the recording).
  std::span<const std::uint32_t> RowsAtFrame(int frame) const;
  /// Ids of the tracks present at `frame`, ascending.
  std::vector<int> TrackIdsAtFrame(int frame) const;
  /// Time of `frame` since frame 0 [s].
  double FrameTime(int frame) const { return frame / meta_.frame_rate; }

 private:
  RecordingMeta meta_;
  std::vector<TrackMeta> tracks_;
  TrackColumns rows_;
  bool has_odr_columns_ = true;
  std::vector<RowRange> track_rows_;
  std::vector<int> dense_track_index_;  // track id -> index, when ids are small
  int first_frame_ = 0;
  int last_frame_ = -1;
  std::vector<std::uint32_t> frame_offsets_;  // per frame since first_frame_, size frames + 1
  std::vector<std::uint32_t> frame_rows_;
};

}  // namespace merge
