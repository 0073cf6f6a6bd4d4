#include "metrics/realism.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "models/collision.h"

namespace merge {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTtcCap = 5.0;        // [s] (WOSAC's)
constexpr double kNearestCap = 40.0;   // [m] beyond: the histogram's last bin
constexpr double kOffRoadReach = 0.5;  // [m] past the road's edge
constexpr double kSmoothing = 0.1;     // pseudo-count per bin

// The continuous features, their histogram range and bins.
struct Bins {
  int feature;
  double lo, hi;
  int count;
};
constexpr std::array<Bins, 7> kContinuous = {{
    {kSpeed, 0.0, 50.0, 25},
    {kAcceleration, -8.0, 8.0, 16},
    {kAngularSpeed, -0.5, 0.5, 20},
    {kAngularAcceleration, -2.0, 2.0, 20},
    {kNearestDistance, -5.0, kNearestCap, 45},
    {kTimeToCollision, 0.0, kTtcCap, 10},
    {kRoadEdgeDistance, -10.0, 5.0, 15},
}};

// One vehicle's features over a run: per frame (NaN where undefined) and the run-level booleans.
struct VehicleFeatures {
  std::map<int, std::array<double, kContinuous.size()>> at;  // frame -> values
  bool collided = false;
  bool offroad = false;
};
using RunFeatures = std::map<int, VehicleFeatures>;  // track id -> features

OrientedBox Box(const AgentSample& a) {
  return OrientedBox{Vec2(a.x, a.y), a.heading, a.length, a.width};
}

double Wrap(double angle) { return std::remainder(angle, 2.0 * M_PI); }

// The signed distance [m] of a vehicle's centre outside the road's edge on its outward side.
double RoadEdgeDistance(const Road& road, const AgentSample& a) {
  int lane = a.lane;
  LanePoint point;
  const Vec2 xy(a.x, a.y);
  if (lane >= 0 && lane < road.num_lanes()) {
    point = road.lane(lane).ProjectNear(xy, a.p, 10.0);
  } else {
    point = road.ProjectToNearestLane(xy, &lane);
    if (lane < 0) return kNaN;
  }
  const double width = road.lane(lane).WidthFast(point.p);
  const Side side = point.d > 0.0 ? Side::kLeft : Side::kRight;
  double outside = std::abs(point.d) - 0.5 * width;
  // A neighbour lane on the outward side is road too (counted with this lane's width).
  if (road.NeighborAt(lane, side, point.p)) outside -= width;
  return outside;
}

RunFeatures Extract(const TrafficFrames& frames, const Road& road, double dt) {
  RunFeatures features;
  // Kinematics from the positions and headings of consecutive frames.
  struct Last {
    int frame = -10;
    double x = 0, y = 0, heading = 0, speed = kNaN, yaw_rate = kNaN;
  };
  std::map<int, Last> last;
  std::vector<double> speed_now;
  for (int k = 0; k < static_cast<int>(frames.size()); ++k) {
    const std::vector<AgentSample>& agents = frames[k];
    const std::size_t n = agents.size();
    speed_now.assign(n, kNaN);
    for (std::size_t i = 0; i < n; ++i) {
      const AgentSample& a = agents[i];
      Last& prev = last[a.track_id];
      std::array<double, kContinuous.size()> values;
      values.fill(kNaN);
      if (prev.frame == k - 1) {
        const double speed = std::hypot(a.x - prev.x, a.y - prev.y) / dt;
        const double yaw_rate = Wrap(a.heading - prev.heading) / dt;
        values[0] = speed;
        values[2] = yaw_rate;
        if (!std::isnan(prev.speed)) values[1] = (speed - prev.speed) / dt;
        if (!std::isnan(prev.yaw_rate)) values[3] = (yaw_rate - prev.yaw_rate) / dt;
        prev.speed = speed;
        prev.yaw_rate = yaw_rate;
      } else {
        prev.speed = kNaN;
        prev.yaw_rate = kNaN;
      }
      prev.frame = k;
      prev.x = a.x;
      prev.y = a.y;
      prev.heading = a.heading;
      speed_now[i] = values[0];
      if (a.track_id != kRealismEgo) {
        values[6] = RoadEdgeDistance(road, a);
        VehicleFeatures& f = features[a.track_id];
        if (!std::isnan(values[6]) && values[6] + 0.5 * a.width > kOffRoadReach) f.offroad = true;
        f.at[k] = values;
      }
    }
    // Nearest other vehicle and collisions: a sweep in x (farther than the cap is the cap).
    std::vector<std::size_t> order(n);
    double max_reach = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      order[i] = i;
      max_reach = std::max(max_reach, 0.5 * std::hypot(agents[i].length, agents[i].width));
    }
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return agents[a].x < agents[b].x; });
    std::vector<double> nearest(n, kNearestCap);
    std::vector<bool> collided(n, false);
    for (std::size_t u = 0; u < n; ++u) {
      const AgentSample& a = agents[order[u]];
      for (std::size_t w = u + 1; w < n; ++w) {
        const AgentSample& b = agents[order[w]];
        if (b.x - a.x > kNearestCap + 2.0 * max_reach) break;
        const double separation = BoxSeparation(Box(a), Box(b));
        nearest[order[u]] = std::min(nearest[order[u]], separation);
        nearest[order[w]] = std::min(nearest[order[w]], separation);
        if (separation <= 0.0) collided[order[u]] = collided[order[w]] = true;
      }
    }
    // Time to collision with the vehicle ahead in the same lane.
    std::map<int, std::vector<std::size_t>> by_lane;
    for (std::size_t i = 0; i < n; ++i) {
      if (agents[i].lane >= 0) by_lane[agents[i].lane].push_back(i);
    }
    std::vector<double> ttc(n, kTtcCap);
    for (auto& [lane, members] : by_lane) {
      std::sort(members.begin(), members.end(),
                [&](std::size_t a, std::size_t b) { return agents[a].p < agents[b].p; });
      for (std::size_t m = 0; m + 1 < members.size(); ++m) {
        const AgentSample& self = agents[members[m]];
        const AgentSample& lead = agents[members[m + 1]];
        const double gap = lead.p - self.p - 0.5 * (lead.length + self.length);
        const double closing = speed_now[members[m]] - speed_now[members[m + 1]];
        if (std::isnan(closing)) {
          ttc[members[m]] = kNaN;
        } else if (gap <= 0.0) {
          ttc[members[m]] = 0.0;
        } else if (closing > 0.0) {
          ttc[members[m]] = std::min(kTtcCap, gap / closing);
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (agents[i].track_id == kRealismEgo) continue;
      VehicleFeatures& f = features[agents[i].track_id];
      std::array<double, kContinuous.size()>& values = f.at[k];
      values[4] = nearest[i];
      values[5] = ttc[i];
      if (collided[i]) f.collided = true;
    }
  }
  return features;
}

