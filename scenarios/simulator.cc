#include "scenarios/simulator.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>

#include "models/collision.h"
#include "models/vehicle_models.h"
#include "scenarios/road_builder.h"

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
  static std::shared_ptr<LoadedScenario> Build(const ScenarioSpec& spec, RecordingCache* cache);
};

namespace {

// The lane and lane coordinates of a recorded vehicle: the lane of its first recorded lanelet if
// that lanelet is in the map (hinting the projection with lonLaneletPos), else the nearest lane.
LanePoint LocateOnRoad(const Road& road, const std::unordered_map<std::int64_t, int>& lane_of,
                       const TrackRow& row, int* lane) {
  const Vec2 xy(row.x_center, row.y_center);
  for (std::size_t i = 0; i < row.lanelet_id.size(); ++i) {
    const auto it = lane_of.find(row.lanelet_id[i]);
    if (it == lane_of.end()) continue;
    const Lane& candidate = road.lane(it->second);
    double hint = 0.0;
    for (const LaneletSpan& span : candidate.lanelets()) {
      if (span.lanelet_id == row.lanelet_id[i]) {
        hint = span.from_p + (i < row.lon_lanelet_pos.size() ? row.lon_lanelet_pos[i] : 0.0);
      }
    }
    *lane = it->second;
    return candidate.ProjectNear(xy, hint, 15.0);
  }
  return road.ProjectToNearestLane(xy, lane);
}

// splitmix64: decorrelates nearby seeds.
std::uint64_t Mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

double Clamp(double value, double lo, double hi) { return std::min(hi, std::max(lo, value)); }

// nuPlan-style at-fault classification from the relative geometry at first contact: the ego is at
// fault when the other vehicle is ahead of it (ego front into the other's rear), or when the
// contact is lateral while the ego is changing lanes (steering out of its lane); it is not at
// fault when a replayed vehicle runs into it from behind, or side-swipes a lane-keeping ego.
CollisionEvent Classify(double t, const AgentSample& other, const EgoSample& ego) {
  CollisionEvent event;
  event.t = t;
  event.track_id = other.track_id;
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

}  // namespace

std::shared_ptr<LoadedScenario> LoadedScenarioBuilder::Build(const ScenarioSpec& spec,
                                                             RecordingCache* cache) {
  auto scenario = std::make_shared<LoadedScenario>();
  scenario->spec_ = spec;
  RecordingCache own;
  const std::shared_ptr<const Recording> recording =
      (cache != nullptr ? cache : &own)->Get(spec.dataset.files);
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
  std::unordered_map<std::int64_t, int> lane_of;
  for (const Lane& lane : scenario->road_.lanes()) {
    for (const LaneletSpan& span : lane.lanelets()) lane_of[span.lanelet_id] = lane.index();
  }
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
  return scenario;
}

std::shared_ptr<const LoadedScenario> LoadedScenario::Load(const ScenarioSpec& spec) {
  return LoadedScenarioBuilder::Build(spec, nullptr);
}

std::shared_ptr<const LoadedScenario> LoadedScenario::Load(const ScenarioSpec& spec,
                                                           RecordingCache* cache) {
  return LoadedScenarioBuilder::Build(spec, cache);
}

std::shared_ptr<const Recording> RecordingCache::Get(const RecordingFiles& files) {
  if (recording_ == nullptr || files.tracks != tracks_) {
    recording_.reset();  // free the previous one before reading the next
    recording_ = std::make_shared<const Recording>(ReadRecording(files));
    tracks_ = files.tracks;
  }
  return recording_;
}

SimulationTrace RunClosedLoop(const LoadedScenario& scenario, const SimulationSettings& settings,
                              const Controller& controller, std::uint64_t observation_seed) {
  const Road& road = scenario.road();
  const double dt = scenario.frame_period();
  const int frames = static_cast<int>(scenario.replay().size());
  SimulationTrace trace;
  trace.scenario = scenario.spec().name;
  trace.dt = dt;
  trace.target_lane = scenario.target_lane();
  trace.start_lane = scenario.start_lane();
  trace.start_lane_length = road.lane(scenario.start_lane()).length();
  trace.v_des = settings.v_des;
  const TrafficSettings traffic = ApplyTrafficOverride(settings.traffic, scenario.spec().traffic);
  trace.traffic = ToString(traffic.mode);
  const bool with_ego = !settings.ego_absent;
  trace.ego_present = with_ego;

  EgoState ego = scenario.initial_ego_state();
  EgoControl hold;
  const double length = scenario.ego_length();
  const double width = scenario.ego_width();
  auto sample_of = [&](double t, const EgoState& state, const EgoControl& control) {
    const VehiclePose pose = EgoGlobalPose(road, state, control.dtheta);
    return EgoSample{t, pose.position.x(), pose.position.y(), pose.heading, state.v, control.a,
                     control.dtheta, state.lane, state.p, state.d, length, width};
  };
  auto recorded_sample = [&](double t, const LoadedScenario::RecordedEgo& recorded) {
    const double lane_heading = road.lane(recorded.state.lane).HeadingAngle(recorded.state.p);
    const double dtheta = std::remainder(recorded.heading - lane_heading, 2.0 * M_PI);
    return EgoSample{t, recorded.x, recorded.y, recorded.heading, recorded.state.v,
                     recorded.lon_acceleration, dtheta, recorded.state.lane, recorded.state.p,
                     recorded.state.d, length, width};
  };
  auto absent_sample = [&](double t) {
    EgoSample sample;
    sample.t = t;
    sample.lane = -1;
    sample.length = length;
    sample.width = width;
    return sample;
  };
  if (!with_ego) {
    trace.ego.push_back(absent_sample(0.0));
  } else if (settings.replay_recorded_ego) {
    trace.ego.push_back(recorded_sample(0.0, scenario.recorded_ego()[0]));
  } else {
    trace.ego.push_back(sample_of(0.0, ego, hold));
  }

  // The recorded vehicles of frame k that make up the traffic (without an ego, the human's
  // track too).
  std::vector<AgentSample> recorded_buffer;
  auto recorded_at = [&](int k) -> const std::vector<AgentSample>& {
    const LoadedScenario::RecordedEgo& human = scenario.recorded_ego()[k];
    if (with_ego || !human.present) return scenario.replay()[k];
    recorded_buffer = scenario.replay()[k];
    recorded_buffer.push_back(human.agent);
    std::sort(recorded_buffer.begin(), recorded_buffer.end(),
              [](const AgentSample& a, const AgentSample& b) { return a.track_id < b.track_id; });
    return recorded_buffer;
  };
  std::optional<TrafficModel> model;
  std::vector<AgentSample> agents;
  if (traffic.mode != TrafficMode::kReplay) {
    model.emplace(road, dt, traffic, settings.traffic_seed, &scenario.track_mean_speed());
    model->Start(recorded_at(0), with_ego ? &trace.ego.back() : nullptr, &agents);
    trace.others.push_back(agents);
  } else {
    trace.others.push_back(recorded_at(0));
  }
  std::set<std::pair<int, int>> colliding_pairs;
  auto check_traffic = [&](double t) {
    if (!model) return;  // replayed vehicles only: the recording's business
    for (const auto& [a, b] : OverlappingTrafficPairs(trace.others.back())) {
      if (colliding_pairs.insert({a, b}).second) trace.traffic_collisions.push_back({t, a, b});
    }
  };
  check_traffic(0.0);

  const int steps_per_call = std::max(1, static_cast<int>(std::lround(settings.control_period / dt)));
  std::vector<double> stop_station(road.num_lanes());
  for (int lane = 0; lane < road.num_lanes(); ++lane) {
    stop_station[lane] = LaneStopStation(road, lane, width, settings.lane_end_guard_params);
  }
  std::normal_distribution<double> normal(0.0, 1.0);
  const double sigma_position = std::sqrt(settings.noise.position_variance);
  const double sigma_velocity = std::sqrt(settings.noise.velocity_variance);
  const double sigma_heading = std::sqrt(settings.noise.heading_variance);

  for (int k = 0; k + 1 < frames; ++k) {
    const double t = k * dt;
    if (with_ego && !settings.replay_recorded_ego && k % steps_per_call == 0) {
      Observation observation;
      observation.time = t;
      const VehiclePose pose = EgoGlobalPose(road, ego, hold.dtheta);
      observation.ego = EgoObservation{ego, pose.position, pose.heading, hold.dtheta, hold.a,
                                       length, width};
      observation.road = &road;
      observation.target_lane = scenario.target_lane();
      observation.limits = settings.limits;
      observation.control_period = steps_per_call * dt;
      for (const AgentSample& agent : trace.others.back()) {
        const Vec2 position(agent.x, agent.y);
        if ((position - pose.position).norm() > settings.sensing_range) continue;
        // The noise of vehicle i at frame k depends on (seed, frame, track) alone, so every
        // planner sees the same measurement of the same vehicle at the same time (paired runs).
        std::mt19937_64 rng(Mix(observation_seed ^ Mix(static_cast<std::uint64_t>(k) << 20 ^
                                                       static_cast<std::uint64_t>(agent.track_id))));
        VehicleMeasurement m;
        m.track_id = agent.track_id;
        // One draw per statement: the order of evaluating function arguments is unspecified
        // (g++ and clang differ), so Vec2(normal(rng), normal(rng)) would give each compiler
        // different noise. y is drawn before x, the order of the g++ builds that produced the
        // published results.
        const auto noise2 = [&](double sigma) {
          const double y = normal(rng);
          const double x = normal(rng);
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
      ControlDecision decision = controller(observation);
      PlanCall record = decision.record;
      record.t = t;
      if (record.status == PlanCallStatus::kError || !std::isfinite(decision.control.a) ||
          !std::isfinite(decision.control.dtheta)) {
        record.status = PlanCallStatus::kError;
        if (record.message.empty()) record.message = "non-finite control";
        trace.plan_calls.push_back(record);
        trace.termination = TerminationReason::kPlannerError;
        trace.error_message = record.message;
        return trace;  // the control is never integrated
      }
      const EgoControl requested = decision.control;
      hold.a = Clamp(requested.a, settings.limits.a_min, settings.limits.a_max);
      hold.dtheta = Clamp(requested.dtheta, -settings.limits.dtheta_max, settings.limits.dtheta_max);
      record.clamped = hold.a != requested.a || hold.dtheta != requested.dtheta;
      if (settings.lane_end_guard) {
        const double guarded =
            GuardedAcceleration(road, ego, hold, steps_per_call * dt, stop_station[ego.lane],
                                length, settings.limits, settings.lane_end_guard_params);
        if (guarded < hold.a) {
          hold.a = guarded;
          record.safety_override = true;
        }
      }
      record.requested_a = requested.a;
      record.requested_dtheta = requested.dtheta;
      trace.plan_calls.push_back(record);
    }

    // The ego and the traffic move simultaneously: the traffic reacts to the ego of step k.
    const EgoSample ego_now = trace.ego.back();
    const double t_next = (k + 1) * dt;
    if (!with_ego) {
      trace.ego.push_back(absent_sample(t_next));
    } else if (settings.replay_recorded_ego) {
      const LoadedScenario::RecordedEgo& recorded = scenario.recorded_ego()[k + 1];
      if (!recorded.present) break;  // the recorded track ends: the run ends at its last frame
      trace.ego.push_back(recorded_sample(t_next, recorded));
      ego = recorded.state;
    } else {
      ego = StepEgo(road, ego, hold, dt);
      trace.ego.push_back(sample_of(t_next, ego, hold));
    }
    if (model) {
      model->Step(recorded_at(k + 1), with_ego ? &ego_now : nullptr, &agents);
      trace.others.push_back(agents);
    } else {
      trace.others.push_back(recorded_at(k + 1));
    }
    check_traffic(t_next);
    if (!with_ego) continue;

    const EgoSample& now = trace.ego.back();
    const OrientedBox ego_box{Vec2(now.x, now.y), now.heading, length, width};
    for (const AgentSample& agent : trace.others.back()) {
      const OrientedBox box{Vec2(agent.x, agent.y), agent.heading, agent.length, agent.width};
      if (BoxesOverlap(ego_box, box)) trace.collisions.push_back(Classify(t_next, agent, now));
    }
    if (!trace.collisions.empty()) {
      trace.termination = TerminationReason::kCollision;
      if (settings.stop_at_collision) return trace;
    }
    const bool out_of_lane_end = road.attributes(ego.lane).ends &&
                                 ego.p >= road.lane(ego.lane).length() - 1e-6;
    if (out_of_lane_end && LaneEndsAtMapEdge(road, ego.lane)) {
      if (trace.termination == TerminationReason::kDuration) {
        trace.termination = TerminationReason::kLeftMap;
      }
      return trace;
    }
    if (out_of_lane_end ||
        CheckRoadBounds(road, ego, now.dtheta, length, width) != RoadBound::kInside) {
      if (trace.termination == TerminationReason::kDuration) {
        trace.termination = TerminationReason::kOffRoad;
      }
      if (settings.stop_off_road) return trace;
    }
  }
  return trace;
}

}  // namespace merge
