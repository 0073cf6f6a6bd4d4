#include "models/yielding.h"

#include <algorithm>
#include <limits>

namespace merge {

bool MergerSignals(const MergerView& merger, const YieldingSettings& settings) {
  return merger.changing_toward || merger.toward_offset >= settings.nose_in_offset ||
         merger.toward_heading >= settings.nose_in_heading ||
         merger.to_lane_end <= settings.zipper_zone;
}

bool Yields(double v, double yield_decel, const MergerView& merger,
            const YieldingSettings& settings) {
  if (merger.gap < 0.0 || merger.gap > settings.yield_range) return false;
  if (v - merger.v > settings.max_speed_difference) return false;
  if (!MergerSignals(merger, settings)) return false;
  // Kinematically, shedding the speed difference within the gap needs dv^2 / (2 gap).
  const double dv = v - merger.v;
  return !(dv > 0.0 && dv * dv > 2.0 * yield_decel * merger.gap);
}

double YieldAcceleration(double v, const IdmParams& idm, double yield_decel,
                         const MergerView& merger, const YieldingSettings& settings) {
  if (!Yields(v, yield_decel, merger, settings)) return std::numeric_limits<double>::infinity();
  return std::max(IdmAcceleration(v, merger.v, merger.gap, idm), -yield_decel);
}

}  // namespace merge
