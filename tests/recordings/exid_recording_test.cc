#include "recordings/exid/exid_recording.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "utilities/yaml_fields.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::vector<std::string> Split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, sep)) out.push_back(item);
  return out;
}

std::string Join(const std::vector<std::string>& items, char sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += sep;
    out += items[i];
  }
  return out;
}

/// Lines of a CSV file (without newlines), editable by 1-based line number and column name.
struct CsvText {
  std::vector<std::string> lines;

  static CsvText Load(const fs::path& path) { return CsvText{Split(ReadText(path), '\n')}; }
  void Save(const fs::path& path) const { WriteText(path, Join(lines, '\n') + "\n"); }

  std::size_t Column(const std::string& name) const {
    const auto header = Split(lines[0], ',');
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  std::string Get(std::size_t line, const std::string& column) const {
    return Split(lines[line - 1], ',')[Column(column)];
  }
  void Set(std::size_t line, const std::string& column, const std::string& value) {
    auto cells = Split(lines[line - 1], ',');
    if (!lines[line - 1].empty() && lines[line - 1].back() == ',') cells.push_back("");
    cells[Column(column)] = value;
    lines[line - 1] = Join(cells, ',');
  }
  void RemoveColumn(const std::string& column) {
    const std::size_t c = Column(column);
    for (auto& line : lines) {
      auto cells = Split(line, ',');
      if (!line.empty() && line.back() == ',') cells.push_back("");
      cells.erase(cells.begin() + static_cast<std::ptrdiff_t>(c));
      line = Join(cells, ',');
    }
  }
};

/// Three tracks of recording 3: track 0 (car, frames 0..4), track 1 (truck, frames 2..6) and
/// track 2 (van, frame 5 only), with lists of one and two lanelets, empty alongside lists, NaN
/// lead metrics and headings on both sides of 0/360 degrees.
Recording MakeSmallRecording() {
  RecordingMeta meta;
  meta.recording_id = 3;
  meta.location_id = 7;
  meta.frame_rate = 25.0;
  meta.speed_limit = 33.33;
  meta.weekday = "Tuesday";
  meta.start_time = "8";
  meta.duration = 0.28;
  meta.num_tracks = 3;
  meta.num_vehicles = 3;
  meta.num_vrus = 0;
  meta.lat_location = 50.9123;
  meta.lon_location = 6.9432;
  meta.x_utm_origin = 300000.0;
  meta.y_utm_origin = 5645000.25;
  meta.ortho_px_to_meter = 0.0126999352667008;

  std::vector<TrackMeta> tracks = {
      {0, 0, 4, 5, 1.9, 4.6, "car"},
      {1, 2, 6, 5, 2.55, 12.3, "truck"},
      {2, 5, 5, 1, 2.1, 5.2, "van"},
  };
  TrackColumns rows;
  const std::vector<double> one_offset = {0.12};
  const std::vector<double> two_offsets = {-1.7, 2.05};
  const std::vector<double> one_width = {3.75};
  const std::vector<double> two_widths = {3.75, 3.5};
  const std::vector<std::int64_t> one_lanelet = {1001};
  const std::vector<std::int64_t> two_lanelets = {1001, 1205};
  const std::vector<double> one_pos = {12.5};
  const std::vector<double> two_pos = {12.5, 0.75};
  const std::vector<double> one_len = {80.25};
  const std::vector<double> two_len = {80.25, 120.0};
  const std::vector<int> no_ids = {};
  const std::vector<int> alongside = {0, 2};
  const double headings_deg[] = {0.0, 12.345, 359.99, 180.02, 90.0};
  for (const TrackMeta& t : tracks) {
    for (int f = t.initial_frame; f <= t.final_frame; ++f) {
      TrackRow r;
      r.track_id = t.track_id;
      r.frame = f;
      r.track_lifetime = f - t.initial_frame;
      r.x_center = 100.0 * t.track_id + 0.8 * f - 0.25;
      r.y_center = -3.5 * t.track_id + 0.01 * f;
      r.heading = yaml::DegreesToRadians(headings_deg[(f + 4 * t.track_id) % 5]);
      r.width = t.width;
      r.length = t.length;
      r.x_velocity = 20.0 + 0.1 * f;
      r.y_velocity = -0.05 * f;
      r.x_acceleration = 0.5;
      r.y_acceleration = -0.02;
      r.lon_velocity = 20.0 + 0.1 * f;
      r.lat_velocity = 0.01 * t.track_id;
      r.lon_acceleration = 0.5;
      r.lat_acceleration = 0.0;
      r.traveled_distance = 0.8 * (f - t.initial_frame);
      const bool two = (f % 2 == 1);
      r.lat_lane_center_offset = two ? two_offsets : one_offset;
      r.lane_width = two ? two_widths : one_width;
      r.lanelet_id = two ? two_lanelets : one_lanelet;
      r.lane_change = (t.track_id == 1 && f == 4) ? 1 : 0;
      r.lon_lanelet_pos = two ? two_pos : one_pos;
      r.lanelet_length = two ? two_len : one_len;
      r.lead_dhw = t.track_id == 0 ? kNaN : 35.5;
      r.lead_dv = t.track_id == 0 ? kNaN : -1.25;
      r.lead_thw = t.track_id == 0 ? kNaN : 1.75;
      r.lead_ttc = t.track_id == 0 ? kNaN : 28.4;
      r.lead_id = t.track_id == 0 ? -1 : 0;
      r.rear_id = t.track_id == 0 ? 1 : -1;
      r.left_lead_id = -1;
      r.left_rear_id = t.track_id == 2 ? 1 : -1;
      r.left_alongside_id = (t.track_id == 1 && f == 5) ? std::span<const int>(alongside)
                                                        : std::span<const int>(no_ids);
      r.right_lead_id = -1;
      r.right_rear_id = -1;
      r.right_alongside_id = no_ids;
      r.odr_road_id = 10 + t.track_id;
      r.odr_section_no = 0;
      r.odr_lane_id = -2;
      rows.AppendRow(r);
    }
  }
  return Recording(meta, tracks, std::move(rows), true);
}

class RecordingFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("merge_exid_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Writes the small recording into dir_ and returns its files.
  RecordingFiles WriteSmall() {
    WriteRecording(MakeSmallRecording(), dir_, 3);
    return RecordingFilesIn(dir_, 3);
  }

  /// Expects ReadRecording(files) to throw RecordingFormatError whose message contains each
  /// of `parts`; returns the exception's message.
  std::string ExpectReadError(const RecordingFiles& files,
                              const std::vector<std::string>& parts) {
    try {
      ReadRecording(files);
    } catch (const RecordingFormatError& e) {
      for (const auto& part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
      return e.what();
    }
    ADD_FAILURE() << "ReadRecording did not throw";
    return "";
  }

  fs::path dir_;
};

void ExpectSameDoubles(const std::vector<double>& a, const std::vector<double>& b,
                       const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i])) {
      EXPECT_TRUE(std::isnan(b[i])) << what << " row " << i;
    } else {
      EXPECT_EQ(a[i], b[i]) << what << " row " << i;
    }
  }
}

