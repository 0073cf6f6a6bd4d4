#include "recordings/exid/exid_recording.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <unordered_map>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "utilities/yaml_fields.h"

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

std::string FormatErrorMessage(const std::string& file, std::size_t line,
                               const std::string& column, const std::string& message) {
  std::string out = file;
  if (line > 0) out += fmt::format(":{}", line);
  out += ": ";
  if (!column.empty()) out += fmt::format("column '{}': ", column);
  out += message;
  return out;
}

std::string Quote(std::string_view cell) {
  constexpr std::size_t kMax = 40;
  if (cell.size() > kMax) return fmt::format("'{}...'", cell.substr(0, kMax));
  return fmt::format("'{}'", cell);
}

// A whole file mapped read-only into memory: the parser reads the page cache directly (no
// zero-filled buffer, no copy), which halves the time of a 200 MB tracks.csv.
class MappedFile {
 public:
  explicit MappedFile(const fs::path& path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat info {};
    if (fd_ < 0 || ::fstat(fd_, &info) != 0 || !S_ISREG(info.st_mode)) {
      Close();
      throw RecordingFormatError(path.string(), 0, "",
                                 "cannot open the file (missing or unreadable)");
    }
    size_ = static_cast<std::size_t>(info.st_size);
    if (size_ > 0) {
      void* data = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd_, 0);
      if (data == MAP_FAILED) {
        Close();
        throw RecordingFormatError(path.string(), 0, "", "cannot map the file into memory");
      }
      data_ = static_cast<const char*>(data);
      ::madvise(data, size_, MADV_SEQUENTIAL);
    }
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile() { Close(); }

  std::string_view text() const { return std::string_view(data_ == nullptr ? "" : data_, size_); }

 private:
  void Close() {
    if (data_ != nullptr) ::munmap(const_cast<char*>(data_), size_);
    if (fd_ >= 0) ::close(fd_);
    data_ = nullptr;
    fd_ = -1;
  }
  int fd_ = -1;
  const char* data_ = nullptr;
  std::size_t size_ = 0;
};

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