int BinOf(const Bins& bins, double value) {
  const double u = (value - bins.lo) / (bins.hi - bins.lo);
  return std::clamp(static_cast<int>(std::floor(u * bins.count)), 0, bins.count - 1);
}

}  // namespace

const char* RealismFeatureName(int feature) {
  switch (feature) {
    case kSpeed:
      return "speed";
    case kAcceleration:
      return "acceleration";
    case kAngularSpeed:
      return "angular_speed";
    case kAngularAcceleration:
      return "angular_acceleration";
    case kNearestDistance:
      return "nearest_distance";
    case kCollision:
      return "collision";
    case kTimeToCollision:
      return "ttc";
    case kRoadEdgeDistance:
      return "road_edge_distance";
    case kOffRoad:
      return "offroad";
    default:
      return "unknown";
  }
}

double RealismWeight(int feature) {
  switch (feature) {
    case kSpeed:
    case kAcceleration:
    case kAngularSpeed:
    case kAngularAcceleration:
      return 0.05;
    case kNearestDistance:
      return 0.10;
    case kCollision:
      return 0.25;
    case kTimeToCollision:
      return 0.10;
    case kRoadEdgeDistance:
      return 0.10;
    case kOffRoad:
      return 0.25;
    default:
      return 0.0;
  }
}