template <typename T>
void ExpectSameList(const ListColumn<T>& a, const ListColumn<T>& b, const char* what) {
  EXPECT_EQ(a.offsets, b.offsets) << what;
  EXPECT_EQ(a.values, b.values) << what;
}

TEST_F(RecordingFilesTest, WriteThenReadReproducesEveryValue) {
  const Recording original = MakeSmallRecording();
  WriteRecording(original, dir_, 3);
  const Recording read = ReadRecording(dir_, 3);

  const RecordingMeta& m = read.meta();
  EXPECT_EQ(m.recording_id, 3);
  EXPECT_EQ(m.location_id, 7);
  EXPECT_EQ(m.frame_rate, 25.0);
  EXPECT_EQ(m.speed_limit, 33.33);
  EXPECT_EQ(m.weekday, "Tuesday");
  EXPECT_EQ(m.start_time, "8");
  EXPECT_EQ(m.duration, 0.28);
  EXPECT_EQ(m.num_tracks, 3);
  EXPECT_EQ(m.lat_location, 50.9123);
  EXPECT_EQ(m.lon_location, 6.9432);
  EXPECT_EQ(m.x_utm_origin, 300000.0);
  EXPECT_EQ(m.y_utm_origin, 5645000.25);
  EXPECT_EQ(m.ortho_px_to_meter, 0.0126999352667008);

  ASSERT_EQ(read.tracks().size(), 3u);
  EXPECT_EQ(read.tracks()[1].class_name, "truck");
  EXPECT_EQ(read.tracks()[1].object_class(), ObjectClass::kTruck);
  EXPECT_EQ(read.tracks()[1].width, 2.55);
  EXPECT_EQ(read.tracks()[1].length, 12.3);
  EXPECT_TRUE(read.has_odr_columns());

  const TrackColumns& a = original.rows();
  const TrackColumns& b = read.rows();
  ASSERT_EQ(b.size(), 11u);
  EXPECT_EQ(a.track_id, b.track_id);
  EXPECT_EQ(a.frame, b.frame);
  EXPECT_EQ(a.track_lifetime, b.track_lifetime);
  ExpectSameDoubles(a.x_center, b.x_center, "x_center");
  ExpectSameDoubles(a.y_center, b.y_center, "y_center");
  ExpectSameDoubles(a.heading, b.heading, "heading");
  ExpectSameDoubles(a.width, b.width, "width");
  ExpectSameDoubles(a.length, b.length, "length");
  ExpectSameDoubles(a.x_velocity, b.x_velocity, "x_velocity");
  ExpectSameDoubles(a.y_velocity, b.y_velocity, "y_velocity");
  ExpectSameDoubles(a.x_acceleration, b.x_acceleration, "x_acceleration");
  ExpectSameDoubles(a.y_acceleration, b.y_acceleration, "y_acceleration");
  ExpectSameDoubles(a.lon_velocity, b.lon_velocity, "lon_velocity");
  ExpectSameDoubles(a.lat_velocity, b.lat_velocity, "lat_velocity");
  ExpectSameDoubles(a.lon_acceleration, b.lon_acceleration, "lon_acceleration");
  ExpectSameDoubles(a.lat_acceleration, b.lat_acceleration, "lat_acceleration");
  ExpectSameDoubles(a.traveled_distance, b.traveled_distance, "traveled_distance");
  ExpectSameList(a.lat_lane_center_offset, b.lat_lane_center_offset, "lat_lane_center_offset");
  ExpectSameList(a.lane_width, b.lane_width, "lane_width");
  ExpectSameList(a.lanelet_id, b.lanelet_id, "lanelet_id");
  EXPECT_EQ(a.lane_change, b.lane_change);
  ExpectSameList(a.lon_lanelet_pos, b.lon_lanelet_pos, "lon_lanelet_pos");
  ExpectSameList(a.lanelet_length, b.lanelet_length, "lanelet_length");
  ExpectSameDoubles(a.lead_dhw, b.lead_dhw, "lead_dhw");
  ExpectSameDoubles(a.lead_dv, b.lead_dv, "lead_dv");
  ExpectSameDoubles(a.lead_thw, b.lead_thw, "lead_thw");
  ExpectSameDoubles(a.lead_ttc, b.lead_ttc, "lead_ttc");
  EXPECT_EQ(a.lead_id, b.lead_id);
  EXPECT_EQ(a.rear_id, b.rear_id);
  EXPECT_EQ(a.left_lead_id, b.left_lead_id);
  EXPECT_EQ(a.left_rear_id, b.left_rear_id);
  ExpectSameList(a.left_alongside_id, b.left_alongside_id, "left_alongside_id");
  EXPECT_EQ(a.right_lead_id, b.right_lead_id);
  EXPECT_EQ(a.right_rear_id, b.right_rear_id);
  ExpectSameList(a.right_alongside_id, b.right_alongside_id, "right_alongside_id");
  EXPECT_EQ(a.odr_road_id, b.odr_road_id);
  EXPECT_EQ(a.odr_section_no, b.odr_section_no);
  EXPECT_EQ(a.odr_lane_id, b.odr_lane_id);
}

