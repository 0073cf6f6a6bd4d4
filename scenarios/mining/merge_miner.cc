#include "scenarios/mining/merge_miner.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <deque>
#include <limits>
#include <set>
#include <sstream>

#include "scenarios/scenario.h"
#include "utilities/yaml_fields.h"

namespace merge::mining {
namespace fs = std::filesystem;

const char* ToString(SkipReason reason) {
  switch (reason) {
    case SkipReason::kTakesExit: return "takes_exit";
    case SkipReason::kNeverLeavesRamp: return "never_leaves_ramp";
    case SkipReason::kCutOffByRecording: return "cut_off_by_recording";
    case SkipReason::kStartsMidLaneChange: return "starts_mid_lane_change";
    case SkipReason::kTooShort: return "too_short";
    case SkipReason::kTargetNotOnMap: return "target_not_on_map";
  }
  return "unknown";
}

std::string MergeRecord::ScenarioName() const {
  return fmt::format("r{:02d}_t{}", recording_id, ego_track_id);
}

// ---- The map ------------------------------------------------------------------------------------

MinerMap::MinerMap(LoadedRoad loaded) : loaded_(std::move(loaded)) {
  const LaneletGraph graph = BuildLaneletGraph(loaded_.map);
  // Ramp lanelets: onramp=yes and everything upstream of one (breadth first over predecessors).
  std::deque<std::int64_t> queue;
  for (const auto& [id, lanelet] : loaded_.map.lanelets) {
    ramp_[id] = lanelet.onramp;
    if (lanelet.onramp) queue.push_back(id);
  }
  while (!queue.empty()) {
    const std::int64_t id = queue.front();
    queue.pop_front();
    const auto predecessors = graph.predecessors.find(id);
    if (predecessors == graph.predecessors.end()) continue;
    for (std::int64_t before : predecessors->second) {
      bool& is_ramp = ramp_[before];
      if (!is_ramp && !loaded_.map.lanelet(before).offramp) {
        is_ramp = true;
        queue.push_back(before);
      }
    }
  }
  for (const Lane& lane : loaded_.road.lanes()) {
    for (const LaneletSpan& span : lane.lanelets()) lane_of_[span.lanelet_id] = lane.index();
  }
}

bool MinerMap::IsRamp(std::int64_t lanelet_id) const {
  const auto it = ramp_.find(lanelet_id);
  return it != ramp_.end() && it->second;
}

bool MinerMap::IsOfframp(std::int64_t lanelet_id) const {
  const auto it = loaded_.map.lanelets.find(lanelet_id);
  return it != loaded_.map.lanelets.end() && it->second.offramp;
}

int MinerMap::LaneOf(std::int64_t lanelet_id) const {
  const auto it = lane_of_.find(lanelet_id);
  return it == lane_of_.end() ? -1 : it->second;
}

namespace {

bool IsHeavy(const TrackMeta& meta) {
  const ObjectClass c = meta.object_class();
  return c == ObjectClass::kTruck || c == ObjectClass::kBus || c == ObjectClass::kTrailer;
}

// Reads the rows of one recording the miner needs, by row index.
class RowView {
 public:
  explicit RowView(const Recording& recording) : rows_(recording.rows()) {}

  Vec2 Centre(std::size_t r) const { return {rows_.x_center[r], rows_.y_center[r]}; }
  double Speed(std::size_t r) const { return std::hypot(rows_.x_velocity[r], rows_.y_velocity[r]); }
  std::span<const std::int64_t> Lanelets(std::size_t r) const { return rows_.lanelet_id[r]; }

  // The lanelet holding the vehicle's centre: of the lanelets it overlaps, the one with the
  // smallest |latLaneCenterOffset| (ExiD lists one offset per lanelet); -1 if none.
  std::int64_t CentreLanelet(std::size_t r) const {
    const auto ids = rows_.lanelet_id[r];
    const auto offsets = rows_.lat_lane_center_offset[r];
    if (ids.empty()) return -1;
    std::size_t best = 0;
    if (offsets.size() == ids.size()) {
      for (std::size_t i = 1; i < ids.size(); ++i) {
        if (std::abs(offsets[i]) < std::abs(offsets[best])) best = i;
      }
    }
    return ids[best];
  }

