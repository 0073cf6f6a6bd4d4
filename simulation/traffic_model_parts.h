#pragma once
// What the reactive traffic model's files share (internal to simulation/): its constants, the
// per-vehicle state and the lane-membership entries of TrafficModel (traffic_model.h). The model's
// life cycle (start, step, take-over, entry, output) is traffic_model.cc; lane membership, leaders,
// IDM, MOBIL decisions and kinematics are traffic_driving.cc.

#include <array>
#include <cmath>
#include <limits>

#include "models/lane.h"
#include "simulation/traffic_model.h"

namespace merge {
namespace traffic_internal {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A manoeuvre is aborted while the centre is in the old lane if a target-lane member is closer.
constexpr double kAbortGap = 1.0;  // [m]
// A recorded vehicle further than this outside every lane is replayed in every mode.
constexpr double kOffLaneMargin = 1.5;  // [m]
// A recorded sample whose located (lane, p, d) is further than this from its position cannot be
// taken over (the model would start it elsewhere).
constexpr double kLocatedTolerance = 1.0;  // [m]
// Range in which a driver next to an on-ramp anticipates a merging vehicle ahead.
constexpr double kMergerRange = 150.0;  // [m]
// Speed below which the heading is computed as if the vehicle moved at this speed.
constexpr double kMinHeadingSpeed = 1.0;  // [m/s]
// Lateral state below which a taken-over vehicle keeps its offset instead of steering back.
constexpr double kCentred = 0.05;  // [m], [m/s]
// A recorded vehicle is mid lane change when it moves outwards faster than this beyond a quarter
// of its lane's width.
constexpr double kChangingLateralSpeed = 0.3;  // [m/s]

// A calibrated driver waits this long for its recorded lane change to become safe, then MOBIL
// decides.
constexpr double kPlanPatience = 3.0;  // [s]
// The largest acceleration of a calibrated driver with its record's residual [m/s^2].
constexpr double kMaxTrafficAccel = 6.0;
// Record tracking (TrafficSettings::record_tracking): its largest pull forward [m/s^2], the largest
// distance from the record it still pulls back from [m] (further, the vehicle's situation is no
// longer the recorded one), and the acceleration with which the bound behind the leaders is
// computed (IDM without a desired speed: a fitted a_max at its lower bound would forbid the
// catching up that the tracking is for) [m/s^2].
constexpr double kMaxTrackingAccel = 2.0;
// Its largest pull back [m/s^2]: a record that slows for what the model does not see (a merger
// let in) must be followed even against a residual fitted where the model braked harder.
constexpr double kMaxTrackingDecel = 4.0;
constexpr double kMaxTrackingError = 100.0;
constexpr double kTrackingBoundAccel = 2.0;
// The longest reaction delay the perception ring holds [frames].
constexpr int kMaxDelayFrames = 31;

// Sampling step of the lane-to-lane offset tables of MapNear.
constexpr double kOffsetStep = 10.0;  // [m]

constexpr int kNoVehicle = -2;
constexpr int kEgo = -1;
constexpr int kObstacle = -3;

inline double Clamp(double value, double lo, double hi) {
  return std::min(hi, std::max(lo, value));
}

inline double HeadingAngleFast(const Lane& lane, double p) {
  const Vec2 h = lane.HeadingFast(p);
  return std::atan2(h.y(), h.x());
}

// The minimum-jerk quintic from (e0, e0', e0'' = 0) to (0, 0, 0) over T.
struct Quintic {
  double c0 = 0, c1 = 0, c3 = 0, c4 = 0, c5 = 0;
  static Quintic To0(double e0, double rate0, double T) {
    Quintic q;
    q.c0 = e0;
    q.c1 = rate0;
    q.c3 = (-10.0 * e0 - 6.0 * rate0 * T) / (T * T * T);
    q.c4 = (15.0 * e0 + 8.0 * rate0 * T) / (T * T * T * T);
    q.c5 = (-6.0 * e0 - 3.0 * rate0 * T) / (T * T * T * T * T);
    return q;
  }
  double Value(double t) const { return c0 + t * (c1 + t * t * (c3 + t * (c4 + t * c5))); }
  double Rate(double t) const { return c1 + t * t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)); }
  double Accel(double t) const { return t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5)); }
};

// A vehicle's reference lane changes (a lane change starts or is aborted): its heading relative to
// the new lane keeps its heading on the map (lanes near a merge are not parallel).
inline double HeadingOffsetAcross(double heading_offset, double old_lane_heading,
                                  double new_lane_heading) {
  return std::remainder(heading_offset + old_lane_heading - new_lane_heading, 2.0 * M_PI);
}

}  // namespace traffic_internal

struct TrafficModel::Vehicle {
  int track_id = -1;
  double length = 4.5, width = 2.0;
  bool alive = true;
  bool model = false;        // model-driven (else replayed)
  bool replay_only = false;  // off every lane: replayed in every mode
  bool pending = false;      // reactive entry waiting for room at its entry state
  bool seen = false;         // present in the latest recorded frame
  AgentSample sample;        // replayed: the recorded sample; model: the last emitted one
  AgentSample entry_sample;  // pending: the recorded entry state
  bool has_driver = false;
  TrafficDriver driver;

  // Frenet state in `lane` (the target lane while changing).
  int lane = -1;
  double p = 0.0, d = 0.0, v = 0.0, a = 0.0, d_rate = 0.0, d_accel = 0.0;
  // Heading relative to the lane [rad]: atan2(d_rate, max(v, kMinHeadingSpeed)) after each step;
  // in a step the overlap guard shortened, it turns only that fraction of the way (a car that
  // hardly moves hardly turns).
  double heading_offset = 0.0;
  bool maneuver = false;  // lateral profile towards d = 0 in `lane`
  double tau = 0.0, T = 0.0;
  traffic_internal::Quintic profile;
  int from_lane = -1;  // lane being left (member of it too) while changing lanes
  // Not changing lanes, the neighbour lane it reaches into (BuildMembership), and its p there.
  int reach_lane = -1;
  double p_reach = 0.0;
  double p_from = 0.0, d_from = 0.0;
  double last_change_end = -traffic_internal::kInf;
  double next_decision = 0.0;
  bool follows_ego = false;
  // Reaction delay: the accelerations perceived at the last steps (a ring), the newest at
  // perceived_count - 1.
  std::array<double, traffic_internal::kMaxDelayFrames + 1> perceived{};
  int perceived_count = 0;
  // The calibrated driver's plan: the next recorded lane change, and whether MOBIL took over.
  std::size_t next_plan = 0;
  bool plan_abandoned = false;
  // The ego (off its record) was its leader or a merger it yielded to: no more record tracking.
  bool ego_affected = false;
};

struct TrafficModel::Entry {
  double p = 0.0;
  double v = 0.0;
  double length = 0.0;
  int vehicle = traffic_internal::kNoVehicle;
};

struct TrafficModel::Neighbour {
  int vehicle = traffic_internal::kNoVehicle;
  double p = 0.0;
  double v = 0.0;
  double length = 0.0;
  bool exists() const { return vehicle != traffic_internal::kNoVehicle; }
};

}  // namespace merge