TEST_F(RecordingFilesTest, RewritingAReadRecordingGivesIdenticalBytes) {
  const RecordingFiles first = WriteSmall();
  const fs::path again = dir_ / "again";
  WriteRecording(ReadRecording(first), again, 3);
  const RecordingFiles second = RecordingFilesIn(again, 3);
  EXPECT_EQ(ReadText(first.recording_meta), ReadText(second.recording_meta));
  EXPECT_EQ(ReadText(first.tracks_meta), ReadText(second.tracks_meta));
  EXPECT_EQ(ReadText(first.tracks), ReadText(second.tracks));
}

TEST_F(RecordingFilesTest, HeadersFollowTheDatasetColumnOrder) {
  const RecordingFiles files = WriteSmall();
  // Column order of the exiD format documentation.
  EXPECT_EQ(CsvText::Load(files.recording_meta).lines[0],
            "recordingId,locationId,frameRate,speedLimit,weekday,startTime,duration,numTracks,"
            "numVehicles,numVRUs,latLocation,lonLocation,xUtmOrigin,yUtmOrigin,orthoPxToMeter");
  EXPECT_EQ(CsvText::Load(files.tracks_meta).lines[0],
            "recordingId,trackId,initialFrame,finalFrame,numFrames,width,length,class");
  EXPECT_EQ(CsvText::Load(files.tracks).lines[0],
            "recordingId,trackId,frame,trackLifetime,xCenter,yCenter,heading,width,length,"
            "xVelocity,yVelocity,xAcceleration,yAcceleration,lonVelocity,latVelocity,"
            "lonAcceleration,latAcceleration,traveledDistance,latLaneCenterOffset,laneWidth,"
            "laneletId,laneChange,lonLaneletPos,laneletLength,leadDHW,leadDV,leadTHW,leadTTC,"
            "leadId,rearId,leftLeadId,leftRearId,leftAlongsideId,rightLeadId,rightRearId,"
            "rightAlongsideId,odrRoadId,odrSectionNo,odrLaneId");
  EXPECT_EQ(Join(std::vector<std::string>(TracksColumns().begin(), TracksColumns().end()), ','),
            CsvText::Load(files.tracks).lines[0]);
}