// Splits a CSV buffer (no quoting: the dataset has none) into lines and fields without copying.
class CsvCursor {
 public:
  CsvCursor(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 BOM
    if (!NextLine()) Fail(0, "", "the file is empty (expected a header line)");
    Split(line_text_, &header_);
    for (auto& name : header_) name = Trim(name);
    for (std::size_t i = 0; i < header_.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (header_[i] == header_[j]) {
          Fail(line_, std::string(header_[i]), "appears twice in the header");
        }
      }
    }
  }

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  std::string_view remaining() const { return text_.substr(pos_); }
  const std::vector<std::string_view>& header() const { return header_; }

  /// Index of column `name` in the header, or -1.
  int Find(std::string_view name) const {
    for (std::size_t i = 0; i < header_.size(); ++i) {
      if (header_[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
  int Require(std::string_view name) const {
    const int index = Find(name);
    if (index < 0) Fail(1, std::string(name), "missing column (required by the exiD format)");
    return index;
  }

  /// Advances to the next non-blank data line; false at the end of the file.
  bool NextRow() {
    while (NextLine()) {
      if (Trim(line_text_).empty()) continue;
      Split(line_text_, &fields_);
      if (fields_.size() != header_.size()) {
        Fail(line_, "",
             fmt::format("expected {} comma-separated fields as in the header, got {}",
                         header_.size(), fields_.size()));
      }
      return true;
    }
    return false;
  }
  const std::vector<std::string_view>& fields() const { return fields_; }

  [[noreturn]] void Fail(std::size_t line, const std::string& column,
                         const std::string& message) const {
    throw RecordingFormatError(file_, line, column, message);
  }
  [[noreturn]] void FailCell(std::size_t column, const std::string& message) const {
    Fail(line_, std::string(header_[column]), message);
  }

 private:
  bool NextLine() {
    if (pos_ >= text_.size()) return false;
    const char* begin = text_.data() + pos_;
    const void* newline = std::memchr(begin, '\n', text_.size() - pos_);
    std::size_t length = newline != nullptr
                             ? static_cast<std::size_t>(static_cast<const char*>(newline) - begin)
                             : text_.size() - pos_;
    pos_ += length + 1;
    if (length > 0 && begin[length - 1] == '\r') --length;
    line_text_ = std::string_view(begin, length);
    ++line_;
    return true;
  }
  static void Split(std::string_view line, std::vector<std::string_view>* out) {
    out->clear();
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      if (comma == std::string_view::npos) {
        out->push_back(line.substr(start));
        return;
      }
      out->push_back(line.substr(start, comma - start));
      start = comma + 1;
    }
  }

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
  std::string_view line_text_;
  std::vector<std::string_view> header_;
  std::vector<std::string_view> fields_;
};

// ---- Cell parsing (all failures name file, line and column through the cursor) -----------------

bool TryParseDouble(std::string_view cell, double* value) {
  const char* end = cell.data() + cell.size();
  auto [ptr, ec] = std::from_chars(cell.data(), end, *value);
  if (ec == std::errc() && ptr == end && !cell.empty()) return true;
  const std::string_view trimmed = Trim(cell);
  if (trimmed.size() == cell.size() || trimmed.empty()) return false;
  return TryParseDouble(trimmed, value);
}

template <typename T>
bool TryParseInteger(std::string_view cell, T* value) {
  const char* end = cell.data() + cell.size();
  auto [ptr, ec] = std::from_chars(cell.data(), end, *value);
  if (ec == std::errc() && !cell.empty()) {
    if (ptr == end) return true;
    // pandas writes integer columns holding NaN as floats ("12.0"): accept an all-zero fraction.
    if (*ptr == '.') {
      const char* p = ptr + 1;
      while (p != end && *p == '0') ++p;
      if (p == end) return true;
    }
  }
  const std::string_view trimmed = Trim(cell);
  if (trimmed.size() == cell.size() || trimmed.empty()) return false;
  return TryParseInteger(trimmed, value);
}

// A finite number: from_chars also reads "nan" / "inf", which no exiD value column may hold
// (positions, sizes, velocities, headings, meta values); `allow_non_finite` admits them where
// pandas may write them (the lead* columns: inf when the relative speed is zero).
double ParseDoubleCell(const CsvCursor& csv, std::size_t column, std::string_view cell,
                       bool allow_non_finite = false) {
  double value = 0.0;
  if (!TryParseDouble(cell, &value)) {
    csv.FailCell(column, fmt::format("expected a number, got {}", Quote(cell)));
  }
  if (!allow_non_finite && !std::isfinite(value)) {
    csv.FailCell(column, fmt::format("expected a finite number, got {}", Quote(cell)));
  }
  return value;
}

// A size (width, length): finite and > 0.
double ParseSizeCell(const CsvCursor& csv, std::size_t column, std::string_view cell) {
  const double value = ParseDoubleCell(csv, column, cell);
  if (!(value > 0.0)) {
    csv.FailCell(column, fmt::format("expected a size > 0 [m], got {}", Quote(cell)));
  }
  return value;
}

template <typename T = int>
T ParseIntCell(const CsvCursor& csv, std::size_t column, std::string_view cell) {
  T value = 0;
  if (!TryParseInteger(cell, &value)) {
    csv.FailCell(column, fmt::format("expected an integer, got {}", Quote(cell)));
  }
  return value;
}

template <typename T>
void ParseListCell(const CsvCursor& csv, std::size_t column, std::string_view cell,
                   ListColumn<T>* out) {
  if (!Trim(cell).empty()) {
    std::size_t start = 0;
    while (true) {
      const std::size_t semicolon = cell.find(';', start);
      const std::string_view item = cell.substr(
          start, semicolon == std::string_view::npos ? std::string_view::npos : semicolon - start);
      T value{};
      bool ok = false;
      if constexpr (std::is_floating_point_v<T>) {
        ok = TryParseDouble(item, &value) && std::isfinite(value);
      } else {
        ok = TryParseInteger(item, &value);
      }
      if (!ok) {
        csv.FailCell(column, fmt::format("expected a ';'-separated list of {}, got {} (item {})",
                                         std::is_floating_point_v<T> ? "finite numbers" : "integers",
                                         Quote(cell), Quote(item)));
      }
      out->values.push_back(value);
      if (semicolon == std::string_view::npos) break;
      start = semicolon + 1;
    }
  }
  out->offsets.push_back(static_cast<std::uint32_t>(out->values.size()));
}

std::string FileName(const std::string& path) { return fs::path(path).filename().string(); }

// ---- Meta files --------------------------------------------------------------------------------

struct TracksMetaWithLines {
  std::vector<TrackMeta> tracks;  // sorted by id
  std::vector<std::size_t> lines;  // line of each entry of `tracks`
};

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

// ---- Writing helpers ---------------------------------------------------------------------------

void AppendDouble(std::string* out, double value) {
  if (std::isnan(value)) return;  // NaN is an empty cell
  std::array<char, 64> buffer;
  out->append(buffer.data(), yaml::FormatDoubleTo(buffer.data(), buffer.data() + buffer.size(),
                                                  value));
}

template <typename T>
void AppendInt(std::string* out, T value) {
  std::array<char, 24> buffer;
  auto [ptr, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out->append(buffer.data(), ptr);
}

template <typename T>
void AppendList(std::string* out, std::span<const T> values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out->push_back(';');
    if constexpr (std::is_floating_point_v<T>) {
      AppendDouble(out, values[i]);
    } else {
      AppendInt(out, values[i]);
    }
  }
}

void AppendHeader(std::string* out, std::span<const std::string_view> names) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out->push_back(',');
    out->append(names[i]);
  }
  out->push_back('\n');
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "wb"),
                                                        &std::fclose);
  if (!file || std::fwrite(text.data(), 1, text.size(), file.get()) != text.size()) {
    throw std::runtime_error(fmt::format("{}: cannot write the file", path.string()));
  }
}

}  // namespace

// ---- RecordingFormatError ----------------------------------------------------------------------

