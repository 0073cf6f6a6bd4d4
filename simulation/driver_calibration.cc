// The per-vehicle fit of the calibrated drivers (driver_calibration.h): the recording located on
// the road, the recorded leaders of every vehicle, the car-following fit with Ceres and the
// recorded lane changes. The cache file is driver_calibration_io.cc.
#include "simulation/driver_calibration.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "simulation/recorded_locations.h"
#include "simulation/traffic_lanes.h"

namespace merge {

const char* ToString(CalibrationStatus status) {
  switch (status) {
    case CalibrationStatus::kFitted:
      return "fitted";
    case CalibrationStatus::kTooShort:
      return "too_short";
    case CalibrationStatus::kErratic:
      return "erratic";
    case CalibrationStatus::kOffRoad:
      return "off_road";
  }
  return "unknown";
}

const CalibratedDriver* DriverCalibration::Find(int track_id) const {
  const auto it =
      std::lower_bound(drivers.begin(), drivers.end(), track_id,
                       [](const CalibratedDriver& driver, int id) { return driver.track_id < id; });
  return it != drivers.end() && it->track_id == track_id ? &*it : nullptr;
}

int DriverCalibration::num_fitted() const {
  return static_cast<int>(std::count_if(drivers.begin(), drivers.end(),
                                        [](const CalibratedDriver& d) { return d.fitted(); }));
}

namespace {

constexpr int kParameters = 5;  // v_des, tau, d_min, a_max, b
// Typical values and spreads of the prior (Treiber & Kesting, "Traffic Flow Dynamics", ch. 11).
constexpr std::array<double, kParameters> kPriorSpread = {10.0, 0.8, 1.5, 1.0, 1.5};
constexpr std::array<double, kParameters> kLower = {3.0, 0.2, 0.3, 0.2, 0.3};
constexpr std::array<double, kParameters> kUpper = {60.0, 4.0, 8.0, 5.0, 6.0};
// Leaders further than this do not count in the relative spacing error (a free road).
constexpr double kSpacingErrorRange = 100.0;  // [m]
// A recorded vehicle further than this outside every lane is off the road at that frame.
constexpr double kOffLaneMargin = 1.5;  // [m]
// A lane change counts when the new lane is kept at least this long (else it is jitter).
constexpr double kMinLaneHold = 1.0;  // [s]

// A recorded leader of a vehicle at one frame.
struct Lead {
  double gap = 0.0;  // bumper to bumper [m]
  double v = 0.0;    // [m/s]
};

// What the fit of one track needs, frame by frame from its first row.
struct TrackSeries {
  double dt = 0.04;
  std::vector<double> x;  // recorded distance travelled [m]
  std::vector<double> v;  // recorded speed [m/s]
  std::vector<std::array<Lead, 3>> leads;
  std::vector<int> num_leads;
  int stride = 2;
  int segment = 0;  // frames per shooting segment (0: one)
};

struct Prior {
  std::array<double, kParameters> mean{};
};

// IDM with the clipped desired gap (models/idm.h), for doubles and Jets alike.
template <typename T>
T IdmAccel(const T& v, const T& v_lead, const T& gap, const T* theta) {
  using std::sqrt;
  const T& v_des = theta[0];
  const T& tau = theta[1];
  const T& d_min = theta[2];
  const T& a_max = theta[3];
  const T& b = theta[4];
  const T r = v / v_des;
  const T free_term = (r * r) * (r * r);
  T dynamic = v * tau + v * (v - v_lead) / (T(2.0) * sqrt(a_max * b));
  if (dynamic < T(0.0)) dynamic = T(0.0);
  T effective_gap = gap;
  if (effective_gap < T(1e-3)) effective_gap = T(1e-3);
  const T ratio = (d_min + dynamic) / effective_gap;
  return a_max * (T(1.0) - free_term - ratio * ratio);
}

template <typename T>
T FreeAccel(const T& v, const T* theta) {
  const T r = v / theta[0];
  return theta[3] * (T(1.0) - (r * r) * (r * r));
}

// Simulates the vehicle behind its recorded leaders with `delay` frames of reaction delay; writes
// the simulated minus the recorded distance travelled at every `stride`-th frame into residuals
// (when non-null) and at every frame into *error (when non-null).
template <typename T>
void Simulate(const T* theta, int delay, const TrackSeries& s, T* residuals,
              std::vector<double>* error) {
  const std::size_t n = s.x.size();
  std::vector<T> perceived(n);
  T x(0.0);
  T v(s.v[0]);
  const double dt = s.dt;
  int r = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (s.segment > 0 && k > 0 && k % static_cast<std::size_t>(s.segment) == 0) {
      // Multiple shooting: each segment starts from the recorded state, so that an early error
      // does not decide the rest (a smoother cost, and the fit a driver's response, not the
      // long-run drift of its noise).
      x = T(s.x[k]);
      v = T(s.v[k]);
    }
    const T ahead = x - T(s.x[k]);  // how far the simulated vehicle is ahead of its record
    if (k % static_cast<std::size_t>(s.stride) == 0 && residuals != nullptr) residuals[r++] = ahead;
    if (error != nullptr) {
      if constexpr (std::is_same_v<T, double>) (*error)[k] = ahead;
    }
    if (k + 1 == n) break;
    T a = FreeAccel(v, theta);
    for (int j = 0; j < s.num_leads[k]; ++j) {
      const Lead& lead = s.leads[k][j];
      const T term = IdmAccel(v, T(lead.v), T(lead.gap) - ahead, theta);
      if (term < a) a = term;
    }
    perceived[k] = a;
    T applied = perceived[k >= static_cast<std::size_t>(delay) ? k - delay : 0];
    if (a < T(kEmergencyDecel) && a < applied) applied = a;
    if (applied < T(-kCalibrationMaxDecel)) applied = T(-kCalibrationMaxDecel);
    if (applied > theta[3]) applied = theta[3];
    // The reactive model's kinematics (no reversing: a stop within the step).
    if (applied < T(0.0) && v + applied * dt < T(0.0)) {
      x += T(0.5) * v * v / -applied;
      v = T(0.0);
    } else {
      x += v * dt + T(0.5) * applied * (dt * dt);
      v += applied * dt;
    }
  }
}

int NumResiduals(const TrackSeries& s) {
  return static_cast<int>((s.x.size() + static_cast<std::size_t>(s.stride) - 1) /
                          static_cast<std::size_t>(s.stride));
}

struct TrajectoryCost {
  const TrackSeries* series;
  int delay;
  const Prior* prior;
  template <typename T>
  bool operator()(const T* theta, T* residuals) const {
    Simulate(theta, delay, *series, residuals, nullptr);
    T* prior_residuals = residuals + NumResiduals(*series);
    for (int i = 0; i < kParameters; ++i) {
      prior_residuals[i] = (theta[i] - T(prior->mean[i])) / T(kPriorSpread[i]);
    }
    return true;
  }
};

double Cost(const std::array<double, kParameters>& theta, int delay, const TrackSeries& s,
            const Prior& prior) {
  std::vector<double> residuals(static_cast<std::size_t>(NumResiduals(s) + kParameters));
  TrajectoryCost{&s, delay, &prior}(theta.data(), residuals.data());
  double sum = 0.0;
  for (const double r : residuals) sum += r * r;
  return sum;
}

std::array<double, kParameters> Fit(std::array<double, kParameters> theta, int delay,
                                    const TrackSeries& s, const Prior& prior, int max_iterations) {
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  auto* functor = new TrajectoryCost{&s, delay, &prior};
  auto* cost = new ceres::AutoDiffCostFunction<TrajectoryCost, ceres::DYNAMIC, kParameters>(
      functor, NumResiduals(s) + kParameters);
  problem.AddResidualBlock(cost, nullptr, theta.data());
  for (int i = 0; i < kParameters; ++i) {
    problem.SetParameterLowerBound(theta.data(), i, kLower[i]);
    problem.SetParameterUpperBound(theta.data(), i, kUpper[i]);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.function_tolerance = 1e-7;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  return theta;
}

// A row located on the road.
struct Located {
  int lane = -1;
  double p = 0.0, d = 0.0;
  double v = 0.0;      // speed [m/s]
  double v_lat = 0.0;  // lateral speed in its lane, left positive [m/s]
  bool on_lane = false;
};

// One lane member at a frame.
struct Member {
  double p = 0.0;
  double length = 0.0;
  double v = 0.0;
  std::size_t row = 0;
};

// The recorded leaders of every row: per frame, the members of each lane sorted by p.
void FindLeaders(const Recording& recording, const Road& road, const std::vector<Located>& located,
                 const std::vector<int>& changing_to, std::vector<std::array<Lead, 3>>* leads,
                 std::vector<int>* num_leads) {
  const TrackColumns& rows = recording.rows();
  leads->assign(rows.size(), {});
  num_leads->assign(rows.size(), 0);
  std::vector<std::vector<Member>> lanes(static_cast<std::size_t>(road.num_lanes()));
  for (int frame = recording.first_frame(); frame <= recording.last_frame(); ++frame) {
    for (auto& lane : lanes) lane.clear();
    for (const std::uint32_t row : recording.RowsAtFrame(frame)) {
      const Located& at = located[row];
      if (at.lane < 0 || !at.on_lane) continue;
      const double length = rows.length[row];
      lanes[at.lane].push_back({at.p, length, at.v, row});
      const double half_width = 0.5 * road.lane(at.lane).WidthFast(at.p);
      const double reach = std::abs(at.d) + 0.5 * rows.width[row];
      const int target = changing_to[row];
      if (target >= 0 && target != at.lane) {
        // Changing lanes: a member of the target lane from the change's start, as the model's
        // drivers are (its follower there attends to it from then on).
        const LanePoint mapped = road.MapToLane(at.lane, at.p, at.d, target);
        lanes[target].push_back({mapped.p, length, at.v, row});
      } else if (reach > half_width + kCalibrationLaneOverlap) {
        const Side side = at.d > 0.0 ? Side::kLeft : Side::kRight;
        const std::optional<int> neighbour = road.NeighborAt(at.lane, side, at.p);
        if (neighbour) {
          const LanePoint mapped = road.MapToLane(at.lane, at.p, at.d, *neighbour);
          lanes[*neighbour].push_back({mapped.p, length, at.v, row});
        }
      }
    }
    for (auto& lane : lanes) {
      std::sort(lane.begin(), lane.end(), [](const Member& a, const Member& b) {
        return a.p != b.p ? a.p < b.p : a.row < b.row;
      });
      for (std::size_t i = 0; i + 1 < lane.size(); ++i) {
        const Member& self = lane[i];
        const Member& ahead = lane[i + 1];
        int& count = (*num_leads)[self.row];
        if (count >= 2 || ahead.row == self.row) continue;  // the third slot: a lane's end
        (*leads)[self.row][count++] =
            Lead{ahead.p - self.p - 0.5 * (ahead.length + self.length), ahead.v};
      }
    }
  }
}

// The recorded lane changes of the rows [begin, end) of one track.
std::vector<RecordedLaneChange> LaneChanges(const Recording& recording, const Road& road,
                                            const std::vector<Located>& located, std::size_t begin,
                                            std::size_t end) {
  std::vector<RecordedLaneChange> changes;
  const TrackColumns& rows = recording.rows();
  const double dt = 1.0 / recording.meta().frame_rate;
  const std::size_t hold = static_cast<std::size_t>(std::lround(kMinLaneHold / dt));
  for (std::size_t r = begin + 1; r < end; ++r) {
    const Located& before = located[r - 1];
    const Located& now = located[r];
    if (before.lane < 0 || now.lane < 0 || before.lane == now.lane) continue;
    const std::optional<int> left = road.NeighborAt(before.lane, Side::kLeft, before.p);
    const std::optional<int> right = road.NeighborAt(before.lane, Side::kRight, before.p);
    if (!(left == now.lane) && !(right == now.lane)) continue;
    // Kept for a second (or to the track's end): not a jitter across the line.
    bool kept = true;
    for (std::size_t q = r; q < std::min(end, r + hold); ++q)
      kept = kept && located[q].lane == now.lane;
    if (!kept) continue;
    const std::size_t window = static_cast<std::size_t>(std::lround(4.0 / dt));
    double peak = 0.0;
    for (std::size_t q = (r > begin + window ? r - window : begin); q < std::min(end, r + window);
         ++q) {
      peak = std::max(peak, std::abs(located[q].v_lat));
    }
    const double distance =
        0.5 * (road.lane(before.lane).WidthFast(before.p) + road.lane(now.lane).WidthFast(now.p));
    const double duration = peak > 0.2 ? std::clamp(1.875 * distance / peak, 2.0, 8.0) : 8.0;
    RecordedLaneChange change;
    change.cross_frame = rows.frame[r];
    change.start_frame = change.cross_frame - static_cast<int>(std::lround(0.5 * duration / dt));
    change.from_lane = before.lane;
    change.to_lane = now.lane;
    change.duration = duration;
    changes.push_back(change);
  }
  return changes;
}

CalibratedDriver CalibrateTrack(const Recording& recording, int track_index,
                                const std::vector<Located>& located,
                                const std::vector<std::array<Lead, 3>>& leads,
                                const std::vector<int>& num_leads,
                                std::vector<RecordedLaneChange> lane_changes,
                                const std::vector<LaneEnd>& lane_ends,
                                const CalibrationSettings& settings) {
  const TrackColumns& rows = recording.rows();
  const RowRange range = recording.TrackRows(track_index);
  const double dt = 1.0 / recording.meta().frame_rate;
  CalibratedDriver driver;
  driver.track_id = recording.tracks()[track_index].track_id;
  driver.frames = static_cast<int>(range.size());
  driver.lane_changes = std::move(lane_changes);
  if (static_cast<double>(range.size()) * dt < settings.min_duration_s || range.size() < 3) {
    driver.status = CalibrationStatus::kTooShort;
    return driver;
  }
  TrackSeries series;
  series.dt = dt;
  series.stride = settings.residual_stride;
  series.segment = static_cast<int>(std::lround(settings.segment_s / dt));
  std::size_t off_lane = 0;
  double x = 0.0;
  for (std::size_t r = range.begin; r < range.end; ++r) {
    const double v = located[r].v;
    if (!std::isfinite(v) || !std::isfinite(rows.x_center[r]) || !std::isfinite(rows.y_center[r])) {
      driver.status = CalibrationStatus::kErratic;
      return driver;
    }
    if (r > range.begin) {
      const double step = std::hypot(rows.x_center[r] - rows.x_center[r - 1],
                                     rows.y_center[r] - rows.y_center[r - 1]);
      const double dv = v - located[r - 1].v;
      const double reach = std::max(v, located[r - 1].v) * dt + 1.0;
      if (rows.frame[r] != rows.frame[r - 1] + 1 || step > reach ||
          std::abs(dv) > settings.max_abs_accel * dt) {
        driver.status = CalibrationStatus::kErratic;
        return driver;
      }
      x += step;
    }
    off_lane += located[r].on_lane ? 0 : 1;
    series.x.push_back(x);
    series.v.push_back(v);
    series.leads.push_back(leads[r]);
    series.num_leads.push_back(num_leads[r]);
    // On a lane that ends, the model's driver brakes for a stopped obstacle at its deadline
    // except while it changes out of it (from the change's start, when its reference lane is
    // the target).
    const Located& at = located[r];
    if (at.lane >= 0 && lane_ends[at.lane].dead_end) {
      bool changing = false;
      for (const RecordedLaneChange& c : driver.lane_changes) {
        changing = changing || (c.from_lane == at.lane && rows.frame[r] >= c.start_frame &&
                                rows.frame[r] < c.cross_frame);
      }
      if (!changing) {
        series.leads.back()[series.num_leads.back()++] =
            Lead{lane_ends[at.lane].deadline - at.p - 0.5 * rows.length[r], 0.0};
      }
    }
  }
  if (2 * off_lane > range.size()) {
    driver.status = CalibrationStatus::kOffRoad;
    return driver;
  }
  // The prior: typical parameters, the desired speed a little above the fastest recorded one.
  double v_max = 0.0;
  for (const double v : series.v) v_max = std::max(v_max, v);
  Prior prior;
  prior.mean = {std::clamp(1.1 * v_max, kLower[0] + 1.0, kUpper[0] - 1.0), 1.3, 2.0, 1.3, 2.0};

  const std::vector<double>& delays = settings.reaction_delays_s;
  std::vector<int> delay_frames;
  for (const double delay : delays)
    delay_frames.push_back(static_cast<int>(std::lround(delay / dt)));
  const int middle = delay_frames.empty() ? 0 : delay_frames[delay_frames.size() / 2];
  std::array<double, kParameters> theta =
      Fit(prior.mean, middle, series, prior, settings.max_iterations);
  int best_delay = middle;
  double best_cost = Cost(theta, middle, series, prior);
  for (const int delay : delay_frames) {
    if (delay == middle) continue;
    const double cost = Cost(theta, delay, series, prior);
    if (cost < best_cost) {
      best_cost = cost;
      best_delay = delay;
    }
  }
  if (best_delay != middle) {
    const std::array<double, kParameters> refit =
        Fit(theta, best_delay, series, prior, settings.max_iterations);
    if (Cost(refit, best_delay, series, prior) < best_cost) theta = refit;
  }

  driver.status = CalibrationStatus::kFitted;
  driver.idm.v_des = theta[0];
  driver.idm.tau = theta[1];
  driver.idm.d_min = theta[2];
  driver.idm.a_max = theta[3];
  driver.idm.a_min = -theta[4];
  driver.idm.delta = 4.0;
  driver.idm.clip_desired_gap = true;
  driver.reaction_delay = best_delay * dt;
  // What the fitted model does not explain of the record: the recorded acceleration minus the
  // model's on the recorded states (the simulation with the record's own position: no offset).
  {
    const std::size_t n = series.x.size();
    std::vector<double> perceived(n);
    driver.first_frame = rows.frame[range.begin];
    driver.residual.assign(n, 0.0f);
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const double v = series.v[k];
      double a = FreeAccel(v, theta.data());
      for (int j = 0; j < series.num_leads[k]; ++j) {
        a = std::min(a, IdmAccel(v, series.leads[k][j].v, series.leads[k][j].gap, theta.data()));
      }
      perceived[k] = a;
      double applied = perceived[k >= static_cast<std::size_t>(best_delay) ? k - best_delay : 0];
      if (a < kEmergencyDecel) applied = std::min(applied, a);
      applied = std::clamp(applied, -kCalibrationMaxDecel, theta[3]);
      driver.residual[k] = static_cast<float>((series.v[k + 1] - v) / dt - applied);
    }
  }
  std::vector<double> error(series.x.size());
  Simulate<double>(theta.data(), best_delay, series, nullptr, &error);
  double sum = 0.0, spacing_sum = 0.0, spacing_norm = 0.0;
  int with_leader = 0;
  for (std::size_t k = 0; k < error.size(); ++k) {
    sum += error[k] * error[k];
    if (series.num_leads[k] == 0) continue;
    ++with_leader;
    double gap = series.leads[k][0].gap;
    for (int j = 1; j < series.num_leads[k]; ++j) gap = std::min(gap, series.leads[k][j].gap);
    if (gap > kSpacingErrorRange || gap <= 0.0) continue;
    spacing_sum += error[k] * error[k];
    spacing_norm += gap * gap;
  }
  driver.position_rmse = std::sqrt(sum / static_cast<double>(error.size()));
  driver.spacing_error = spacing_norm > 0.0 ? std::sqrt(spacing_sum / spacing_norm) : 0.0;
  driver.leader_share = static_cast<double>(with_leader) / static_cast<double>(error.size());
  return driver;
}

}  // namespace