TEST_F(RecordingFilesTest, CellsAreWrittenAsTheDatasetWritesThem) {
  const CsvText tracks = CsvText::Load(WriteSmall().tracks);
  // Row of track 1 at frame 5 is line 2 + 5 (track 0) + 3.
  EXPECT_EQ(tracks.Get(10, "trackId"), "1");
  EXPECT_EQ(tracks.Get(10, "frame"), "5");
  EXPECT_EQ(tracks.Get(10, "heading"), "90");         // degrees, shortest text
  EXPECT_EQ(tracks.Get(9, "heading"), "180.02");
  EXPECT_EQ(tracks.Get(10, "laneletId"), "1001;1205");
  EXPECT_EQ(tracks.Get(10, "latLaneCenterOffset"), "-1.7;2.05");
  EXPECT_EQ(tracks.Get(10, "leftAlongsideId"), "0;2");
  EXPECT_EQ(tracks.Get(10, "rightAlongsideId"), "");
  EXPECT_EQ(tracks.Get(2, "leadDHW"), "");             // NaN: empty cell
  EXPECT_EQ(tracks.Get(2, "leadId"), "-1");
  EXPECT_EQ(tracks.Get(2, "recordingId"), "3");
  const CsvText meta = CsvText::Load(RecordingFilesIn(dir_, 3).recording_meta);
  EXPECT_EQ(meta.Get(2, "xUtmOrigin"), "300000");  // plain decimals, not 3e+05
  EXPECT_EQ(meta.Get(2, "yUtmOrigin"), "5645000.25");
  EXPECT_EQ(meta.Get(2, "frameRate"), "25");
  EXPECT_EQ(meta.Get(2, "orthoPxToMeter"), "0.0126999352667008");
}