 private:
  const TrackColumns& rows_;
};

// Where a merge lane's acceleration part lies: [zone_begin, length], parallel until taper_begin.
struct MergeZone {
  double zone_begin = 0.0;
  double taper_begin = 0.0;
  double length = 0.0;
};

MergeZone MergeZoneOf(const Road& road, int merge_lane, int target_lane) {
  const Lane& lane = road.lane(merge_lane);
  MergeZone zone;
  zone.length = lane.length();
  double begin = std::numeric_limits<double>::infinity();
  double any_begin = std::numeric_limits<double>::infinity();
  for (const NeighborInterval& interval : road.neighbors(merge_lane)) {
    if (interval.side != Side::kLeft || interval.neighbor != target_lane) continue;
    any_begin = std::min(any_begin, interval.from_p);
    if (interval.change_allowed) begin = std::min(begin, interval.from_p);
  }
  if (!std::isfinite(begin)) begin = std::isfinite(any_begin) ? any_begin : 0.0;
  zone.zone_begin = begin;
  // The parallel part ends where the width first falls below 90 % of its typical width (the
  // median over the zone's first half): a taper, however it is mapped, narrows steadily.
  std::vector<double> widths;
  const double half = begin + 0.5 * (zone.length - begin);
  for (double p = begin; p <= half; p += 1.0) widths.push_back(lane.Width(p));
  zone.taper_begin = zone.length;
  if (!widths.empty()) {
    std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
    const double typical = widths[widths.size() / 2];
    for (double p = begin; p <= zone.length; p += 0.5) {
      if (lane.Width(p) < 0.9 * typical) {
        zone.taper_begin = p;
        break;
      }
    }
  }
  return zone;
}

// A vehicle's position along the target lane at one frame.
struct LanePosition {
  int track_index = -1;
  double p = 0.0;
  double speed = 0.0;
};

class RecordingMiner {
 public:
  RecordingMiner(const Recording& recording, const MinerMap& map, const MinerParams& params)
      : recording_(recording), map_(map), params_(params), rows_(recording),
        fps_(recording.meta().frame_rate) {}

  RecordingMergeResult Run() {
    RecordingMergeResult result;
    for (int t = 0; t < static_cast<int>(recording_.tracks().size()); ++t) {
      const RowRange range = recording_.TrackRows(t);
      if (range.size() == 0 || !map_.IsRamp(rows_.CentreLanelet(range.begin))) continue;
      ++result.ramp_tracks;
      MergeRecord merge;
      const std::optional<SkipReason> skip = MineTrack(t, &merge);
      const int track_id = recording_.tracks()[t].track_id;
      if (skip) {
        ++result.skipped[*skip];
        result.skipped_tracks.emplace_back(track_id, *skip);
      } else {
        result.merges.push_back(std::move(merge));
      }
    }
    return result;
  }

 private:
  int Frames(double seconds) const { return static_cast<int>(std::llround(seconds * fps_)); }

  std::optional<SkipReason> MineTrack(int t, MergeRecord* out) {
    const TrackMeta& meta = recording_.tracks()[t];
    const RowRange range = recording_.TrackRows(t);
    const TrackColumns& rows = recording_.rows();
    const Road& road = map_.road();

    // The lane change out of the ramp.
    std::size_t lc_row = range.end;
    std::int64_t target_lanelet = -1;
    for (std::size_t r = range.begin + 1; r < range.end; ++r) {
      if (rows.lane_change[r] != 1) continue;
      const std::int64_t entered = rows_.CentreLanelet(r);
      if (map_.IsRamp(entered)) continue;  // a change between ramp lanes
      if (map_.IsOfframp(entered)) return SkipReason::kTakesExit;
      lc_row = r;
      target_lanelet = entered;
      break;
    }
    const int recording_last = recording_.last_frame();
    if (lc_row == range.end) {
      for (std::int64_t id : rows_.Lanelets(range.end - 1)) {
        if (map_.IsOfframp(id)) return SkipReason::kTakesExit;
      }
      return meta.final_frame >= recording_last ? SkipReason::kCutOffByRecording
                                                : SkipReason::kNeverLeavesRamp;
    }
    const int target_lane = map_.LaneOf(target_lanelet);
    // The merge lane: the ramp lane the track leaves (its centre lanelet just before the change).
    int merge_lane = -1;
    for (std::size_t r = lc_row; r-- > range.begin && merge_lane < 0;) {
      const std::int64_t id = rows_.CentreLanelet(r);
      if (map_.IsRamp(id)) merge_lane = map_.LaneOf(id);
    }
    if (target_lane < 0 || merge_lane < 0) return SkipReason::kTargetNotOnMap;
    const Lane& merge = road.lane(merge_lane);
    const Lane& target = road.lane(target_lane);
    const MergeZone zone = MergeZoneOf(road, merge_lane, target_lane);

    // First frame on the acceleration lane: on the merge lane with p >= the zone's beginning.
    const int lc_frame = rows.frame[lc_row];
    int accel_entry_frame = lc_frame;
    double hint = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t r = range.begin; r < lc_row; ++r) {
      if (!OverlapsLane(r, merge_lane)) continue;
      const LanePoint point = merge.ProjectNear(rows_.Centre(r), hint);
      hint = point.p;
      if (point.p >= zone.zone_begin) {
        accel_entry_frame = rows.frame[r];
        break;
      }
    }
    int start_frame = std::max(lc_frame - Frames(params_.lead_s), accel_entry_frame);
    start_frame = std::min(start_frame, lc_frame - Frames(params_.min_lead_s));
    if (start_frame < meta.initial_frame) {
      if (lc_frame - meta.initial_frame < Frames(params_.min_lead_s)) {
        return SkipReason::kStartsMidLaneChange;
      }
      start_frame = meta.initial_frame;
    }