DriverCalibration CalibrateDrivers(const Recording& recording, const Road& road,
                                   const CalibrationSettings& settings) {
  DriverCalibration calibration;
  calibration.recording_id = recording.meta().recording_id;
  const TrackColumns& rows = recording.rows();
  const LaneOfLanelet lane_of = LanesOfLanelets(road);
  std::vector<Located> located(rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const TrackRow row = rows.Row(r);
    Located& at = located[r];
    const LanePoint point = LocateOnRoad(road, lane_of, row, &at.lane);
    at.p = point.p;
    at.d = point.d;
    at.v = std::hypot(row.x_velocity, row.y_velocity);
    if (at.lane < 0) continue;
    const Lane& lane = road.lane(at.lane);
    at.on_lane = std::abs(at.d) <= 0.5 * lane.WidthFast(at.p) + kOffLaneMargin;
    const Vec2 h = lane.HeadingFast(at.p);
    at.v_lat = -h.y() * row.x_velocity + h.x() * row.y_velocity;
  }
  const std::vector<LaneEnd> lane_ends = FindLaneEnds(road, kCalibrationUsableLaneWidth);
  // The recorded lane changes, and per row the lane a change under way heads for.
  std::vector<std::vector<RecordedLaneChange>> changes(recording.tracks().size());
  std::vector<int> changing_to(rows.size(), -1);
  for (int t = 0; t < static_cast<int>(recording.tracks().size()); ++t) {
    const RowRange range = recording.TrackRows(t);
    changes[t] = LaneChanges(recording, road, located, range.begin, range.end);
    for (std::size_t r = range.begin; r < range.end; ++r) {
      for (const RecordedLaneChange& c : changes[t]) {
        if (rows.frame[r] >= c.start_frame && rows.frame[r] < c.cross_frame) {
          changing_to[r] = c.to_lane;
        }
      }
    }
  }
  std::vector<std::array<Lead, 3>> leads;
  std::vector<int> num_leads;
  FindLeaders(recording, road, located, changing_to, &leads, &num_leads);
  for (int t = 0; t < static_cast<int>(recording.tracks().size()); ++t) {
    calibration.drivers.push_back(CalibrateTrack(recording, t, located, leads, num_leads,
                                                 std::move(changes[t]), lane_ends, settings));
  }
  std::sort(
      calibration.drivers.begin(), calibration.drivers.end(),
      [](const CalibratedDriver& a, const CalibratedDriver& b) { return a.track_id < b.track_id; });
  return calibration;
}

}  // namespace merge