RecordingFormatError::RecordingFormatError(std::string file, std::size_t line, std::string column,
                                           const std::string& message)
    : std::runtime_error(FormatErrorMessage(file, line, column, message)),
      file_(std::move(file)),
      line_(line),
      column_(std::move(column)) {}

// ---- Small helpers -----------------------------------------------------------------------------

ObjectClass ParseObjectClass(std::string_view name) {
  if (name == "car") return ObjectClass::kCar;
  if (name == "van") return ObjectClass::kVan;
  if (name == "truck") return ObjectClass::kTruck;
  if (name == "bus") return ObjectClass::kBus;
  if (name == "trailer") return ObjectClass::kTrailer;
  if (name == "motorcycle") return ObjectClass::kMotorcycle;
  if (name == "bicycle") return ObjectClass::kBicycle;
  if (name == "pedestrian") return ObjectClass::kPedestrian;
  return ObjectClass::kOther;
}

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

// ---- TrackColumns ------------------------------------------------------------------------------

void TrackColumns::Reserve(std::size_t rows) {
  for (auto* v : {&track_id, &frame, &track_lifetime, &lane_change, &lead_id, &rear_id,
                  &left_lead_id, &left_rear_id, &right_lead_id, &right_rear_id, &odr_road_id,
                  &odr_section_no, &odr_lane_id}) {
    v->reserve(rows);
  }
  for (auto* v : {&x_center, &y_center, &heading, &width, &length, &x_velocity, &y_velocity,
                  &x_acceleration, &y_acceleration, &lon_velocity, &lat_velocity,
                  &lon_acceleration, &lat_acceleration, &traveled_distance, &lead_dhw, &lead_dv,
                  &lead_thw, &lead_ttc}) {
    v->reserve(rows);
  }
  for (auto* l : {&lat_lane_center_offset, &lane_width, &lon_lanelet_pos, &lanelet_length}) {
    l->offsets.reserve(rows + 1);
    l->values.reserve(rows);
  }
  lanelet_id.offsets.reserve(rows + 1);
  lanelet_id.values.reserve(rows);
  left_alongside_id.offsets.reserve(rows + 1);
  right_alongside_id.offsets.reserve(rows + 1);
}

void TrackColumns::AppendRow(const TrackRow& r) {
  track_id.push_back(r.track_id);
  frame.push_back(r.frame);
  track_lifetime.push_back(r.track_lifetime);
  x_center.push_back(r.x_center);
  y_center.push_back(r.y_center);
  heading.push_back(r.heading);
  width.push_back(r.width);
  length.push_back(r.length);
  x_velocity.push_back(r.x_velocity);
  y_velocity.push_back(r.y_velocity);
  x_acceleration.push_back(r.x_acceleration);
  y_acceleration.push_back(r.y_acceleration);
  lon_velocity.push_back(r.lon_velocity);
  lat_velocity.push_back(r.lat_velocity);
  lon_acceleration.push_back(r.lon_acceleration);
  lat_acceleration.push_back(r.lat_acceleration);
  traveled_distance.push_back(r.traveled_distance);
  lat_lane_center_offset.Append(r.lat_lane_center_offset);
  lane_width.Append(r.lane_width);
  lanelet_id.Append(r.lanelet_id);
  lane_change.push_back(r.lane_change);
  lon_lanelet_pos.Append(r.lon_lanelet_pos);
  lanelet_length.Append(r.lanelet_length);
  lead_dhw.push_back(r.lead_dhw);
  lead_dv.push_back(r.lead_dv);
  lead_thw.push_back(r.lead_thw);
  lead_ttc.push_back(r.lead_ttc);
  lead_id.push_back(r.lead_id);
  rear_id.push_back(r.rear_id);
  left_lead_id.push_back(r.left_lead_id);
  left_rear_id.push_back(r.left_rear_id);
  left_alongside_id.Append(r.left_alongside_id);
  right_lead_id.push_back(r.right_lead_id);
  right_rear_id.push_back(r.right_rear_id);
  right_alongside_id.Append(r.right_alongside_id);
  odr_road_id.push_back(r.odr_road_id);
  odr_section_no.push_back(r.odr_section_no);
  odr_lane_id.push_back(r.odr_lane_id);
}

std::array<std::size_t, 38> TrackColumns::ColumnSizes() const {
  return {track_id.size(), frame.size(), track_lifetime.size(), x_center.size(),
          y_center.size(), heading.size(), width.size(), length.size(), x_velocity.size(),
          y_velocity.size(), x_acceleration.size(), y_acceleration.size(), lon_velocity.size(),
          lat_velocity.size(), lon_acceleration.size(), lat_acceleration.size(),
          traveled_distance.size(), lat_lane_center_offset.size(), lane_width.size(),
          lanelet_id.size(), lane_change.size(), lon_lanelet_pos.size(), lanelet_length.size(),
          lead_dhw.size(), lead_dv.size(), lead_thw.size(), lead_ttc.size(), lead_id.size(),
          rear_id.size(), left_lead_id.size(), left_rear_id.size(), left_alongside_id.size(),
          right_lead_id.size(), right_rear_id.size(), right_alongside_id.size(),
          odr_road_id.size(), odr_section_no.size(), odr_lane_id.size()};
}

