#pragma once
// The merge miner: every on-ramp merge of an ExiD-format recording as a scenario.
//
// A merge is a track that starts on a ramp lanelet and later has laneChange=1 into a lanelet that
// is not a ramp lanelet (that lanelet is the scenario's target). Ramp lanelets are those tagged
// onramp=yes and every lanelet on a chain that leads into one (their transitive predecessors:
// real ExiD maps tag the acceleration lane but not always the ramp before it).
//
// For each merge (times in frames of the recording, fps = frameRate):
//   lane change   the first frame with laneChange=1 whose lanelets include a non-ramp lanelet; the
//                 human's merge time is this frame minus the start frame.
//   start frame   max(lane change - lead_s, the first frame on the acceleration lane), clipped to
//                 the track's first frame: the ego is already beside the target lane, a few
//                 seconds before its lane change, as in the paper's scenarios. The acceleration
//                 lane is the part of the merge lane (the ramp lane the track leaves) that has the
//                 target lane on its left with a lane change allowed.
//   end frame     the first frame at which the human's centre is past the end of the merge lane
//                 (its taper), measured along the target lane, plus margin_s, rounded up so that
//                 the duration is a whole multiple of duration_step_s (scenarios of a location
//                 then share a few lengths); clipped to the recording's and the track's last
//                 frame. duration_s = (end - start) / fps.
// Tracks that give no usable merge are skipped and counted by SkipReason.
//
// Features of each merge (MergeRecord; all from the recording and the map, in SI units):
// positions along a lane are lane projections (merge::Lane), gaps are bumper to bumper along the
// target lane, time gaps divide by the speed of the vehicle behind (the human for the front gap,
// the follower for the rear gap).

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "recordings/exid/exid_recording.h"
#include "recordings/lanelet2/road_builder.h"

namespace merge::mining {

struct MinerParams {
  double lead_s = 8.0;             ///< start at most this long before the lane change [s]
  double min_lead_s = 1.0;         ///< a start closer to the lane change than this: skipped [s]
  double margin_s = 4.0;           ///< kept after the human passes the taper's end [s]
  double duration_step_s = 5.0;    ///< durations round up to multiples of this (0: none) [s]
  double min_duration_s = 8.0;     ///< shorter scenarios are skipped [s]
  double neighbourhood_m = 150.0;  ///< target-lane vehicles counted within this distance [m]
  double density_window_m = 150.0; ///< density / mean speed: +- this around the human [m]
  double sample_period_s = 1.0;    ///< density / mean speed sampled this often [s]
};

/// Why a ramp track gave no scenario.
enum class SkipReason {
  kTakesExit,            ///< it leaves the ramp into an exit (offramp) lanelet, or ends on one
  kNeverLeavesRamp,      ///< no lane change out of the ramp while the track lasts
  kCutOffByRecording,    ///< the recording (or the track) ends before the merge is complete
  kStartsMidLaneChange,  ///< its track starts less than min_lead_s before the lane change
  kTooShort,             ///< the scenario would be shorter than min_duration_s
  kTargetNotOnMap,       ///< the lane-change lanelet is not on any lane of the map
};
inline constexpr int kNumSkipReasons = 6;
const char* ToString(SkipReason reason);

/// One mined merge: the scenario's fields and its features (index.csv columns, see IndexColumns).
struct MergeRecord {
  int recording_id = -1;
  int location_id = -1;
  int ego_track_id = -1;
  std::string ego_class;             ///< tracksMeta class of the human ("car", "truck", ...)
  int start_frame = 0;
  int end_frame = 0;
  double duration_s = 0.0;
  std::int64_t target_lanelet_id = -1;  ///< the lanelet entered at the lane change
  int lane_change_frame = 0;
  double ego_speed_mps = 0.0;        ///< the human's speed at the start frame
  double human_merge_time_s = 0.0;   ///< lane change frame - start frame [s]
  // Gaps at the lane change, bumper to bumper along the target lane; nullopt: no vehicle there.
  std::optional<double> front_gap_m, front_gap_s, rear_gap_m, rear_gap_s;
  int leader_track_id = -1;          ///< target-lane vehicle ahead at the lane change, or -1
  int follower_track_id = -1;        ///< target-lane vehicle behind at the lane change, or -1
  bool truck_bounds_gap = false;     ///< the leader or the follower is a truck, bus or trailer
  int target_lane_vehicles = 0;      ///< within neighbourhood_m of the human at the start frame
  std::optional<double> target_lane_mean_speed_mps;  ///< over the samples; nullopt if none
  double density_veh_per_km = 0.0;   ///< mean over the samples of the window's vehicle count
  double accel_lane_parallel_m = 0.0;  ///< acceleration lane before its taper [m]
  double accel_left_at_merge_m = 0.0;  ///< parallel part left at the lane change (<0: in taper)
  double lane_left_at_merge_m = 0.0;   ///< merge lane left at the lane change [m]

  /// "r<recording>_t<track>", e.g. r07_t1234: unique within a dataset.
  std::string ScenarioName() const;
};

/// What mining one recording found.
struct RecordingMergeResult {
  std::vector<MergeRecord> merges;   ///< in track order
  int ramp_tracks = 0;               ///< tracks that start on a ramp lanelet
  std::map<SkipReason, int> skipped;
  /// Per skipped track: (track id, reason), in track order.
  std::vector<std::pair<int, SkipReason>> skipped_tracks;
};

/// The map's roads, with what the miner derives from them once per map.
class MinerMap {
 public:
  explicit MinerMap(LoadedRoad loaded);
  const Lanelet2Map& map() const { return loaded_.map; }
  const Road& road() const { return loaded_.road; }
  bool IsRamp(std::int64_t lanelet_id) const;
  bool IsOfframp(std::int64_t lanelet_id) const;
  /// Lane index of a lanelet, or -1.
  int LaneOf(std::int64_t lanelet_id) const;

 private:
  LoadedRoad loaded_;
  std::map<std::int64_t, bool> ramp_;
  std::map<std::int64_t, int> lane_of_;
};

/// Mines one loaded recording on its map.
RecordingMergeResult MineRecording(const Recording& recording, const MinerMap& map,
                                   const MinerParams& params = MinerParams());

/// The tracks.csv columns MineRecording reads (ReadRecording's column selection).
std::vector<std::string> MinerColumns();

/// A dataset folder's recordings (ids of data/XX_tracks.csv), ascending.
std::vector<int> DatasetRecordingIds(const std::filesystem::path& dataset_root);

/// Mining a whole dataset: one recording at a time, maps loaded once per location and origin.
class DatasetMiner {
 public:
  DatasetMiner(std::filesystem::path dataset_root, MinerParams params);
  /// Reads and mines one recording (only the columns the miner needs).
  RecordingMergeResult Mine(int recording_id);

 private:
  const MinerMap& MapFor(const DatasetRecording& located);
  std::filesystem::path root_;
  MinerParams params_;
  std::map<std::string, std::unique_ptr<MinerMap>> maps_;
};

/// index.csv's columns, in order.
const std::vector<std::string>& IndexColumns();
/// One index.csv row (no newline) for a merge whose YAML is `file` (relative to the index).
std::string IndexRow(const MergeRecord& merge, const std::string& file);

/// The scenario YAML of a merge (merge::ScenarioSpec's fields), preceded by comment lines with
/// its features; `dataset_dir` as written (relative to the YAML's folder, or absolute).
std::string MergeScenarioYaml(const MergeRecord& merge, const std::string& name,
                              const std::string& description, const std::string& dataset_dir);

}  // namespace merge::mining
