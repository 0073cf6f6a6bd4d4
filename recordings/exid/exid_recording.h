#pragma once
// Reader and writer for recordings of the exiD dataset (levelXdata, exid-dataset.com) in its
// CSV formats, plus the dataset's folder layout:
//
//   <root>/data/XX_recordingMeta.csv   one row: recording-wide values
//   <root>/data/XX_tracksMeta.csv      one row per track
//   <root>/data/XX_tracks.csv          one row per track and frame
//   <root>/maps/lanelet2/<loc>_<name>/location<loc>.osm
//
// XX is the recording id with two digits (00..92 in the real dataset). Columns are mapped by
// their header name, so their order does not matter when reading; unknown extra columns are
// ignored and the OpenDRIVE columns odrRoadId, odrSectionNo, odrLaneId are optional. The writer
// emits the dataset's column order (see TracksColumns() etc.).
//
// Units and frames, as in the dataset except for the heading:
//   positions xCenter, yCenter   [m] in the recording's local frame (UTM zone 32N minus
//                                xUtmOrigin/yUtmOrigin)
//   heading                      [deg] in the file, stored here in [rad] (deg * pi/180, not
//                                wrapped: 350 deg stays 6.109 rad), counter-clockwise from +x
//   velocities / accelerations   [m/s] / [m/s^2]; x/y in the local frame, lon/lat in the
//                                vehicle frame (lon along the heading, lat to its left)
//   lengths, distances, offsets  [m]; leadDV [m/s]; leadTHW, leadTTC [s]
// Lists: a vehicle overlapping several lanelets has one value per lanelet in laneletId,
// latLaneCenterOffset, laneWidth, lonLaneletPos and laneletLength (joined by ';'), and
// leftAlongsideId / rightAlongsideId list every vehicle alongside (the dataset's own tools read
// those two as lists as well). Empty id cells read as -1; an empty list cell is an empty list.
// Values must be finite ("nan", "inf" are errors) except in leadDHW, leadDV, leadTHW, leadTTC
// (empty reads as NaN, "inf" as such); width and length (tracks and tracksMeta) must be > 0.
//
// Loading is one pass over the memory-mapped file (std::from_chars, no allocation per cell): one
// million rows (200 MB) load in about 2 s of CPU time (benchmarks/recording_benchmark.cc).

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "recordings/recording.h"

namespace merge {

// ---- Column names (the writer's order; the synthetic generator writes through WriteRecording) --

/// recordingMeta columns in the dataset's order.
std::span<const std::string_view> RecordingMetaColumns();
/// tracksMeta columns in the dataset's order.
std::span<const std::string_view> TracksMetaColumns();
/// tracks columns in the dataset's order, ending with the three optional odr* columns.
std::span<const std::string_view> TracksColumns();
/// Number of entries of TracksColumns() that are the optional odr* columns (at its end).
inline constexpr std::size_t kNumOptionalOdrColumns = 3;

// ---- Files and folders -------------------------------------------------------------------------

/// The three CSV files of one recording.
struct RecordingFiles {
  std::filesystem::path recording_meta;
  std::filesystem::path tracks_meta;
  std::filesystem::path tracks;
};

/// "07" for 7: the file name prefix of a recording.
std::string RecordingPrefix(int recording_id);
/// The recording's files inside `data_folder` (paths only; nothing is checked).
RecordingFiles RecordingFilesIn(const std::filesystem::path& data_folder, int recording_id);

/// A recording located in a dataset folder laid out as the dataset ships it.
struct DatasetRecording {
  RecordingFiles files;
  std::filesystem::path map;   ///< <root>/maps/lanelet2/<loc>_<name>/location<loc>.osm
  RecordingMeta meta;          ///< read to find the location
};

/// Finds the recording's three CSV files under <dataset_root>/data and its lanelet2 map by the
/// locationId of its recordingMeta. Throws RecordingFormatError naming the missing file (or the
/// folder searched for the map, or the ambiguity if two map folders match).
DatasetRecording LocateRecording(const std::filesystem::path& dataset_root, int recording_id);
/// <dataset_root>/maps/lanelet2/<location_id>_*/location<location_id>.osm; throws as above.
std::filesystem::path LocateLanelet2Map(const std::filesystem::path& dataset_root,
                                        int location_id);

// ---- Reading -----------------------------------------------------------------------------------

/// Reads XX_recordingMeta.csv (exactly one data row).
RecordingMeta ReadRecordingMeta(const std::filesystem::path& file);
/// Reads XX_tracksMeta.csv, sorted by track id. If expected_recording_id >= 0, every row's
/// recordingId must equal it.
std::vector<TrackMeta> ReadTracksMeta(const std::filesystem::path& file,
                                      int expected_recording_id = -1);
/// What ReadRecording parses of tracks.csv. Parsing only the columns a tool needs (the merge
/// miner reads 12 of 36) makes a read several times faster.
struct ReadOptions {
  /// tracks.csv columns to parse, by their dataset names; empty: all. recordingId, trackId and
  /// frame are always parsed. The file must still have every required column (the format is
  /// checked), but the cells of the others are neither parsed nor validated and their
  /// TrackColumns members stay empty (TrackColumns::Row gives TrackRow's defaults for them; such
  /// a recording cannot be written).
  std::vector<std::string> columns;
};

/// Reads all three files and cross-checks them: every row's recordingId matches the meta, every
/// track of tracks.csv is in tracksMeta and vice versa, frames are in [0, kMaxFrame] and strictly
/// increase within a track, and each track's first/last frame and row count match tracksMeta.
/// Throws RecordingFormatError naming the file, line and column.
Recording ReadRecording(const RecordingFiles& files, const ReadOptions& options = {});
/// ReadRecording(RecordingFilesIn(data_folder, recording_id)).
Recording ReadRecording(const std::filesystem::path& data_folder, int recording_id);

/// The texts of a recording's three CSV files in memory (ParseRecording), each with the name that
/// stands in for its file in error messages.
struct RecordingTexts {
  std::string_view recording_meta;
  std::string_view tracks_meta;
  std::string_view tracks;
  std::string recording_meta_name = "recordingMeta.csv";
  std::string tracks_meta_name = "tracksMeta.csv";
  std::string tracks_name = "tracks.csv";
};
/// As ReadRecordingMeta, from the file's text; `source_name` stands in for the file name.
RecordingMeta ParseRecordingMeta(std::string_view text, const std::string& source_name);
/// As ReadTracksMeta, from the file's text; `source_name` stands in for the file name.
std::vector<TrackMeta> ParseTracksMeta(std::string_view text, const std::string& source_name,
                                       int expected_recording_id = -1);
/// As ReadRecording, from the three files' texts (the same parser; ReadRecording maps the files
/// and calls this).
Recording ParseRecording(const RecordingTexts& texts, const ReadOptions& options = {});

// ---- Writing -----------------------------------------------------------------------------------

/// Writes XX_recordingMeta.csv, XX_tracksMeta.csv and XX_tracks.csv into `folder` (created if
/// needed), XX = RecordingPrefix(recording_id), with `recording_id` in every recordingId cell.
/// Headers are in the dataset's column order (odr* columns only if recording.has_odr_columns()),
/// numbers in their shortest exact text (so reading the files back gives identical values and
/// writing those again identical bytes), headings in degrees, lists joined by ';', NaN as an
/// empty cell. Throws std::runtime_error if a file cannot be written.
void WriteRecording(const Recording& recording, const std::filesystem::path& folder,
                    int recording_id);

}  // namespace merge