bool TrackColumns::Complete() const {
  const auto sizes = ColumnSizes();
  return std::all_of(sizes.begin(), sizes.end(), [n = size()](std::size_t s) { return s == n; });
}

// Absent columns (ReadOptions) keep TrackRow's defaults.
TrackRow TrackColumns::Row(std::size_t i) const {
  TrackRow r;
  r.track_id = track_id.size() == 0 ? r.track_id : track_id[i];
  r.frame = frame.size() == 0 ? r.frame : frame[i];
  r.track_lifetime = track_lifetime.size() == 0 ? r.track_lifetime : track_lifetime[i];
  r.x_center = x_center.size() == 0 ? r.x_center : x_center[i];
  r.y_center = y_center.size() == 0 ? r.y_center : y_center[i];
  r.heading = heading.size() == 0 ? r.heading : heading[i];
  r.width = width.size() == 0 ? r.width : width[i];
  r.length = length.size() == 0 ? r.length : length[i];
  r.x_velocity = x_velocity.size() == 0 ? r.x_velocity : x_velocity[i];
  r.y_velocity = y_velocity.size() == 0 ? r.y_velocity : y_velocity[i];
  r.x_acceleration = x_acceleration.size() == 0 ? r.x_acceleration : x_acceleration[i];
  r.y_acceleration = y_acceleration.size() == 0 ? r.y_acceleration : y_acceleration[i];
  r.lon_velocity = lon_velocity.size() == 0 ? r.lon_velocity : lon_velocity[i];
  r.lat_velocity = lat_velocity.size() == 0 ? r.lat_velocity : lat_velocity[i];
  r.lon_acceleration = lon_acceleration.size() == 0 ? r.lon_acceleration : lon_acceleration[i];
  r.lat_acceleration = lat_acceleration.size() == 0 ? r.lat_acceleration : lat_acceleration[i];
  r.traveled_distance = traveled_distance.size() == 0 ? r.traveled_distance : traveled_distance[i];
  r.lat_lane_center_offset = lat_lane_center_offset.size() == 0 ? r.lat_lane_center_offset : lat_lane_center_offset[i];
  r.lane_width = lane_width.size() == 0 ? r.lane_width : lane_width[i];
  r.lanelet_id = lanelet_id.size() == 0 ? r.lanelet_id : lanelet_id[i];
  r.lane_change = lane_change.size() == 0 ? r.lane_change : lane_change[i];
  r.lon_lanelet_pos = lon_lanelet_pos.size() == 0 ? r.lon_lanelet_pos : lon_lanelet_pos[i];
  r.lanelet_length = lanelet_length.size() == 0 ? r.lanelet_length : lanelet_length[i];
  r.lead_dhw = lead_dhw.size() == 0 ? r.lead_dhw : lead_dhw[i];
  r.lead_dv = lead_dv.size() == 0 ? r.lead_dv : lead_dv[i];
  r.lead_thw = lead_thw.size() == 0 ? r.lead_thw : lead_thw[i];
  r.lead_ttc = lead_ttc.size() == 0 ? r.lead_ttc : lead_ttc[i];
  r.lead_id = lead_id.size() == 0 ? r.lead_id : lead_id[i];
  r.rear_id = rear_id.size() == 0 ? r.rear_id : rear_id[i];
  r.left_lead_id = left_lead_id.size() == 0 ? r.left_lead_id : left_lead_id[i];
  r.left_rear_id = left_rear_id.size() == 0 ? r.left_rear_id : left_rear_id[i];
  r.left_alongside_id = left_alongside_id.size() == 0 ? r.left_alongside_id : left_alongside_id[i];
  r.right_lead_id = right_lead_id.size() == 0 ? r.right_lead_id : right_lead_id[i];
  r.right_rear_id = right_rear_id.size() == 0 ? r.right_rear_id : right_rear_id[i];
  r.right_alongside_id = right_alongside_id.size() == 0 ? r.right_alongside_id : right_alongside_id[i];
  r.odr_road_id = odr_road_id.size() == 0 ? r.odr_road_id : odr_road_id[i];
  r.odr_section_no = odr_section_no.size() == 0 ? r.odr_section_no : odr_section_no[i];
  r.odr_lane_id = odr_lane_id.size() == 0 ? r.odr_lane_id : odr_lane_id[i];
  return r;
}

// ---- Recording ---------------------------------------------------------------------------------