TEST_F(RecordingFilesTest, HeadingIsDegreesInTheFileAndRadiansInside) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.Set(2, "heading", "90");
  tracks.Set(3, "heading", "-45.5");
  tracks.Set(4, "heading", "270.125");
  tracks.Save(files.tracks);
  const Recording r = ReadRecording(files);
  EXPECT_DOUBLE_EQ(r.rows().heading[0], std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(r.rows().heading[1], -45.5 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(r.rows().heading[2], 270.125 * std::numbers::pi / 180.0);  // not wrapped
  WriteRecording(r, dir_ / "out", 3);
  const CsvText again = CsvText::Load(RecordingFilesIn(dir_ / "out", 3).tracks);
  EXPECT_EQ(again.Get(3, "heading"), "-45.5");
  EXPECT_EQ(again.Get(4, "heading"), "270.125");
}

TEST_F(RecordingFilesTest, ColumnsAreMappedByNameWithExtraAndWithoutOdrColumns) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.RemoveColumn("odrRoadId");
  tracks.RemoveColumn("odrSectionNo");
  tracks.RemoveColumn("odrLaneId");
  // Reverse the column order and append an unknown column.
  for (auto& line : tracks.lines) {
    auto cells = Split(line, ',');
    if (!line.empty() && line.back() == ',') cells.push_back("");
    std::reverse(cells.begin(), cells.end());
    cells.push_back(&line == &tracks.lines[0] ? "someNewColumn" : "x;y");
    line = Join(cells, ',');
  }
  tracks.Set(2, "leadId", "");        // empty id -> -1
  tracks.Set(3, "rearId", "4.0");     // integer written as float by pandas
  tracks.Save(files.tracks);

  const Recording r = ReadRecording(files);
  EXPECT_FALSE(r.has_odr_columns());
  EXPECT_EQ(r.rows().lead_id[0], -1);
  EXPECT_EQ(r.rows().rear_id[1], 4);
  EXPECT_EQ(r.rows().odr_road_id, std::vector<int>(11, -1));
  const Recording original = MakeSmallRecording();
  ExpectSameDoubles(original.rows().x_center, r.rows().x_center, "x_center");
  ExpectSameList(original.rows().lanelet_id, r.rows().lanelet_id, "lanelet_id");

  // Without odr columns in the recording the writer omits them.
  WriteRecording(r, dir_ / "out", 3);
  const std::string header = CsvText::Load(RecordingFilesIn(dir_ / "out", 3).tracks).lines[0];
  EXPECT_THAT(header, ::testing::EndsWith(",rightAlongsideId"));
}

TEST_F(RecordingFilesTest, StateAtFrameAndTracksAtFrame) {
  WriteSmall();
  const Recording r = ReadRecording(dir_, 3);
  EXPECT_EQ(r.first_frame(), 0);
  EXPECT_EQ(r.last_frame(), 6);
  EXPECT_EQ(r.TrackIdsAtFrame(0), (std::vector<int>{0}));
  EXPECT_EQ(r.TrackIdsAtFrame(3), (std::vector<int>{0, 1}));
  EXPECT_EQ(r.TrackIdsAtFrame(5), (std::vector<int>{1, 2}));
  EXPECT_EQ(r.TrackIdsAtFrame(6), (std::vector<int>{1}));
  EXPECT_TRUE(r.TrackIdsAtFrame(7).empty());
  EXPECT_TRUE(r.TrackIdsAtFrame(-1).empty());

  const std::optional<TrackRow> s = r.StateAt(1, 5);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->track_id, 1);
  EXPECT_EQ(s->frame, 5);
  EXPECT_EQ(s->track_lifetime, 3);
  EXPECT_DOUBLE_EQ(s->x_center, 100.0 + 0.8 * 5 - 0.25);
  EXPECT_DOUBLE_EQ(s->heading, std::numbers::pi / 2);
  ASSERT_EQ(s->lanelet_id.size(), 2u);
  EXPECT_EQ(s->lanelet_id[1], 1205);
  ASSERT_EQ(s->left_alongside_id.size(), 2u);
  EXPECT_EQ(s->left_alongside_id[1], 2);
  EXPECT_EQ(s->lead_id, 0);
  EXPECT_FALSE(r.StateAt(1, 1).has_value());
  EXPECT_FALSE(r.StateAt(1, 7).has_value());
  EXPECT_FALSE(r.StateAt(9, 3).has_value());
  EXPECT_EQ(r.FindTrack(2)->class_name, "van");
  EXPECT_EQ(r.FindTrack(9), nullptr);
  EXPECT_EQ(r.TrackRows(r.TrackIndex(1)).size(), 5u);
  EXPECT_DOUBLE_EQ(r.FrameTime(50), 2.0);
}

