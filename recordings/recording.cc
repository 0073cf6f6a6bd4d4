// The recording every format's reader produces (recording.h): its error type, the object
// classes, the tracks as columns and the frame indexes.
#include "recordings/recording.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace merge {

namespace {

std::string FormatErrorMessage(const std::string& file, std::size_t line,
                               const std::string& column, const std::string& message) {
  std::string out = file;
  if (line > 0) out += fmt::format(":{}", line);
  out += ": ";
  if (!column.empty()) out += fmt::format("column '{}': ", column);
  out += message;
  return out;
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
  r.lat_lane_center_offset =
      lat_lane_center_offset.size() == 0 ? r.lat_lane_center_offset : lat_lane_center_offset[i];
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
  r.right_alongside_id =
      right_alongside_id.size() == 0 ? r.right_alongside_id : right_alongside_id[i];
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
    fail(fmt::format("columns of unequal length ({} track ids vs {} frames)", rows_.track_id.size(),
                     n));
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
  for (std::size_t i = 1; i < frame_offsets_.size(); ++i)
    frame_offsets_[i] += frame_offsets_[i - 1];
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

}  // namespace merge