RealismScore ScoreRealism(const std::vector<RealismScenario>& scenarios) {
  RealismAccumulator accumulator;
  for (const RealismScenario& scenario : scenarios) accumulator.Add(scenario);
  return accumulator.Score();
}

void RealismAccumulator::Add(const RealismScenario& scenario) {
  std::array<double, kNumRealismFeatures>& sum = sum_;
  std::array<int, kNumRealismFeatures>& count = count_;
  {
    if (scenario.rollouts.empty() || scenario.road == nullptr) return;
    ++scenarios_;
    rollouts_ += static_cast<int>(scenario.rollouts.size());
    const RunFeatures log = Extract(scenario.log, *scenario.road, scenario.dt);
    std::vector<RunFeatures> simulated;
    simulated.reserve(scenario.rollouts.size());
    for (const TrafficFrames& rollout : scenario.rollouts) {
      simulated.push_back(Extract(rollout, *scenario.road, scenario.dt));
    }
    for (const auto& [track, recorded] : log) {
      bool scored = false;
      for (std::size_t c = 0; c < kContinuous.size(); ++c) {
        const Bins& bins = kContinuous[c];
        std::vector<double> histogram(static_cast<std::size_t>(bins.count), 0.0);
        double total = 0.0;
        double runs_with_it = 0.0;
        for (const RunFeatures& run : simulated) {
          const auto it = run.find(track);
          if (it == run.end()) continue;
          runs_with_it += 1.0;
          for (const auto& [frame, values] : it->second.at) {
            if (std::isnan(values[c]) || !recorded.at.count(frame)) continue;
            histogram[BinOf(bins, values[c])] += 1.0;
            total += 1.0;
          }
        }
        if (total == 0.0) continue;
        double log_likelihood = 0.0;
        int frames = 0;
        for (const auto& [frame, values] : recorded.at) {
          if (std::isnan(values[c])) continue;
          // Smoothing per rollout: N copies of one rollout score as that rollout does.
          const double alpha = kSmoothing * runs_with_it;
          const double p =
              (histogram[BinOf(bins, values[c])] + alpha) / (total + alpha * bins.count);
          log_likelihood += std::log(p);
          ++frames;
        }
        if (frames == 0) continue;
        sum[bins.feature] += std::exp(log_likelihood / frames);
        ++count[bins.feature];
        scored = true;
      }
      // Run-level booleans: the smoothed share of rollouts with the event.
      double runs = 0.0, collided = 0.0, offroad = 0.0;
      for (const RunFeatures& run : simulated) {
        const auto it = run.find(track);
        if (it == run.end()) continue;
        runs += 1.0;
        collided += it->second.collided ? 1.0 : 0.0;
        offroad += it->second.offroad ? 1.0 : 0.0;
      }
      if (runs > 0.0) {
        const double alpha = kSmoothing * runs;
        const double p_collision = (collided + alpha) / (runs + 2.0 * alpha);
        const double p_offroad = (offroad + alpha) / (runs + 2.0 * alpha);
        sum[kCollision] += recorded.collided ? p_collision : 1.0 - p_collision;
        sum[kOffRoad] += recorded.offroad ? p_offroad : 1.0 - p_offroad;
        ++count[kCollision];
        ++count[kOffRoad];
        scored = true;
      }
      vehicles_ += scored ? 1 : 0;
    }
  }
}

RealismScore RealismAccumulator::Score() const {
  RealismScore score;
  score.scenarios = scenarios_;
  score.rollouts = rollouts_;
  score.vehicles = vehicles_;
  for (int f = 0; f < kNumRealismFeatures; ++f) {
    score.feature[f] = count_[f] > 0 ? sum_[f] / count_[f] : 0.0;
    const double weighted = RealismWeight(f) * score.feature[f];
    score.meta += weighted;
    if (f <= kAngularAcceleration) {
      score.kinematic += weighted;
    } else if (f <= kTimeToCollision) {
      score.interactive += weighted;
    } else {
      score.map += weighted;
    }
  }
  return score;
}

}  // namespace merge