Recording::Recording(RecordingMeta meta, std::vector<TrackMeta> tracks, TrackColumns rows,
                     bool has_odr_columns)
    : meta_(std::move(meta)),
      tracks_(std::move(tracks)),
      rows_(std::move(rows)),
      has_odr_columns_(has_odr_columns) {
  auto fail = [](const std::string& message) {
    throw std::invalid_argument("Recording: " + message);
  };
  if (!(meta_.frame_rate > 0.0)) fail(fmt::format("frame rate {} is not > 0", meta_.frame_rate));
  std::stable_sort(tracks_.begin(), tracks_.end(),
                   [](const TrackMeta& a, const TrackMeta& b) { return a.track_id < b.track_id; });
  for (std::size_t i = 1; i < tracks_.size(); ++i) {
    if (tracks_[i].track_id == tracks_[i - 1].track_id) {
      fail(fmt::format("track {} is listed twice", tracks_[i].track_id));
    }
  }
  // Every list and scalar column must have one entry per row, or none (a column not read, see
  // ReadOptions); trackId and frame always have one.
  const std::size_t n = rows_.frame.size();
  if (rows_.track_id.size() != n) {
    fail(fmt::format("columns of unequal length ({} track ids vs {} frames)", rows_.track_id.size(), n));
  }
  const auto sizes = rows_.ColumnSizes();
  for (std::size_t s : sizes) {
    if (s != n && s != 0) fail(fmt::format("columns of unequal length ({} vs {} rows)", s, n));
  }
  if (n > std::numeric_limits<std::uint32_t>::max()) fail("more than 2^32 rows");

  // Track id -> index: a dense table when ids are small non-negative numbers (as in the dataset),
  // binary search over tracks_ otherwise.
  if (!tracks_.empty() && tracks_.front().track_id >= 0 &&
      static_cast<std::size_t>(tracks_.back().track_id) < 4 * tracks_.size() + 1024) {
    dense_track_index_.assign(static_cast<std::size_t>(tracks_.back().track_id) + 1, -1);
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      dense_track_index_[tracks_[i].track_id] = static_cast<int>(i);
    }
  }

  // Track index of every row; regroup the rows by track if the input is not grouped in order.
  std::vector<int> row_track(n);
  bool grouped = true;
  for (std::size_t r = 0; r < n; ++r) {
    const int index = TrackIndex(rows_.track_id[r]);
    if (index < 0) fail(fmt::format("row {} names track {}, which has no meta", r,
                                    rows_.track_id[r]));
    row_track[r] = index;
    if (r > 0 && index < row_track[r - 1]) grouped = false;
  }
  track_rows_.assign(tracks_.size(), RowRange{});
  std::vector<std::size_t> counts(tracks_.size(), 0);
  for (int t : row_track) ++counts[t];
  std::size_t offset = 0;
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    track_rows_[t] = RowRange{offset, offset + counts[t]};
    offset += counts[t];
  }
  if (!grouped) {
    std::vector<std::size_t> order(n);
    std::vector<std::size_t> next(tracks_.size());
    for (std::size_t t = 0; t < tracks_.size(); ++t) next[t] = track_rows_[t].begin;
    for (std::size_t r = 0; r < n; ++r) order[next[row_track[r]]++] = r;
    TrackColumns sorted;
    sorted.Reserve(n);
    for (std::size_t r : order) sorted.AppendRow(rows_.Row(r));
    rows_ = std::move(sorted);
  }

  // Per track: frames strictly increasing, consistent with the meta.
  first_frame_ = std::numeric_limits<int>::max();
  last_frame_ = std::numeric_limits<int>::min();
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    const TrackMeta& m = tracks_[t];
    const RowRange range = track_rows_[t];
    if (range.size() == 0) fail(fmt::format("track {} has no rows", m.track_id));
    for (std::size_t r = range.begin + 1; r < range.end; ++r) {
      if (rows_.frame[r] <= rows_.frame[r - 1]) {
        fail(fmt::format("track {}: frame {} follows frame {}", m.track_id, rows_.frame[r],
                         rows_.frame[r - 1]));
      }
    }
    const int first = rows_.frame[range.begin];
    const int last = rows_.frame[range.end - 1];
    if (first != m.initial_frame || last != m.final_frame ||
        range.size() != static_cast<std::size_t>(m.num_frames)) {
      fail(fmt::format("track {}: rows cover frames {}..{} ({} rows), meta says {}..{} ({})",
                       m.track_id, first, last, range.size(), m.initial_frame, m.final_frame,
                       m.num_frames));
    }
    first_frame_ = std::min(first_frame_, first);
    last_frame_ = std::max(last_frame_, last);
  }
  if (tracks_.empty()) {
    first_frame_ = 0;
    last_frame_ = -1;
  }

  // Frame index (CSR): rows present at each frame, in track order.
  const std::int64_t frame_span = std::int64_t{last_frame_} - first_frame_ + 1;
  if (frame_span > std::int64_t{kMaxFrame} + 1) {
    fail(fmt::format("frames {}..{} span more than kMaxFrame + 1 = {} frames", first_frame_,
                     last_frame_, kMaxFrame + 1));
  }
  const std::size_t num_frames = static_cast<std::size_t>(frame_span);
  frame_offsets_.assign(num_frames + 1, 0);
  for (int f : rows_.frame) ++frame_offsets_[f - first_frame_ + 1];
  for (std::size_t i = 1; i < frame_offsets_.size(); ++i) frame_offsets_[i] += frame_offsets_[i - 1];
  frame_rows_.resize(n);
  std::vector<std::uint32_t> cursor(frame_offsets_.begin(), frame_offsets_.end() - 1);
  for (std::size_t r = 0; r < n; ++r) {
    frame_rows_[cursor[rows_.frame[r] - first_frame_]++] = static_cast<std::uint32_t>(r);
  }
}