    // The end: the human's centre past the merge lane's end, along the target lane, + margin.
    const double end_on_target = target.Project(merge.Position(merge.length())).p;
    std::optional<int> passed_frame;
    hint = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t r = lc_row; r < range.end; ++r) {
      const LanePoint point = target.ProjectNear(rows_.Centre(r), hint, 40.0);
      hint = point.p;
      if (point.p >= end_on_target) {
        passed_frame = rows.frame[r];
        break;
      }
    }
    if (!passed_frame) return SkipReason::kCutOffByRecording;
    int end_frame = *passed_frame + Frames(params_.margin_s);
    const int step_frames = Frames(params_.duration_step_s);
    if (step_frames > 0) {
      end_frame =
          start_frame + (end_frame - start_frame + step_frames - 1) / step_frames * step_frames;
    }
    end_frame = std::min({end_frame, meta.final_frame, recording_last});
    const double duration = (end_frame - start_frame) / fps_;
    if (duration < params_.min_duration_s) return SkipReason::kTooShort;

    MergeRecord& m = *out;
    m.recording_id = recording_.meta().recording_id;
    m.location_id = recording_.meta().location_id;
    m.ego_track_id = meta.track_id;
    m.ego_class = meta.class_name;
    m.start_frame = start_frame;
    m.end_frame = end_frame;
    m.duration_s = duration;
    m.target_lanelet_id = target_lanelet;
    m.lane_change_frame = lc_frame;
    m.human_merge_time_s = (lc_frame - start_frame) / fps_;
    const std::size_t start_row = *recording_.RowAt(meta.track_id, start_frame);
    m.ego_speed_mps = rows_.Speed(start_row);

    // Gaps at the lane change.
    const std::vector<LanePosition> at_lc = OnLane(lc_frame, target_lane, meta.track_id);
    const double ego_p = target.Project(rows_.Centre(lc_row)).p;
    const double ego_speed = rows_.Speed(lc_row);
    const LanePosition* leader = nullptr;
    const LanePosition* follower = nullptr;
    for (const LanePosition& other : at_lc) {
      if (other.p >= ego_p && (leader == nullptr || other.p < leader->p)) leader = &other;
      if (other.p < ego_p && (follower == nullptr || other.p > follower->p)) follower = &other;
    }
    if (leader != nullptr) {
      const TrackMeta& lm = recording_.tracks()[leader->track_index];
      m.leader_track_id = lm.track_id;
      m.front_gap_m = leader->p - ego_p - 0.5 * (lm.length + meta.length);
      if (ego_speed > 0.1) m.front_gap_s = *m.front_gap_m / ego_speed;
      m.truck_bounds_gap |= IsHeavy(lm);
    }
    if (follower != nullptr) {
      const TrackMeta& fm = recording_.tracks()[follower->track_index];
      m.follower_track_id = fm.track_id;
      m.rear_gap_m = ego_p - follower->p - 0.5 * (fm.length + meta.length);
      if (follower->speed > 0.1) m.rear_gap_s = *m.rear_gap_m / follower->speed;
      m.truck_bounds_gap |= IsHeavy(fm);
    }

