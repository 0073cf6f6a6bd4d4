#include "simulation/observation_features.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace merge {
namespace {

double Cap(double value) { return std::min(value, kFeatureDistanceCap); }

// The angle of `v` relative to `reference`, both unit vectors [rad].
double RelativeAngle(const Vec2& v, const Vec2& reference) {
  return std::atan2(reference.x() * v.y() - reference.y() * v.x(), reference.dot(v));
}

void EncodeLane(const Road& road, int lane_index, const Vec2& position, double heading,
                double start_p, const ObservationFeatureSettings& settings, double* out) {
  const Lane& lane = road.lane(lane_index);
  const Vec2 forward(std::cos(heading), std::sin(heading));
  for (int i = 0; i < settings.lane_samples; ++i) {
    double* point = out + static_cast<std::ptrdiff_t>(i) * kLaneFeatures;
    const double ds = i * settings.lane_sample_spacing;
    const double p = start_p + ds;
    if (p > lane.length()) break;  // past the lane's end: zeros
    const Vec2 relative = lane.PositionFast(p) - position;
    point[0] = 1.0;
    point[1] = ds;
    point[2] = relative.dot(forward);
    point[3] = forward.x() * relative.y() - forward.y() * relative.x();
    point[4] = RelativeAngle(lane.HeadingFast(p), forward);
    point[5] = lane.WidthFast(p);
    point[6] = lane.CurvatureFast(p);
  }
}

}  // namespace

const std::array<const char*, kEgoFeatures>& EgoFeatureNames() {
  static const std::array<const char*, kEgoFeatures> kNames = {
      "x",           "y",           "heading",          "v",
      "a",           "dtheta",      "lane",             "p",
      "d",           "lane_width",  "lane_length",      "dist_to_lane_end",
      "in_target_lane", "target_lane", "target_offset", "time"};
  return kNames;
}

const std::array<const char*, kVehicleFeatures>& VehicleFeatureNames() {
  static const std::array<const char*, kVehicleFeatures> kNames = {
      "present", "track_id", "lane", "p", "d", "dp", "dd", "v", "heading", "length", "width"};
  return kNames;
}

const std::array<const char*, kLaneFeatures>& LaneFeatureNames() {
  static const std::array<const char*, kLaneFeatures> kNames = {
      "valid", "ds", "x", "y", "heading", "width", "curvature"};
  return kNames;
}

ObservationFeatures EncodeObservation(const Observation& observation,
                                      const ObservationFeatureSettings& settings) {
  if (settings.nearest_vehicles < 0 || settings.lane_samples < 0 ||
      !(settings.lane_sample_spacing > 0.0)) {
    throw std::invalid_argument(
        "EncodeObservation: nearest_vehicles and lane_samples must be >= 0 and "
        "lane_sample_spacing > 0");
  }
  if (observation.road == nullptr) throw std::invalid_argument("EncodeObservation: no road");
  const Road& road = *observation.road;
  const EgoObservation& ego = observation.ego;
  const Lane& ego_lane = road.lane(ego.state.lane);
  const int target = observation.target_lane;
  ObservationFeatures features;

  // ---- ego
  const double lane_length = ego_lane.length();
  const bool lane_ends = road.attributes(ego.state.lane).ends;
  double target_offset = 0.0;
  double target_p = 0.0;
  if (target >= 0 && target < road.num_lanes()) {
    const LanePoint on_target = road.lane(target).Project(ego.position);
    target_offset = on_target.d;
    target_p = on_target.p;
  }
  features.ego = {ego.position.x(),
                  ego.position.y(),
                  ego.heading,
                  ego.state.v,
                  ego.a,
                  ego.dtheta,
                  static_cast<double>(ego.state.lane),
                  ego.state.p,
                  ego.state.d,
                  ego_lane.WidthFast(ego.state.p),
                  lane_length,
                  lane_ends ? Cap(std::max(0.0, lane_length - ego.state.p)) : kFeatureDistanceCap,
                  ego.state.lane == target ? 1.0 : 0.0,
                  static_cast<double>(target),
                  target_offset,
                  observation.time};

  // ---- the K nearest vehicles
  const auto k = static_cast<std::size_t>(settings.nearest_vehicles);
  features.vehicles.assign(k * kVehicleFeatures, 0.0);
  std::vector<std::pair<double, std::size_t>> by_distance;
  by_distance.reserve(observation.others.size());
  for (std::size_t i = 0; i < observation.others.size(); ++i) {
    by_distance.push_back({(observation.others[i].position - ego.position).squaredNorm(), i});
  }
  const std::size_t kept = std::min(k, by_distance.size());
  std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(kept),
                    by_distance.end());
  // The ego's coordinates on each lane a vehicle is in (projected once per lane).
  std::vector<std::optional<LanePoint>> ego_on_lane(static_cast<std::size_t>(road.num_lanes()));
  for (std::size_t row = 0; row < kept; ++row) {
    const VehicleMeasurement& m = observation.others[by_distance[row].second];
    int lane_index = 0;
    const LanePoint own = road.ProjectToNearestLane(m.position, &lane_index);
    const Lane& own_lane = road.lane(lane_index);
    const Vec2 lane_heading = own_lane.HeadingFast(own.p);
    auto& ego_on = ego_on_lane[static_cast<std::size_t>(lane_index)];
    if (!ego_on) ego_on = lane_index == ego.state.lane ? LanePoint{ego.state.p, ego.state.d}
                                                       : own_lane.Project(ego.position);
    double* out = features.vehicles.data() + row * kVehicleFeatures;
    out[0] = 1.0;
    out[1] = m.track_id;
    out[2] = lane_index;
    out[3] = own.p;
    out[4] = own.d;
    out[5] = own.p - ego_on->p;
    out[6] = own.d - ego_on->d;
    out[7] = m.velocity.dot(lane_heading);
    out[8] = RelativeAngle(m.heading, lane_heading);
    out[9] = m.length;
    out[10] = m.width;
  }

  // ---- the lanes ahead
  const auto m = static_cast<std::size_t>(settings.lane_samples);
  features.lanes.assign(2 * m * kLaneFeatures, 0.0);
  EncodeLane(road, ego.state.lane, ego.position, ego.heading, ego.state.p, settings,
             features.lanes.data());
  if (target >= 0 && target < road.num_lanes()) {
    EncodeLane(road, target, ego.position, ego.heading, target_p, settings,
               features.lanes.data() + m * kLaneFeatures);
  }
  return features;
}

}  // namespace merge