int Recording::TrackIndex(int track_id) const {
  if (!dense_track_index_.empty()) {
    if (track_id < 0 || static_cast<std::size_t>(track_id) >= dense_track_index_.size()) {
      return -1;
    }
    return dense_track_index_[track_id];
  }
  auto it = std::lower_bound(tracks_.begin(), tracks_.end(), track_id,
                             [](const TrackMeta& m, int id) { return m.track_id < id; });
  if (it == tracks_.end() || it->track_id != track_id) return -1;
  return static_cast<int>(it - tracks_.begin());
}

const TrackMeta* Recording::FindTrack(int track_id) const {
  const int index = TrackIndex(track_id);
  return index < 0 ? nullptr : &tracks_[index];
}

std::optional<std::size_t> Recording::RowAt(int track_id, int frame) const {
  const int index = TrackIndex(track_id);
  if (index < 0) return std::nullopt;
  const RowRange range = track_rows_[index];
  const int first = rows_.frame[range.begin];
  if (frame < first || frame > rows_.frame[range.end - 1]) return std::nullopt;
  // Tracks of the dataset have a row at every frame: direct offset, binary search for gaps.
  const std::size_t guess = range.begin + static_cast<std::size_t>(frame - first);
  if (guess < range.end && rows_.frame[guess] == frame) return guess;
  auto begin = rows_.frame.begin() + static_cast<std::ptrdiff_t>(range.begin);
  auto end = rows_.frame.begin() + static_cast<std::ptrdiff_t>(range.end);
  auto it = std::lower_bound(begin, end, frame);
  if (it == end || *it != frame) return std::nullopt;
  return static_cast<std::size_t>(it - rows_.frame.begin());
}

std::optional<TrackRow> Recording::StateAt(int track_id, int frame) const {
  const std::optional<std::size_t> row = RowAt(track_id, frame);
  if (!row) return std::nullopt;
  return rows_.Row(*row);
}

std::span<const std::uint32_t> Recording::RowsAtFrame(int frame) const {
  if (frame < first_frame_ || frame > last_frame_) return {};
  const std::size_t i = static_cast<std::size_t>(frame - first_frame_);
  return std::span<const std::uint32_t>(frame_rows_.data() + frame_offsets_[i],
                                        frame_offsets_[i + 1] - frame_offsets_[i]);
}

