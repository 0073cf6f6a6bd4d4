// Writing a recording as ExiD's three CSVs (exid_recording.h).
#include "recordings/exid/exid_recording.h"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "utilities/yaml_fields.h"

namespace merge {

namespace fs = std::filesystem;

namespace {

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
  AppendHeader(&out, RecordingMetaColumns());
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
  AppendHeader(&out, TracksMetaColumns());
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
  AppendHeader(&out, TracksColumns().first(TracksColumns().size() -
                                           (odr ? 0 : kNumOptionalOdrColumns)));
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