TEST_F(RecordingFilesTest, RowsSortedByFrameAreGroupedByTrack) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  std::vector<std::string> data(tracks.lines.begin() + 1, tracks.lines.end());
  const std::size_t frame_column = tracks.Column("frame");
  std::stable_sort(data.begin(), data.end(), [&](const std::string& a, const std::string& b) {
    return std::stoi(Split(a, ',')[frame_column]) < std::stoi(Split(b, ',')[frame_column]);
  });
  std::copy(data.begin(), data.end(), tracks.lines.begin() + 1);
  tracks.Save(files.tracks);
  const Recording r = ReadRecording(files);
  EXPECT_EQ(r.rows().track_id, MakeSmallRecording().rows().track_id);
  EXPECT_EQ(r.rows().frame, MakeSmallRecording().rows().frame);
  ASSERT_TRUE(r.StateAt(0, 4).has_value());
  EXPECT_DOUBLE_EQ(r.StateAt(0, 4)->x_center, 0.8 * 4 - 0.25);
}

TEST_F(RecordingFilesTest, GapsInFramesAreAllowedWhenTracksMetaAgrees) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.lines.erase(tracks.lines.begin() + 3);  // track 0, frame 2
  tracks.Save(files.tracks);
  CsvText meta = CsvText::Load(files.tracks_meta);
  meta.Set(2, "numFrames", "4");
  meta.Save(files.tracks_meta);
  const Recording r = ReadRecording(files);
  EXPECT_FALSE(r.StateAt(0, 2).has_value());
  ASSERT_TRUE(r.StateAt(0, 3).has_value());
  EXPECT_EQ(r.StateAt(0, 3)->frame, 3);
  EXPECT_EQ(r.TrackIdsAtFrame(2), (std::vector<int>{1}));
}

// ---- Bad input ---------------------------------------------------------------------------------

TEST_F(RecordingFilesTest, MissingColumnNamesFileLineAndColumn) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.RemoveColumn("xVelocity");
  tracks.Save(files.tracks);
  ExpectReadError(files, {files.tracks.string() + ":1: column 'xVelocity': missing column"});
}

TEST_F(RecordingFilesTest, NonNumericCellNamesFileLineAndColumn) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.Set(4, "yCenter", "abc");
  tracks.Save(files.tracks);
  ExpectReadError(files, {files.tracks.string() + ":4: column 'yCenter': expected a number, "
                                                  "got 'abc'"});
}

TEST_F(RecordingFilesTest, NonIntegerIdAndBadListItemAreRejected) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.Set(5, "leadId", "1.5");
  tracks.Save(files.tracks);
  ExpectReadError(files, {":5: column 'leadId': expected an integer, got '1.5'"});

  tracks = CsvText::Load(WriteSmall().tracks);
  tracks.Set(6, "laneletId", "1001;x");
  tracks.Save(files.tracks);
  ExpectReadError(files, {":6: column 'laneletId': expected a ';'-separated list of integers",
                          "(item 'x')"});
}

TEST_F(RecordingFilesTest, FramesOutOfOrderWithinATrack) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  std::swap(tracks.lines[2], tracks.lines[3]);  // track 0 frames 1 and 2 (lines 3 and 4)
  tracks.Save(files.tracks);
  ExpectReadError(files, {files.tracks.string() + ":4: column 'frame': frames of track 0 out "
                                                  "of order: expected a frame after 2 (line 3), "
                                                  "got 1"});
}

TEST_F(RecordingFilesTest, RepeatedFrameIsOutOfOrder) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.Set(4, "frame", "1");
  tracks.Save(files.tracks);
  ExpectReadError(files, {":4: column 'frame': frames of track 0 out of order"});
}

