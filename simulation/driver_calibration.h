#pragma once
// Drivers calibrated to their own recording (issue 33). Reactive traffic whose drivers are drawn
// from population distributions does not reproduce the recording it starts from: a leader that
// drives a little slower than it did in the recording makes the recorded vehicle behind it run
// into it. Here every recorded vehicle gets its own car-following parameters, fitted to its
// recorded trajectory against its recorded leaders, and its recorded lane changes as a plan.
//
// The fit, per track (Punzo & Montanino 2016: calibrate on spacing, not speed): the vehicle is
// simulated from its first recorded state with IDM (models/idm.h, clipped desired gap, delta 4)
// behind its recorded leaders -- the nearest vehicle ahead in each lane it is a member of, as the
// reactive model sees lanes (centre lane, and a neighbour lane its rectangle reaches into by more
// than kCalibrationLaneOverlap) and, on a lane that ends, a stopped obstacle at its merge deadline
// (traffic_lanes.h) -- with the model's kinematics (StepNonEgo's, no reversing) and a
// reaction delay: the acceleration applied at step k is the one perceived at step k - delay,
// unless the present one asks for an emergency braking (below kEmergencyDecel). The simulated gap
// to a leader is its recorded gap minus how far the simulated vehicle is ahead of its record, so
// that the residual -- the simulated minus the recorded distance travelled, every frame -- is the
// spacing error wherever there is a leader (and the position error on a free road). The
// simulation restarts from the recorded state every segment_s (multiple shooting: a driver's
// response is fitted, not the drift of its fluctuations over a minute of stop-and-go). Parameters
// (v_des, tau, d_min, a_max, b) by bounded Levenberg-Marquardt (Ceres, automatic derivatives)
// with a weak prior towards typical values (Treiber & Kesting), so that what the trajectory does
// not determine (the headway of a vehicle that never follows anyone) stays typical; the delay by
// evaluation on a grid with the parameters fitted at the grid's middle value, then a second fit
// at the best delay.
//
// Reported per vehicle: the parameters, the position RMSE [m] and the relative spacing error
// sqrt(sum (s_sim - s_rec)^2 / sum s_rec^2) over the frames with a leader (Kesting & Treiber 2008
// report 11-29 % on real car-following data). A track too short or too erratic to fit keeps the
// drawn driver (its status says why); never an exception.
//
// Lane changes: where the lane of a track's centre changes to a neighbour lane (and stays there
// for at least a second), one RecordedLaneChange: from and to lane, the duration from the peak
// lateral speed (a minimum-jerk change over a distance D peaks at 1.875 D / T) and the start
// half that duration before the crossing.
//
// The fit is a pure function of the recording and the road; LoadOrCalibrateDrivers keeps it in a
// CSV file per recording (calibration/<prefix>_<key>.csv beside the dataset's data folder, keyed
// by a hash of the tracks file, the map and kCalibrationVersion), which is also the per-vehicle
// report.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "models/idm.h"
#include "models/road.h"
#include "recordings/recording.h"