    // Target-lane traffic around the human: at the start, and sampled over the scenario.
    const double start_p = target.Project(rows_.Centre(start_row)).p;
    for (const LanePosition& other : OnLane(start_frame, target_lane, meta.track_id)) {
      if (std::abs(other.p - start_p) <= params_.neighbourhood_m) ++m.target_lane_vehicles;
    }
    double density_sum = 0.0, speed_sum = 0.0;
    int density_samples = 0, speed_samples = 0;
    const int step = std::max(1, Frames(params_.sample_period_s));
    for (int frame = start_frame; frame <= end_frame; frame += step) {
      const auto row = recording_.RowAt(meta.track_id, frame);
      if (!row) continue;
      const double p = target.Project(rows_.Centre(*row)).p;
      const double lo = std::max(0.0, p - params_.density_window_m);
      const double hi = std::min(target.length(), p + params_.density_window_m);
      if (hi - lo < 50.0) continue;  // the human is off the mapped target lane
      int count = 0;
      for (const LanePosition& other : OnLane(frame, target_lane, meta.track_id)) {
        if (other.p < lo || other.p > hi) continue;
        ++count;
        speed_sum += other.speed;
        ++speed_samples;
      }
      density_sum += count / ((hi - lo) / 1000.0);
      ++density_samples;
    }
    if (density_samples > 0) m.density_veh_per_km = density_sum / density_samples;
    if (speed_samples > 0) m.target_lane_mean_speed_mps = speed_sum / speed_samples;

    // The acceleration lane.
    const double merge_p = merge.Project(rows_.Centre(lc_row)).p;
    m.accel_lane_parallel_m = zone.taper_begin - zone.zone_begin;
    m.accel_left_at_merge_m = zone.taper_begin - merge_p;
    m.lane_left_at_merge_m = zone.length - merge_p;
    return std::nullopt;
  }

  // Whether row r's vehicle overlaps a lanelet of `lane`.
  bool OverlapsLane(std::size_t r, int lane) const {
    const auto ids = rows_.Lanelets(r);
    return std::any_of(ids.begin(), ids.end(),
                       [&](std::int64_t id) { return map_.LaneOf(id) == lane; });
  }

  // Every other vehicle on `lane` at `frame` (by the lanelets it overlaps), with its position.
  std::vector<LanePosition> OnLane(int frame, int lane, int except_track) const {
    std::vector<LanePosition> out;
    const Lane& target = map_.road().lane(lane);
    const TrackColumns& rows = recording_.rows();
    for (std::uint32_t r : recording_.RowsAtFrame(frame)) {
      if (rows.track_id[r] == except_track) continue;
      if (!OverlapsLane(r, lane)) continue;
      out.push_back({recording_.TrackIndex(rows.track_id[r]), target.Project(rows_.Centre(r)).p,
                     rows_.Speed(r)});
    }
    return out;
  }

  const Recording& recording_;
  const MinerMap& map_;
  const MinerParams& params_;
  RowView rows_;
  double fps_;
};

}  // namespace

RecordingMergeResult MineRecording(const Recording& recording, const MinerMap& map,
                                   const MinerParams& params) {
  return RecordingMiner(recording, map, params).Run();
}

std::vector<std::string> MinerColumns() {
  // Sizes come from tracksMeta; the other columns are not needed.
  return {"recordingId", "trackId",   "frame",     "xCenter",             "yCenter",
          "xVelocity",   "yVelocity", "laneletId", "latLaneCenterOffset", "laneChange"};
}

