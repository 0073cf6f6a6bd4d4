#pragma once
// Followers that yield to a merger (issue 22), in the reactive and hybrid traffic modes
// (simulation/traffic_model.h): zipper merging as drivers do it on German Autobahn entries. A
// model-driven driver in a lane next to an acceleration lane (a lane that ends) lets the nearest
// merger on it ahead of it in:
//   - the merger signals: it noses in (its centre at least nose_in_offset_m from its lane's
//     centre towards the driver's lane, or its heading at least nose_in_heading_deg towards it),
//     or it is a model-driven vehicle changing into the driver's lane, or it is within
//     zipper_zone_m of the end of its lane (where the zipper closes, waiting or not);
//   - it is ahead: its rear at most yield_range_m ahead of the driver's front, and not behind it
//     (bumper gap >= 0 along the lane);
//   - it is not much slower: the driver's speed minus the merger's at most
//     yield_max_speed_difference_mps (nobody stops on a free lane for a car standing on the ramp
//     30 m ahead at 25 m/s);
//   - it costs little: the speed difference can be shed within the gap braking at
//     yield_decel_mps2 (dv^2 / (2 gap) <= yield_decel; drawn per driver, the way the synthetic
//     generator's drivers have a coop_decel).
// Then the driver follows the merger by IDM as if it were already in its lane, braking at most
// at yield_decel for it (the minimum with its other IDM terms), which opens the gap in front of
// the merger. In stop-and-go at a few m/s that costs little, so in congestion most followers
// yield; a merger standing at the lane's end 10 m ahead of a driver at 25 m/s would ask for
// 31 m/s^2, and nobody yields.

#include <string>

#include "models/idm.h"
#include "utilities/yaml_fields.h"

namespace merge {

struct YieldingSettings {
  double yield_range = 50.0;                ///< [m], key yield_range_m
  double max_speed_difference = 5.0;        ///< [m/s], key yield_max_speed_difference_mps
  double nose_in_offset = 0.3;              ///< [m], key nose_in_offset_m
  double nose_in_heading =
      0.5 * 3.14159265358979323846 / 180.0;  ///< [rad], key nose_in_heading_deg
  double zipper_zone = 50.0;                ///< [m] before the merger's lane end, key zipper_zone_m

  /// The keys above, in the mapping of whoever owns these settings (the traffic settings, the
  /// pomdp_abt planner's `yielding`). The heading is given in degrees, stored in radians.
  template <typename Archive>
  void SerializeFields(Archive* a) {
    a->Visit("yield_range_m", &yield_range, yaml::NonNegative());
    a->Visit("yield_max_speed_difference_mps", &max_speed_difference, yaml::NonNegative());
    a->Visit("nose_in_offset_m", &nose_in_offset, yaml::NonNegative());
    // FormatDegrees maps back exactly, so writing and reading again is lossless.
    double nose_in_deg = std::stod(yaml::FormatDegrees(nose_in_heading));
    a->Visit("nose_in_heading_deg", &nose_in_deg, yaml::InRange{0.0, 45.0});
    nose_in_heading = yaml::DegreesToRadians(nose_in_deg);
    a->Visit("zipper_zone_m", &zipper_zone, yaml::NonNegative());
  }
};

/// A merger on the acceleration lane as the driver behind it sees it.
struct MergerView {
  double gap = 0.0;             ///< bumper gap from the driver's front to the merger's rear [m]
  double v = 0.0;               ///< [m/s]
  double toward_offset =
      0.0;  ///< its centre's offset from its lane centre towards the driver's lane [m]
  double toward_heading =
      0.0;  ///< its heading relative to its lane towards the driver's lane [rad]
  double to_lane_end = 0.0;     ///< from its front to where its lane ends for merging [m]
  bool changing_toward = false; ///< a model-driven merger changing into the driver's lane
};

/// Whether the merger signals (noses in, changes lanes, or is in the zipper zone).
bool MergerSignals(const MergerView& merger, const YieldingSettings& settings);

/// Whether a driver at speed v yields to `merger` at yield_decel [m/s^2 > 0]: the merger signals,
/// is in range ahead, not too slow, and the speed difference can be shed within the gap. The
/// POMDP planner's prediction of yielding followers (planners/pomdp_abt) uses the same test.
bool Yields(double v, double yield_decel, const MergerView& merger,
            const YieldingSettings& settings);

/// The acceleration of a driver at speed v with IDM `idm` who yields to `merger`, or +infinity
/// when it does not (the merger does not signal, is out of range, too slow, or the speed
/// difference cannot be shed within the gap at yield_decel [m/s^2 > 0]); never below
/// -yield_decel.
double YieldAcceleration(double v, const IdmParams& idm, double yield_decel,
                         const MergerView& merger, const YieldingSettings& settings);

}  // namespace merge
