#include "simulation/simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>

#include "models/collision.h"
#include "models/vehicle_models.h"
#include "recordings/lanelet2/road_builder.h"
#include "simulation/recorded_locations.h"

namespace merge {

const char* ToString(TerminationReason reason) {
  switch (reason) {
    case TerminationReason::kDuration: return "duration";
    case TerminationReason::kCollision: return "collision";
    case TerminationReason::kOffRoad: return "off_road";
    case TerminationReason::kPlannerError: return "planner_error";
    case TerminationReason::kLeftMap: return "left_map";
  }
  return "unknown";
}

class LoadedScenarioBuilder {
 public:
  static std::shared_ptr<LoadedScenario> Build(const ScenarioSpec& spec, RecordingCache* cache,
                                               bool calibrate);
};

namespace {

// splitmix64: decorrelates nearby seeds.
std::uint64_t Mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

double Clamp(double value, double lo, double hi) { return std::min(hi, std::max(lo, value)); }

}  // namespace

// Below this speed the ego stands (nuPlan's stopped_speed_threshold, 5e-2 m/s): a vehicle that
// touches a standing ego did so by its own motion.
constexpr double kStoppedEgoSpeedMps = 0.05;

// nuPlan-style at-fault classification from the relative geometry at first contact: the ego is at
// fault when the other vehicle is ahead of it (ego front into the other's rear), or when the
// contact is lateral while the ego is changing lanes (steering out of its lane); it is not at
// fault when it stands (nuPlan's STOPPED_EGO_COLLISION), when a vehicle runs into it from behind,
// or side-swipes a lane-keeping ego.
CollisionEvent ClassifyCollision(double t, const AgentSample& other, const EgoSample& ego) {
  CollisionEvent event;
  event.t = t;
  event.track_id = other.track_id;
  event.other_replayed = !other.reactive;
  event.ego_speed_mps = ego.v;
  if (std::abs(ego.v) < kStoppedEgoSpeedMps) {
    event.kind = "stopped_ego";
    event.at_fault = false;
    return event;
  }
  const Vec2 forward(std::cos(ego.heading), std::sin(ego.heading));
  const Vec2 left(-forward.y(), forward.x());
  const Vec2 relative(other.x - ego.x, other.y - ego.y);
  const double along = relative.dot(forward);
  const double across = relative.dot(left);
  const double half_lengths = 0.5 * (ego.length + other.length);
  const bool ego_changing_lane = std::abs(ego.dtheta) > 1e-3;
  if (along > 0.5 * half_lengths && std::abs(across) < 0.5 * (ego.width + other.width)) {
    event.kind = "ego_front";
    event.at_fault = true;
  } else if (along < -0.5 * half_lengths && std::abs(across) < 0.5 * (ego.width + other.width)) {
    event.kind = "rear_end_by_other";
    event.at_fault = false;
  } else if (ego_changing_lane && (ego.dtheta > 0) == (across > 0)) {
    event.kind = "lateral_ego_lane_change";
    event.at_fault = true;
  } else {
    event.kind = "lateral_by_other";
    event.at_fault = false;
  }
  return event;
}

std::shared_ptr<LoadedScenario> LoadedScenarioBuilder::Build(const ScenarioSpec& spec,
                                                             RecordingCache* cache,
                                                             bool calibrate) {
  auto scenario = std::make_shared<LoadedScenario>();
  scenario->spec_ = spec;
  RecordingCache own;
  if (cache == nullptr) cache = &own;
  const std::shared_ptr<const Recording> recording = cache->Get(spec.dataset.files);
  const RecordingMeta& meta = recording->meta();
  scenario->frame_rate_ = meta.frame_rate;
  scenario->road_ =
      LoadRoad(spec.dataset.map.string(), meta.x_utm_origin, meta.y_utm_origin).road;
  const std::string where = spec.source_file.string();
  scenario->target_lane_ = TargetLane(spec, scenario->road_);
  const std::optional<TrackRow> ego_row =
      recording->StateAt(spec.ego_track_id, spec.start_frame);
  if (!ego_row) {
    throw std::runtime_error(fmt::format("{}: ego track {} has no row at start_frame {}", where,
                                         spec.ego_track_id, spec.start_frame));
  }
  const LaneOfLanelet lane_of = LanesOfLanelets(scenario->road_);
  int lane = -1;
  const LanePoint start = LocateOnRoad(scenario->road_, lane_of, *ego_row, &lane);
  const double speed = std::hypot(ego_row->x_velocity, ego_row->y_velocity);
  scenario->initial_ego_ = EgoState{start.p, start.d, speed, lane};
  scenario->start_lane_ = lane;
  scenario->ego_length_ = spec.ego.length;
  scenario->ego_width_ = spec.ego.width;

  // Replayed traffic is the same in every run: locate every other vehicle once per frame.
  const int frames = spec.end_frame - spec.start_frame + 1;
  scenario->replay_.resize(frames);
  scenario->recorded_ego_.resize(frames);
  const TrackColumns& rows = recording->rows();
  for (int k = 0; k < frames; ++k) {
    const int frame = spec.start_frame + k;
    for (const std::uint32_t index : recording->RowsAtFrame(frame)) {
      const TrackRow row = rows.Row(index);
      int agent_lane = -1;
      const LanePoint point = LocateOnRoad(scenario->road_, lane_of, row, &agent_lane);
      AgentSample sample;
      sample.track_id = row.track_id;
      sample.x = row.x_center;
      sample.y = row.y_center;
      sample.heading = row.heading;
      sample.vx = row.x_velocity;
      sample.vy = row.y_velocity;
      sample.ax = row.x_acceleration;
      sample.ay = row.y_acceleration;
      sample.length = row.length;
      sample.width = row.width;
      sample.lane = agent_lane;
      sample.p = point.p;
      sample.d = point.d;
      sample.lon_accel = row.lon_acceleration;
      if (row.track_id == spec.ego_track_id) {
        scenario->recorded_ego_[k] = LoadedScenario::RecordedEgo{true, EgoState{point.p, point.d,
                                     std::hypot(row.x_velocity, row.y_velocity), agent_lane},
                                     row.heading, row.x_center, row.y_center,
                                     row.lon_acceleration, sample};
        continue;
      }
      scenario->replay_[k].push_back(sample);
    }
  }
  // Mean recorded speed of every track, over its whole track.
  for (std::size_t t = 0; t < recording->tracks().size(); ++t) {
    const RowRange range = recording->TrackRows(static_cast<int>(t));
    if (range.size() == 0) continue;
    double sum = 0.0;
    for (std::size_t r = range.begin; r < range.end; ++r) {
      sum += std::hypot(rows.x_velocity[r], rows.y_velocity[r]);
    }
    scenario->track_mean_speed_[recording->tracks()[t].track_id] =
        sum / static_cast<double>(range.size());
  }
  std::set<std::pair<int, int>> overlapping;
  for (std::size_t k = 0; k < scenario->replay_.size(); ++k) {
    for (const auto& [a, b] : OverlappingRecordedPairs(scenario->replay_[k])) {
      if (overlapping.insert({a, b}).second) {
        scenario->recorded_overlaps_.push_back(
            {static_cast<double>(k) / scenario->frame_rate_, a, b});
      }
    }
  }
  if (calibrate) {
    scenario->calibration_ =
        cache->Calibration(spec.dataset.files, spec.dataset.map, scenario->road_);
  }
  return scenario;
}

std::shared_ptr<const LoadedScenario> LoadedScenario::Load(const ScenarioSpec& spec) {
  return LoadedScenarioBuilder::Build(spec, nullptr, false);
}

std::shared_ptr<const LoadedScenario> LoadedScenario::Load(const ScenarioSpec& spec,
                                                           RecordingCache* cache) {
  return LoadedScenarioBuilder::Build(spec, cache, false);
}

std::shared_ptr<const LoadedScenario> LoadedScenario::Load(const ScenarioSpec& spec,
                                                           RecordingCache* cache,
                                                           const TrafficSettings& traffic) {
  const bool calibrate = ApplyTrafficOverride(traffic, spec.traffic).NeedsCalibration();
  return LoadedScenarioBuilder::Build(spec, cache, calibrate);
}

std::shared_ptr<const Recording> RecordingCache::Get(const RecordingFiles& files) {
  if (recording_ == nullptr || files.tracks != tracks_) {
    recording_.reset();  // free the previous one before reading the next
    recording_ = std::make_shared<const Recording>(ReadRecording(files));
    tracks_ = files.tracks;
  }
  return recording_;
}

std::shared_ptr<const DriverCalibration> RecordingCache::Calibration(
    const RecordingFiles& files, const std::filesystem::path& map, const Road& road) {
  if (calibration_ == nullptr || files.tracks != calibrated_tracks_) {
    calibration_ = LoadOrCalibrateDrivers(files.tracks, map, *Get(files), road);
    calibrated_tracks_ = files.tracks;
  }
  return calibration_;
}

ClosedLoopSimulation::ClosedLoopSimulation(const LoadedScenario& scenario,
                                           const SimulationSettings& settings,
                                           std::uint64_t observation_seed)
    : scenario_(&scenario),
      settings_(settings),
      traffic_(ApplyTrafficOverride(settings.traffic, scenario.spec().traffic)),
      observation_seed_(observation_seed),
      dt_(scenario.frame_period()),
      frames_(static_cast<int>(scenario.replay().size())),
      length_(scenario.ego_length()),
      width_(scenario.ego_width()),
      with_ego_(!settings.ego_absent),
      ego_(scenario.initial_ego_state()) {
  const Road& road = scenario.road();
  trace_.scenario = scenario.spec().name;
  trace_.dt = dt_;
  trace_.target_lane = scenario.target_lane();
  trace_.start_lane = scenario.start_lane();
  trace_.start_lane_length = road.lane(scenario.start_lane()).length();
  trace_.v_des = settings.v_des;
  trace_.traffic = ToString(traffic_.mode);
  trace_.ego_present = with_ego_;
  if (!with_ego_) {
    trace_.ego.push_back(AbsentSample(0.0));
  } else if (settings.replay_recorded_ego) {
    trace_.ego.push_back(RecordedSample(0.0, scenario.recorded_ego()[0]));
  } else {
    trace_.ego.push_back(SampleOf(0.0, ego_, hold_));
  }
  if (traffic_.NeedsCalibration() && scenario.calibration() == nullptr) {
    throw std::invalid_argument(fmt::format(
        "{}: traffic {} with drivers: calibrated needs the recording's driver calibration; load "
        "the scenario with its traffic settings (LoadedScenario::Load(spec, cache, traffic)) or "
        "set drivers: drawn",
        scenario.spec().source_file.string(), ToString(traffic_.mode)));
  }
  if (traffic_.mode != TrafficMode::kReplay) {
    model_.emplace(road, dt_, traffic_, settings.traffic_seed, &scenario.track_mean_speed(),
                   scenario.calibration(), scenario.spec().start_frame);
    model_->Start(RecordedAt(0), with_ego_ ? &trace_.ego.back() : nullptr, &agents_,
                  RecordedHumanAt(0));
    trace_.others.push_back(agents_);
  } else {
    trace_.others.push_back(RecordedAt(0));
  }
  CheckTraffic(0.0);
  steps_per_call_ = std::max(1, static_cast<int>(std::lround(settings.control_period / dt_)));
  stop_station_.resize(static_cast<std::size_t>(road.num_lanes()));
  for (int lane = 0; lane < road.num_lanes(); ++lane) {
    stop_station_[static_cast<std::size_t>(lane)] =
        LaneStopStation(road, lane, width_, settings.lane_end_guard_params);
  }
  done_ = frames_ < 2;
}

EgoSample ClosedLoopSimulation::SampleOf(double t, const EgoState& state,
                                         const EgoControl& control) const {
  const VehiclePose pose = EgoGlobalPose(scenario_->road(), state, control.dtheta);
  return EgoSample{t, pose.position.x(), pose.position.y(), pose.heading, state.v, control.a,
                   control.dtheta, state.lane, state.p, state.d, length_, width_};
}

EgoSample ClosedLoopSimulation::RecordedSample(double t,
                                               const LoadedScenario::RecordedEgo& recorded) const {
  const double lane_heading =
      scenario_->road().lane(recorded.state.lane).HeadingAngle(recorded.state.p);
  const double dtheta = std::remainder(recorded.heading - lane_heading, 2.0 * M_PI);
  return EgoSample{t, recorded.x, recorded.y, recorded.heading, recorded.state.v,
                   recorded.lon_acceleration, dtheta, recorded.state.lane, recorded.state.p,
                   recorded.state.d, length_, width_};
}

EgoSample ClosedLoopSimulation::AbsentSample(double t) const {
  EgoSample sample;
  sample.t = t;
  sample.lane = -1;
  sample.length = length_;
  sample.width = width_;
  return sample;
}

// The recorded vehicles of frame k that make up the traffic (without an ego, the human's track
// too).
const std::vector<AgentSample>& ClosedLoopSimulation::RecordedAt(int k) {
  const LoadedScenario::RecordedEgo& human = scenario_->recorded_ego()[static_cast<std::size_t>(k)];
  if (with_ego_ || !human.present) return scenario_->replay()[static_cast<std::size_t>(k)];
  recorded_buffer_ = scenario_->replay()[static_cast<std::size_t>(k)];
  recorded_buffer_.push_back(human.agent);
  std::sort(recorded_buffer_.begin(), recorded_buffer_.end(),
            [](const AgentSample& a, const AgentSample& b) { return a.track_id < b.track_id; });
  return recorded_buffer_;
}

const AgentSample* ClosedLoopSimulation::RecordedHumanAt(int k) const {
  if (!with_ego_) return nullptr;
  const LoadedScenario::RecordedEgo& human = scenario_->recorded_ego()[static_cast<std::size_t>(k)];
  return human.present ? &human.agent : nullptr;
}

void ClosedLoopSimulation::CheckTraffic(double t) {
  // The recording's own overlaps up to now (found once, at load).
  const std::vector<TrafficCollisionEvent>& recorded = scenario_->recorded_overlaps();
  while (recorded_overlaps_reported_ < recorded.size() &&
         recorded[recorded_overlaps_reported_].t <= t + 0.5 * dt_) {
    trace_.recorded_overlaps.push_back(recorded[recorded_overlaps_reported_++]);
  }
  if (!model_) return;  // replayed vehicles only: nothing but the recording's overlaps
  for (const auto& [a, b] : OverlappingTrafficPairs(trace_.others.back())) {
    if (colliding_pairs_.insert({a, b}).second) trace_.traffic_collisions.push_back({t, a, b});
  }
  trace_.traffic_drawn_drivers = model_->drawn_drivers();
  trace_.traffic_planned_changes = model_->planned_changes();
  trace_.traffic_abandoned_plans = model_->abandoned_plans();
  // Displacement from the record (both lists are sorted by track id).
  const std::vector<AgentSample>& record =
      scenario_->replay()[static_cast<std::size_t>(std::lround(t / dt_))];
  const std::vector<AgentSample>& simulated = trace_.others.back();
  double sum = 0.0;
  long count = 0;
  std::size_t r = 0;
  for (const AgentSample& s : simulated) {
    while (r < record.size() && record[r].track_id < s.track_id) ++r;
    if (r == record.size()) break;
    if (record[r].track_id != s.track_id) continue;
    sum += std::hypot(s.x - record[r].x, s.y - record[r].y);
    ++count;
  }
  const std::array<double, 3> horizon = {std::numeric_limits<double>::infinity(), 5.0, 10.0};
  for (int h = 0; h < 3; ++h) {
    if (t > horizon[h] + 0.5 * dt_) continue;
    trace_.displacement_sum[h] += sum;
    trace_.displacement_count[h] += count;
  }
}

bool ClosedLoopSimulation::AwaitsControl() const {
  return !done_ && with_ego_ && !settings_.replay_recorded_ego && k_ % steps_per_call_ == 0 &&
         applied_frame_ != k_;
}

Observation ClosedLoopSimulation::Observe() {
  if (!AwaitsControl())
    throw std::logic_error("ClosedLoopSimulation::Observe: no planning call now");
  return ObservationNow();
}

Observation ClosedLoopSimulation::ObservationNow() {
  const Road& road = scenario_->road();
  Observation observation;
  observation.time = time();
  const VehiclePose pose = EgoGlobalPose(road, ego_, hold_.dtheta);
  observation.ego = EgoObservation{ego_, pose.position, pose.heading, hold_.dtheta, hold_.a,
                                   length_, width_};
  observation.road = &road;
  observation.target_lane = scenario_->target_lane();
  observation.limits = settings_.limits;
  observation.control_period = steps_per_call_ * dt_;
  const double sigma_position = std::sqrt(settings_.noise.position_variance);
  const double sigma_velocity = std::sqrt(settings_.noise.velocity_variance);
  const double sigma_heading = std::sqrt(settings_.noise.heading_variance);
  for (const AgentSample& agent : trace_.others.back()) {
    const Vec2 position(agent.x, agent.y);
    if ((position - pose.position).norm() > settings_.sensing_range) continue;
    // The noise of vehicle i at frame k depends on (seed, frame, track) alone, so every planner
    // sees the same measurement of the same vehicle at the same time (paired runs).
    std::mt19937_64 rng(Mix(observation_seed_ ^ Mix(static_cast<std::uint64_t>(k_) << 20 ^
                                                    static_cast<std::uint64_t>(agent.track_id))));
    VehicleMeasurement m;
    m.track_id = agent.track_id;
    // One draw per statement: the order of evaluating function arguments is unspecified (g++
    // and clang differ), so Vec2(normal(rng), normal(rng)) would give each compiler different
    // noise. y is drawn before x, the order of the g++ builds that produced the published
    // results.
    const auto noise2 = [&](double sigma) {
      const double y = normal_(rng);
      const double x = normal_(rng);
      return Vec2(sigma * x, sigma * y);
    };
    m.position = position + noise2(sigma_position);
    m.velocity = Vec2(agent.vx, agent.vy) + noise2(sigma_velocity);
    Vec2 heading = Vec2(std::cos(agent.heading), std::sin(agent.heading)) + noise2(sigma_heading);
    m.heading = heading.norm() > 1e-9 ? Vec2(heading.normalized()) : Vec2(1.0, 0.0);
    m.width = agent.width;
    m.length = agent.length;
    observation.others.push_back(m);
  }
  return observation;
}

void ClosedLoopSimulation::Apply(const ControlDecision& decision) {
  if (!AwaitsControl()) throw std::logic_error("ClosedLoopSimulation::Apply: no planning call now");
  applied_frame_ = k_;
  PlanCall record = decision.record;
  record.t = time();
  if (record.status == PlanCallStatus::kError || !std::isfinite(decision.control.a) ||
      !std::isfinite(decision.control.dtheta)) {
    record.status = PlanCallStatus::kError;
    if (record.message.empty()) record.message = "non-finite control";
    trace_.plan_calls.push_back(record);
    trace_.termination = TerminationReason::kPlannerError;
    trace_.error_message = record.message;
    done_ = true;  // the control is never integrated
    return;
  }
  const EgoControl requested = decision.control;
  const VehicleLimits& limits = settings_.limits;
  hold_.a = Clamp(requested.a, limits.a_min, limits.a_max);
  hold_.dtheta = Clamp(requested.dtheta, -limits.dtheta_max, limits.dtheta_max);
  record.clamped = hold_.a != requested.a || hold_.dtheta != requested.dtheta;
  if (settings_.lane_end_guard) {
    const double guarded = GuardedAcceleration(
        scenario_->road(), ego_, hold_, steps_per_call_ * dt_,
        stop_station_[static_cast<std::size_t>(ego_.lane)], length_, limits,
        settings_.lane_end_guard_params);
    if (guarded < hold_.a) {
      hold_.a = guarded;
      record.safety_override = true;
    }
  }
  record.requested_a = requested.a;
  record.requested_dtheta = requested.dtheta;
  trace_.plan_calls.push_back(record);
}

void ClosedLoopSimulation::StepFrame() {
  if (done_) throw std::logic_error("ClosedLoopSimulation::StepFrame: the run has ended");
  if (AwaitsControl()) {
    throw std::logic_error("ClosedLoopSimulation::StepFrame: a planning call is due (Apply first)");
  }
  const Road& road = scenario_->road();
  const int k = k_;
  // The ego and the traffic move simultaneously: the traffic reacts to the ego of step k.
  const EgoSample ego_now = trace_.ego.back();
  const double t_next = (k + 1) * dt_;
  if (!with_ego_) {
    trace_.ego.push_back(AbsentSample(t_next));
  } else if (settings_.replay_recorded_ego) {
    const LoadedScenario::RecordedEgo& recorded =
        scenario_->recorded_ego()[static_cast<std::size_t>(k + 1)];
    if (!recorded.present) {  // the recorded track ends: the run ends at its last frame
      done_ = true;
      return;
    }
    trace_.ego.push_back(RecordedSample(t_next, recorded));
    ego_ = recorded.state;
  } else {
    ego_ = StepEgo(road, ego_, hold_, dt_);
    trace_.ego.push_back(SampleOf(t_next, ego_, hold_));
  }
  if (model_) {
    model_->Step(RecordedAt(k + 1), with_ego_ ? &ego_now : nullptr, &agents_, RecordedHumanAt(k));
    trace_.traffic_guard_interventions = model_->guard_interventions();
    trace_.others.push_back(agents_);
  } else {
    trace_.others.push_back(RecordedAt(k + 1));
  }
  CheckTraffic(t_next);
  k_ = k + 1;
  if (k_ + 1 >= frames_) done_ = true;
  if (!with_ego_) return;

  const EgoSample& now = trace_.ego.back();
  const OrientedBox ego_box{Vec2(now.x, now.y), now.heading, length_, width_};
  for (const AgentSample& agent : trace_.others.back()) {
    const OrientedBox box{Vec2(agent.x, agent.y), agent.heading, agent.length, agent.width};
    if (BoxesOverlap(ego_box, box))
      trace_.collisions.push_back(ClassifyCollision(t_next, agent, now));
  }
  if (!trace_.collisions.empty()) {
    trace_.termination = TerminationReason::kCollision;
    if (settings_.stop_at_collision) {
      done_ = true;
      return;
    }
  }
  const bool out_of_lane_end = road.attributes(ego_.lane).ends &&
                               ego_.p >= road.lane(ego_.lane).length() - 1e-6;
  if (out_of_lane_end && LaneEndsAtMapEdge(road, ego_.lane)) {
    if (trace_.termination == TerminationReason::kDuration) {
      trace_.termination = TerminationReason::kLeftMap;
    }
    done_ = true;
    return;
  }
  if (out_of_lane_end ||
      CheckRoadBounds(road, ego_, now.dtheta, length_, width_) != RoadBound::kInside) {
    if (trace_.termination == TerminationReason::kDuration) {
      trace_.termination = TerminationReason::kOffRoad;
    }
    if (settings_.stop_off_road) done_ = true;
  }
}

void ClosedLoopSimulation::AdvanceToNextCall() {
  while (!done_ && !AwaitsControl()) StepFrame();
}

SimulationTrace RunClosedLoop(const LoadedScenario& scenario, const SimulationSettings& settings,
                              const Controller& controller, std::uint64_t observation_seed) {
  ClosedLoopSimulation simulation(scenario, settings, observation_seed);
  while (!simulation.done()) {
    if (simulation.AwaitsControl()) {
      simulation.Apply(controller(simulation.Observe()));
    } else {
      simulation.StepFrame();
    }
  }
  return simulation.TakeTrace();
}

}  // namespace merge