std::vector<int> DatasetRecordingIds(const fs::path& dataset_root) {
  std::vector<int> ids;
  std::error_code error;
  const fs::path data = dataset_root / "data";
  for (const auto& entry : fs::directory_iterator(data, error)) {
    const std::string name = entry.path().filename().string();
    constexpr std::string_view kSuffix = "_tracks.csv";
    if (name.size() <= kSuffix.size() || !name.ends_with(kSuffix)) continue;
    const std::string_view digits(name.data(), name.size() - kSuffix.size());
    int id = -1;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), id);
    if (ec == std::errc() && ptr == digits.data() + digits.size() && id >= 0) ids.push_back(id);
  }
  if (error) {
    throw RecordingFormatError(data.string(), 0, "",
                               "cannot list the dataset's data folder: " + error.message());
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

DatasetMiner::DatasetMiner(fs::path dataset_root, MinerParams params)
    : root_(std::move(dataset_root)), params_(params) {}

const MinerMap& DatasetMiner::MapFor(const DatasetRecording& located) {
  const std::string key = fmt::format("{}@{},{}", located.map.string(), located.meta.x_utm_origin,
                                      located.meta.y_utm_origin);
  auto& slot = maps_[key];
  if (!slot) {
    slot = std::make_unique<MinerMap>(LoadRoad(located.map.string(), located.meta.x_utm_origin,
                                               located.meta.y_utm_origin));
  }
  return *slot;
}

RecordingMergeResult DatasetMiner::Mine(int recording_id) {
  const DatasetRecording located = LocateRecording(root_, recording_id);
  const MinerMap& map = MapFor(located);
  ReadOptions options;
  options.columns = MinerColumns();
  const Recording recording = ReadRecording(located.files, options);
  return MineRecording(recording, map, params_);
}

// ---- index.csv and scenario files ---------------------------------------------------------------

const std::vector<std::string>& IndexColumns() {
  static const std::vector<std::string> kColumns = {
      "scenario",         "file",
      "recording",        "location",
      "ego_track",        "ego_class",
      "start_frame",      "duration_s",
      "target_lanelet",   "ego_speed_mps",
      "human_merge_time_s", "front_gap_m",
      "front_gap_s",      "rear_gap_m",
      "rear_gap_s",       "leader_track",
      "follower_track",   "truck_bounds_gap",
      "target_lane_vehicles_150m", "target_lane_mean_speed_mps",
      "density_veh_per_km", "accel_lane_parallel_m",
      "accel_left_at_merge_m", "lane_left_at_merge_m"};
  return kColumns;
}

namespace {

std::string Number(double value) { return fmt::format("{:.3f}", value); }
std::string Number(const std::optional<double>& value) { return value ? Number(*value) : ""; }
std::string Id(int id) { return id < 0 ? "" : std::to_string(id); }

}  // namespace

std::string IndexRow(const MergeRecord& m, const std::string& file) {
  const std::vector<std::string> cells = {
      m.ScenarioName(),
      file,
      std::to_string(m.recording_id),
      std::to_string(m.location_id),
      std::to_string(m.ego_track_id),
      m.ego_class,
      std::to_string(m.start_frame),
      fmt::format("{}", m.duration_s),
      std::to_string(m.target_lanelet_id),
      Number(m.ego_speed_mps),
      Number(m.human_merge_time_s),
      Number(m.front_gap_m),
      Number(m.front_gap_s),
      Number(m.rear_gap_m),
      Number(m.rear_gap_s),
      Id(m.leader_track_id),
      Id(m.follower_track_id),
      m.truck_bounds_gap ? "true" : "false",
      std::to_string(m.target_lane_vehicles),
      Number(m.target_lane_mean_speed_mps),
      Number(m.density_veh_per_km),
      Number(m.accel_lane_parallel_m),
      Number(m.accel_left_at_merge_m),
      Number(m.lane_left_at_merge_m)};
  std::string row;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i > 0) row += ',';
    row += cells[i];
  }
  return row;
}

std::string MergeScenarioYaml(const MergeRecord& m, const std::string& name,
                              const std::string& description, const std::string& dataset_dir) {
  ScenarioSpec scenario;
  scenario.name = name;
  scenario.description = description;
  scenario.dataset_dir = dataset_dir;
  scenario.recording_id = m.recording_id;
  scenario.ego_track_id = m.ego_track_id;
  scenario.start_frame = m.start_frame;
  scenario.duration_s = m.duration_s;
  scenario.target_lanelet_id = m.target_lanelet_id;
  auto gap = [](const std::optional<double>& metres, const std::optional<double>& seconds) {
    if (!metres) return std::string("none");
    return seconds ? fmt::format("{:.1f} m ({:.1f} s)", *metres, *seconds)
                   : fmt::format("{:.1f} m", *metres);
  };
  std::string comment = fmt::format(
      "# Mined by mine_merges (scenarios/mining/merge_miner.h) from recording {} (location {}).\n"
      "# Human ({}, track {}) at {:.1f} m/s at the start, lane change after {:.1f} s into lanelet "
      "{};\n# gaps there: front {}, rear {}{}; {} target-lane vehicles within 150 m at the start,\n"
      "# target lane {:.1f} veh/km at {} m/s; acceleration lane {:.0f} m, {:.0f} m of it left at "
      "the lane change.\n",
      m.recording_id, m.location_id, m.ego_class, m.ego_track_id, m.ego_speed_mps,
      m.human_merge_time_s, m.target_lanelet_id, gap(m.front_gap_m, m.front_gap_s),
      gap(m.rear_gap_m, m.rear_gap_s), m.truck_bounds_gap ? " (a truck bounds the gap)" : "",
      m.target_lane_vehicles, m.density_veh_per_km,
      m.target_lane_mean_speed_mps ? fmt::format("{:.1f}", *m.target_lane_mean_speed_mps)
                                   : std::string("-"),
      m.accel_lane_parallel_m, m.accel_left_at_merge_m);
  return comment + yaml::SaveYamlString(scenario);
}

}  // namespace merge::mining