std::vector<int> Recording::TrackIdsAtFrame(int frame) const {
  std::vector<int> ids;
  for (std::uint32_t r : RowsAtFrame(frame)) ids.push_back(rows_.track_id[r]);
  return ids;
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
  for (const fs::path* file : {&out.files.recording_meta, &out.files.tracks_meta, &out.files.tracks}) {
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
  const std::string meta_name = FileName(texts.tracks_meta_name);

  const std::string_view text = texts.tracks;
  CsvCursor csv(text, texts.tracks_name);
  TrackColumns rows;
  const std::size_t expected_rows =
      static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  rows.Reserve(expected_rows);

  // Bind every header column to its destination.
  std::vector<ColumnSink> sinks(csv.header().size());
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
  const int c_track = csv.Require("trackId");
  const int c_frame = csv.Require("frame");
  bind("recordingId", Sink::kRecordingId, static_cast<std::vector<int>*>(nullptr));
  bind("trackId", Sink::kInt, &rows.track_id);
  bind("frame", Sink::kInt, &rows.frame);
  bind("trackLifetime", Sink::kInt, &rows.track_lifetime);
  bind("xCenter", Sink::kDouble, &rows.x_center);
  bind("yCenter", Sink::kDouble, &rows.y_center);
  bind("heading", Sink::kHeading, &rows.heading);
  bind("width", Sink::kSize, &rows.width);
  bind("length", Sink::kSize, &rows.length);
  bind("xVelocity", Sink::kDouble, &rows.x_velocity);
  bind("yVelocity", Sink::kDouble, &rows.y_velocity);
  bind("xAcceleration", Sink::kDouble, &rows.x_acceleration);
  bind("yAcceleration", Sink::kDouble, &rows.y_acceleration);
  bind("lonVelocity", Sink::kDouble, &rows.lon_velocity);
  bind("latVelocity", Sink::kDouble, &rows.lat_velocity);
  bind("lonAcceleration", Sink::kDouble, &rows.lon_acceleration);
  bind("latAcceleration", Sink::kDouble, &rows.lat_acceleration);
  bind("traveledDistance", Sink::kDouble, &rows.traveled_distance);
  bind("latLaneCenterOffset", Sink::kListDouble, &rows.lat_lane_center_offset);
  bind("laneWidth", Sink::kListDouble, &rows.lane_width);
  bind("laneletId", Sink::kListInt64, &rows.lanelet_id);
  bind("laneChange", Sink::kInt, &rows.lane_change);
  bind("lonLaneletPos", Sink::kListDouble, &rows.lon_lanelet_pos);
  bind("laneletLength", Sink::kListDouble, &rows.lanelet_length);
  bind("leadDHW", Sink::kDoubleOrNan, &rows.lead_dhw);
  bind("leadDV", Sink::kDoubleOrNan, &rows.lead_dv);
  bind("leadTHW", Sink::kDoubleOrNan, &rows.lead_thw);
  bind("leadTTC", Sink::kDoubleOrNan, &rows.lead_ttc);
  bind("leadId", Sink::kId, &rows.lead_id);
  bind("rearId", Sink::kId, &rows.rear_id);
  bind("leftLeadId", Sink::kId, &rows.left_lead_id);
  bind("leftRearId", Sink::kId, &rows.left_rear_id);
  bind("leftAlongsideId", Sink::kListInt, &rows.left_alongside_id);
  bind("rightLeadId", Sink::kId, &rows.right_lead_id);
  bind("rightRearId", Sink::kId, &rows.right_rear_id);
  bind("rightAlongsideId", Sink::kListInt, &rows.right_alongside_id);
  const bool has_road = bind("odrRoadId", Sink::kId, &rows.odr_road_id, false);
  const bool has_section = bind("odrSectionNo", Sink::kId, &rows.odr_section_no, false);
  const bool has_lane = bind("odrLaneId", Sink::kId, &rows.odr_lane_id, false);
  if (!options.columns.empty()) {
    // Columns not asked for stay empty (absent): their cells are not parsed.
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

  // Track id -> index into tracks_meta, dense when ids are small.
  const auto& metas = tracks_meta.tracks;
  std::unordered_map<int, int> sparse_index;
  std::vector<int> dense_index;
  if (!metas.empty() && metas.front().track_id >= 0 &&
      static_cast<std::size_t>(metas.back().track_id) < 4 * metas.size() + 1024) {
    dense_index.assign(static_cast<std::size_t>(metas.back().track_id) + 1, -1);
    for (std::size_t i = 0; i < metas.size(); ++i) dense_index[metas[i].track_id] = static_cast<int>(i);
  } else {
    for (std::size_t i = 0; i < metas.size(); ++i) sparse_index[metas[i].track_id] = static_cast<int>(i);
  }
  auto find_track = [&](int id) -> int {
    if (!dense_index.empty()) {
      return (id >= 0 && static_cast<std::size_t>(id) < dense_index.size()) ? dense_index[id]
                                                                            : -1;
    }
    auto it = sparse_index.find(id);
    return it == sparse_index.end() ? -1 : it->second;
  };
  std::vector<TrackParseState> state(metas.size());

  const int recording_id = meta.recording_id;
  int last_track_id = std::numeric_limits<int>::min();
  int last_track_index = -1;
  while (csv.NextRow()) {
    const auto& f = csv.fields();
    for (std::size_t c = 0; c < f.size(); ++c) {
      const ColumnSink& s = sinks[c];
      const std::string_view cell = f[c];
      switch (s.kind) {
        case Sink::kSkip:
          break;
        case Sink::kRecordingId: {
          const int id = ParseIntCell(csv, c, cell);
          if (id != recording_id) {
            csv.FailCell(c, fmt::format("expected {} (recordingId of {}), got {}", recording_id,
                                        FileName(texts.recording_meta_name), Quote(cell)));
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

    // Row-level checks: the track exists and its frames increase.
    const int track_id = rows.track_id.back();
    const int frame = rows.frame.back();
    if (frame < 0 || frame > kMaxFrame) {
      csv.FailCell(c_frame, fmt::format("expected a frame number in [0, {}], got {}", kMaxFrame,
                                        frame));
    }
    if (track_id != last_track_id) {
      last_track_index = find_track(track_id);
      last_track_id = track_id;
      if (last_track_index < 0) {
        csv.FailCell(c_track, fmt::format("track {} is not in {}", track_id, meta_name));
      }
    }
    TrackParseState& t = state[last_track_index];
    if (!t.seen) {
      t.seen = true;
      t.first_frame = frame;
      t.first_line = csv.line();
    } else if (frame <= t.last_frame) {
      csv.FailCell(c_frame, fmt::format("frames of track {} out of order: expected a frame after "
                                        "{} (line {}), got {}",
                                        track_id, t.last_frame, t.last_line, frame));
    }
    t.last_frame = frame;
    t.last_line = csv.line();
    ++t.rows;
  }

  // Track-level checks against tracksMeta.
  const std::string tracks_name = FileName(texts.tracks_name);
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

  // Absent optional columns read as -1.
  const std::size_t n = rows.size();
  const auto selected = [&](std::string_view name) {
    return options.columns.empty() ||
           std::find(options.columns.begin(), options.columns.end(), name) != options.columns.end();
  };
  if (!has_road && selected("odrRoadId")) rows.odr_road_id.assign(n, -1);
  if (!has_section && selected("odrSectionNo")) rows.odr_section_no.assign(n, -1);
  if (!has_lane && selected("odrLaneId")) rows.odr_lane_id.assign(n, -1);
  return Recording(std::move(meta), std::move(tracks_meta.tracks), std::move(rows),
                   has_road || has_section || has_lane);
}

Recording ReadRecording(const fs::path& data_folder, int recording_id) {
  return ReadRecording(RecordingFilesIn(data_folder, recording_id));
}

// ---- Writing -----------------------------------------------------------------------------------

void WriteRecording(const Recording& recording, const fs::path& folder, int recording_id) {
  if (!recording.rows().Complete()) {
    throw std::invalid_argument("WriteRecording: the recording was read with a column selection "
                                "(ReadOptions); only a complete recording can be written");
  }
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) {
    throw std::runtime_error(fmt::format("{}: cannot create the folder: {}", folder.string(),
                                         ec.message()));
  }
  const RecordingFiles files = RecordingFilesIn(folder, recording_id);
  const RecordingMeta& m = recording.meta();

  std::string out;
  AppendHeader(&out, kRecordingMetaColumns);
  AppendInt(&out, recording_id);
  out += ',';
  AppendInt(&out, m.location_id);
  out += ',';
  AppendDouble(&out, m.frame_rate);
  out += ',';
  AppendDouble(&out, m.speed_limit);
  out += ',';
  out += m.weekday;
  out += ',';
  out += m.start_time;
  out += ',';
  AppendDouble(&out, m.duration);
  out += ',';
  AppendInt(&out, m.num_tracks);
  out += ',';
  AppendInt(&out, m.num_vehicles);
  out += ',';
  AppendInt(&out, m.num_vrus);
  out += ',';
  AppendDouble(&out, m.lat_location);
  out += ',';
  AppendDouble(&out, m.lon_location);
  out += ',';
  AppendDouble(&out, m.x_utm_origin);
  out += ',';
  AppendDouble(&out, m.y_utm_origin);
  out += ',';
  AppendDouble(&out, m.ortho_px_to_meter);
  out += '\n';
  WriteFile(files.recording_meta, out);

  out.clear();
  AppendHeader(&out, kTracksMetaColumns);
  for (const TrackMeta& t : recording.tracks()) {
    AppendInt(&out, recording_id);
    out += ',';
    AppendInt(&out, t.track_id);
    out += ',';
    AppendInt(&out, t.initial_frame);
    out += ',';
    AppendInt(&out, t.final_frame);
    out += ',';
    AppendInt(&out, t.num_frames);
    out += ',';
    AppendDouble(&out, t.width);
    out += ',';
    AppendDouble(&out, t.length);
    out += ',';
    out += t.class_name;
    out += '\n';
  }
  WriteFile(files.tracks_meta, out);

  const TrackColumns& r = recording.rows();
  const bool odr = recording.has_odr_columns();
  out.clear();
  out.reserve(r.size() * 260 + 1024);
  AppendHeader(&out, std::span<const std::string_view>(kTracksColumns).first(
                         kTracksColumns.size() - (odr ? 0 : kNumOptionalOdrColumns)));
  for (std::size_t i = 0; i < r.size(); ++i) {
    auto d = [&](double v) {
      AppendDouble(&out, v);
      out += ',';
    };
    auto n = [&](int v) {
      AppendInt(&out, v);
      out += ',';
    };
    n(recording_id);
    n(r.track_id[i]);
    n(r.frame[i]);
    n(r.track_lifetime[i]);
    d(r.x_center[i]);
    d(r.y_center[i]);
    out += yaml::FormatDegrees(r.heading[i]);
    out += ',';
    d(r.width[i]);
    d(r.length[i]);
    d(r.x_velocity[i]);
    d(r.y_velocity[i]);
    d(r.x_acceleration[i]);
    d(r.y_acceleration[i]);
    d(r.lon_velocity[i]);
    d(r.lat_velocity[i]);
    d(r.lon_acceleration[i]);
    d(r.lat_acceleration[i]);
    d(r.traveled_distance[i]);
    AppendList(&out, r.lat_lane_center_offset[i]);
    out += ',';
    AppendList(&out, r.lane_width[i]);
    out += ',';
    AppendList(&out, r.lanelet_id[i]);
    out += ',';
    n(r.lane_change[i]);
    AppendList(&out, r.lon_lanelet_pos[i]);
    out += ',';
    AppendList(&out, r.lanelet_length[i]);
    out += ',';
    d(r.lead_dhw[i]);
    d(r.lead_dv[i]);
    d(r.lead_thw[i]);
    d(r.lead_ttc[i]);
    n(r.lead_id[i]);
    n(r.rear_id[i]);
    n(r.left_lead_id[i]);
    n(r.left_rear_id[i]);
    AppendList(&out, r.left_alongside_id[i]);
    out += ',';
    n(r.right_lead_id[i]);
    n(r.right_rear_id[i]);
    AppendList(&out, r.right_alongside_id[i]);
    if (odr) {
      out += ',';
      n(r.odr_road_id[i]);
      n(r.odr_section_no[i]);
      AppendInt(&out, r.odr_lane_id[i]);
    }
    out += '\n';
  }
  WriteFile(files.tracks, out);
}

}  // namespace merge