TEST_F(RecordingFilesTest, TrackMissingFromTracksMeta) {
  const RecordingFiles files = WriteSmall();
  CsvText meta = CsvText::Load(files.tracks_meta);
  meta.lines.pop_back();  // track 2
  meta.Save(files.tracks_meta);
  // Track 2's only row is the last line: 1 header + 11 rows.
  ExpectReadError(files, {files.tracks.string() + ":12: column 'trackId': track 2 is not in "
                                                  "03_tracksMeta.csv"});
}

TEST_F(RecordingFilesTest, TrackOfTracksMetaWithoutRows) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.lines.pop_back();  // the only row of track 2
  tracks.Save(files.tracks);
  ExpectReadError(files, {files.tracks_meta.string() + ":4: column 'trackId': track 2 has no "
                                                       "rows in 03_tracks.csv"});
}

TEST_F(RecordingFilesTest, FirstAndLastFrameMustMatchTracksMeta) {
  const RecordingFiles files = WriteSmall();
  CsvText meta = CsvText::Load(files.tracks_meta);
  meta.Set(3, "initialFrame", "1");
  meta.Save(files.tracks_meta);
  // Track 1 starts on line 7 of tracks.csv.
  ExpectReadError(files, {files.tracks.string() + ":7: column 'frame': first frame of track 1 "
                                                  "is 2, but 03_tracksMeta.csv line 3 says "
                                                  "initialFrame 1"});

  meta = CsvText::Load(WriteSmall().tracks_meta);
  meta.Set(3, "finalFrame", "7");
  meta.Save(files.tracks_meta);
  ExpectReadError(files, {files.tracks.string() + ":11: column 'frame': last frame of track 1 "
                                                  "is 6, but 03_tracksMeta.csv line 3 says "
                                                  "finalFrame 7"});

  meta = CsvText::Load(WriteSmall().tracks_meta);
  meta.Set(3, "numFrames", "6");
  meta.Save(files.tracks_meta);
  ExpectReadError(files, {files.tracks_meta.string() + ":3: column 'numFrames': track 1 has "
                                                       "numFrames 6, but 03_tracks.csv has 5 "
                                                       "rows for it"});
}

TEST_F(RecordingFilesTest, RecordingIdMustMatchTheMeta) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.Set(8, "recordingId", "4");
  tracks.Save(files.tracks);
  ExpectReadError(files, {":8: column 'recordingId': expected 3 (recordingId of "
                          "03_recordingMeta.csv), got '4'"});
}

TEST_F(RecordingFilesTest, WrongNumberOfFields) {
  const RecordingFiles files = WriteSmall();
  CsvText tracks = CsvText::Load(files.tracks);
  tracks.lines[5] += ",1";
  tracks.Save(files.tracks);
  ExpectReadError(files, {files.tracks.string() + ":6: expected 39 comma-separated fields as in "
                                                  "the header, got 40"});
}

TEST_F(RecordingFilesTest, MetaFileErrors) {
  const RecordingFiles files = WriteSmall();
  CsvText meta = CsvText::Load(files.recording_meta);
  meta.RemoveColumn("frameRate");
  meta.Save(files.recording_meta);
  ExpectReadError(files, {files.recording_meta.string() + ":1: column 'frameRate': missing"});

  WriteSmall();
  CsvText tracks_meta = CsvText::Load(files.tracks_meta);
  tracks_meta.Set(4, "trackId", "1");
  tracks_meta.Save(files.tracks_meta);
  ExpectReadError(files, {files.tracks_meta.string() + ":4: column 'trackId': track 1 appears "
                                                       "twice (also on line 3)"});

  WriteSmall();
  tracks_meta = CsvText::Load(files.tracks_meta);
  tracks_meta.Set(2, "width", "wide");
  tracks_meta.Save(files.tracks_meta);
  ExpectReadError(files, {files.tracks_meta.string() + ":2: column 'width': expected a number, "
                                                       "got 'wide'"});

  WriteSmall();
  WriteText(files.tracks, "");
  ExpectReadError(files, {files.tracks.string() + ": the file is empty (expected a header line)"});

  fs::remove(files.tracks);
  ExpectReadError(files, {files.tracks.string() + ": cannot open the file"});
}