namespace merge {

/// Changes whenever the fit changes what it produces (the cache key includes it).
inline constexpr int kCalibrationVersion = 3;
/// A rectangle reaching this far into a neighbour lane makes the vehicle a member of it [m] (the
/// reactive model's default lane_overlap).
inline constexpr double kCalibrationLaneOverlap = 0.3;
/// A perceived acceleration below this overrides the delayed one [m/s^2].
inline constexpr double kEmergencyDecel = -3.0;
/// The physical braking limit of the fitted model [m/s^2] (TrafficSettings::max_decel's default).
inline constexpr double kCalibrationMaxDecel = 8.0;
/// Where a lane is too narrow to drive on (TrafficSettings::usable_lane_width's default) [m].
inline constexpr double kCalibrationUsableLaneWidth = 2.3;

/// A lane change of a recorded vehicle, as its calibrated driver's plan.
struct RecordedLaneChange {
  int start_frame = 0;  ///< recording frame at which the lateral motion begins
  int cross_frame = 0;  ///< recording frame at which its centre enters the new lane
  int from_lane = -1;   ///< lane index on the road
  int to_lane = -1;
  double duration = 4.5;  ///< [s]
};

enum class CalibrationStatus {
  kFitted,    ///< the fit is used
  kTooShort,  ///< fewer than min_duration_s on the road: keeps the drawn driver
  kErratic,   ///< impossible jumps in position or speed: keeps the drawn driver
  kOffRoad,   ///< mostly off every lane: keeps the drawn driver
};
/// "fitted", "too_short", "erratic", "off_road".
const char* ToString(CalibrationStatus status);

/// One recorded vehicle's calibration.
struct CalibratedDriver {
  int track_id = -1;
  CalibrationStatus status = CalibrationStatus::kFitted;
  IdmParams idm;                ///< the fit (delta 4, clipped desired gap); valid when fitted
  double reaction_delay = 0.0;  ///< [s]
  int frames = 0;               ///< frames of the track that were fitted
  double leader_share = 0.0;    ///< share of them with a leader [-]
  double position_rmse = 0.0;   ///< [m]
  double spacing_error = 0.0;   ///< relative, over the frames with a leader (0 if none)
  std::vector<RecordedLaneChange> lane_changes;
  /// The recorded acceleration minus the fitted model's on the recorded states, per frame from
  /// first_frame [m/s^2]: what the driver did that IDM does not explain (its own fluctuations,
  /// its reactions to what the model does not see). drivers: calibrated adds it to the model's
  /// acceleration, so that a vehicle in the recorded situation drives as recorded and responds
  /// to a different situation by IDM's difference (drivers: fitted leaves it out).
  int first_frame = 0;
  std::vector<float> residual;
  double ResidualAt(int frame) const {
    const long k = static_cast<long>(frame) - first_frame;
    return k >= 0 && k < static_cast<long>(residual.size()) ? residual[k] : 0.0;
  }
  bool fitted() const { return status == CalibrationStatus::kFitted; }
};

/// The calibration of one recording: every track's driver, sorted by track id.
struct DriverCalibration {
  std::string key;  ///< hex hash of the inputs (tracks file, map, version)
  int recording_id = -1;
  std::vector<CalibratedDriver> drivers;
  /// The driver of a track, nullptr if it is not in the recording.
  const CalibratedDriver* Find(int track_id) const;
  int num_fitted() const;
};

/// What the fit is allowed to do; the defaults are the ones the cache is made with.
struct CalibrationSettings {
  double min_duration_s = 3.0;  ///< shorter tracks keep the drawn driver [s]
  /// A frame-to-frame speed change beyond this, or a position jump beyond the speed's reach plus
  /// 1 m, marks the track erratic [m/s^2].
  double max_abs_accel = 15.0;
  std::vector<double> reaction_delays_s = {0.0, 0.2, 0.4, 0.6, 0.8, 1.0};
  int max_iterations = 25;
  /// Residuals every this many frames (the simulation runs every frame).
  int residual_stride = 2;
  /// The fit's simulation restarts from the record this often (multiple shooting) [s].
  double segment_s = 10.0;
};

/// Fits every track of `recording` on `road` (the recording's map). Pure: the same inputs give
/// the same calibration (single-threaded, deterministic).
DriverCalibration CalibrateDrivers(const Recording& recording, const Road& road,
                                   const CalibrationSettings& settings = {});

/// The per-vehicle report / cache file: one row per track (recording_id, track_id, status, the
/// parameters in SI units, the errors, the lane changes as "from>to@start_frame+duration;...").
void WriteCalibrationCsv(const DriverCalibration& calibration, const std::filesystem::path& file);
/// Several recordings' calibrations in one file (the results folder's calibration.csv).
void WriteCalibrationCsv(const std::vector<const DriverCalibration*>& calibrations,
                         const std::filesystem::path& file);
/// Reads WriteCalibrationCsv's file; throws std::runtime_error naming the file and line.
DriverCalibration ReadCalibrationCsv(const std::filesystem::path& file);

/// The key of a recording's calibration: a hash of its tracks file's bytes, the map file's bytes
/// and kCalibrationVersion (hex). Throws std::runtime_error if a file cannot be read.
std::string CalibrationKey(const std::filesystem::path& tracks_file,
                           const std::filesystem::path& map_file);

/// The calibration of a recording from its cache file (<tracks' folder>/../calibration/
/// <prefix>_<key>.csv) if present, else fitted and written there (atomically; a folder that
/// cannot be written only costs the cache). `recording` and `road` are those of the files.
std::shared_ptr<const DriverCalibration> LoadOrCalibrateDrivers(
    const std::filesystem::path& tracks_file, const std::filesystem::path& map_file,
    const Recording& recording, const Road& road);

}  // namespace merge