TEST(RecordingTest, ConstructorRejectsInconsistentParts) {
  const Recording good = MakeSmallRecording();
  std::vector<TrackMeta> tracks = good.tracks();
  tracks.pop_back();
  EXPECT_THROW(Recording(good.meta(), tracks, good.rows()), std::invalid_argument);

  tracks = good.tracks();
  tracks[0].num_frames = 6;
  EXPECT_THROW(Recording(good.meta(), tracks, good.rows()), std::invalid_argument);

  TrackColumns rows = good.rows();
  std::swap(rows.frame[0], rows.frame[1]);
  EXPECT_THROW(Recording(good.meta(), good.tracks(), rows), std::invalid_argument);

  rows = good.rows();
  rows.x_center.pop_back();
  EXPECT_THROW(Recording(good.meta(), good.tracks(), rows), std::invalid_argument);
}

TEST(RecordingTest, SparseTrackIdsUseTheSearchIndex) {
  const Recording small = MakeSmallRecording();
  std::vector<TrackMeta> tracks = small.tracks();
  TrackColumns rows = small.rows();
  for (auto& t : tracks) t.track_id = t.track_id * 1000000 + 7;
  for (auto& id : rows.track_id) id = id * 1000000 + 7;
  const Recording r(small.meta(), tracks, rows);
  EXPECT_EQ(r.TrackIndex(1000007), 1);
  EXPECT_EQ(r.TrackIndex(1000008), -1);
  EXPECT_EQ(r.TrackIdsAtFrame(5), (std::vector<int>{1000007, 2000007}));
}

// ---- Dataset layout ----------------------------------------------------------------------------

TEST_F(RecordingFilesTest, LocatesRecordingAndMapInTheDatasetLayout) {
  WriteRecording(MakeSmallRecording(), dir_ / "data", 3);
  fs::create_directories(dir_ / "maps/lanelet2/7_synthetic_onramp");
  fs::create_directories(dir_ / "maps/lanelet2/17_elsewhere");
  WriteText(dir_ / "maps/lanelet2/7_synthetic_onramp/location7.osm", "<osm/>");
  WriteText(dir_ / "maps/lanelet2/17_elsewhere/location17.osm", "<osm/>");

  const DatasetRecording found = LocateRecording(dir_, 3);
  EXPECT_EQ(found.files.tracks, dir_ / "data/03_tracks.csv");
  EXPECT_EQ(found.files.tracks_meta, dir_ / "data/03_tracksMeta.csv");
  EXPECT_EQ(found.files.recording_meta, dir_ / "data/03_recordingMeta.csv");
  EXPECT_EQ(found.map, dir_ / "maps/lanelet2/7_synthetic_onramp/location7.osm");
  EXPECT_EQ(found.meta.location_id, 7);
  EXPECT_EQ(LocateLanelet2Map(dir_, 17), dir_ / "maps/lanelet2/17_elsewhere/location17.osm");

  try {
    LocateLanelet2Map(dir_, 1);
    ADD_FAILURE() << "no map for location 1 must throw";
  } catch (const RecordingFormatError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no lanelet2 map for location 1 (expected 1_<name>/"
                                    "location1.osm)"));
  }
  fs::create_directories(dir_ / "maps/lanelet2/7_copy");
  WriteText(dir_ / "maps/lanelet2/7_copy/location7.osm", "<osm/>");
  EXPECT_THROW(LocateRecording(dir_, 3), RecordingFormatError);

  try {
    LocateRecording(dir_, 4);
    ADD_FAILURE() << "recording 4 does not exist";
  } catch (const RecordingFormatError& e) {
    EXPECT_THAT(e.what(), HasSubstr("04_recordingMeta.csv: missing file"));
  }
}

TEST(RecordingNamesTest, PrefixAndFiles) {
  EXPECT_EQ(RecordingPrefix(0), "00");
  EXPECT_EQ(RecordingPrefix(7), "07");
  EXPECT_EQ(RecordingPrefix(92), "92");
  EXPECT_EQ(RecordingFilesIn("d", 12).tracks, fs::path("d/12_tracks.csv"));
  EXPECT_EQ(ParseObjectClass("van"), ObjectClass::kVan);
  EXPECT_EQ(ParseObjectClass("spaceship"), ObjectClass::kOther);
}

}  // namespace
}  // namespace merge
