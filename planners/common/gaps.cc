#include "planners/common/gaps.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace merge {

std::vector<Gap> EnumerateGaps(std::vector<GapMember> members) {
  std::sort(members.begin(), members.end(), [](const GapMember& a, const GapMember& b) {
    return std::tie(a.p, a.index) < std::tie(b.p, b.index);
  });
  std::vector<Gap> gaps;
  gaps.reserve(members.size() + 1);
  for (std::size_t k = 0; k <= members.size(); ++k) {
    Gap gap;
    gap.follower = k > 0 ? members[k - 1].index : -1;
    gap.leader = k < members.size() ? members[k].index : -1;
    gap.rank = static_cast<int>(k);
    gaps.push_back(gap);
  }
  return gaps;
}

std::vector<Gap> EnumerateGaps(const std::vector<LaneVehicle>& sorted_vehicles) {
  std::vector<GapMember> members;
  members.reserve(sorted_vehicles.size());
  for (std::size_t i = 0; i < sorted_vehicles.size(); ++i) {
    members.push_back(GapMember{static_cast<int>(i), sorted_vehicles[i].p});
  }
  return EnumerateGaps(std::move(members));
}

GapWindow WindowAt(const std::vector<LaneVehicle>& vehicles, const Gap& gap, double t,
                   double ego_length, double lead, double lag) {
  GapWindow window;
  if (gap.follower >= 0) {
    const LaneVehicle& f = vehicles[gap.follower];
    window.lo = f.PAt(t) + 0.5 * (f.length + ego_length) + lag;
  }
  if (gap.leader >= 0) {
    const LaneVehicle& l = vehicles[gap.leader];
    window.hi = l.PAt(t) - 0.5 * (l.length + ego_length) - lead;
  }
  return window;
}

double LongitudinalReach::Low(double t) const {
  if (a_brake >= 0.0) return p0 + v0 * t;
  const double t_stop = v0 / -a_brake;
  return t < t_stop ? p0 + v0 * t + 0.5 * a_brake * t * t : p0 + 0.5 * v0 * t_stop;
}

double LongitudinalReach::High(double t) const {
  if (a_max <= 0.0 || v0 >= v_max) return p0 + v0 * t;
  const double t_full = (v_max - v0) / a_max;
  return t < t_full ? p0 + v0 * t + 0.5 * a_max * t * t
                    : p0 + v0 * t_full + 0.5 * a_max * t_full * t_full + v_max * (t - t_full);
}

double EarliestAlignment(const std::vector<LaneVehicle>& vehicles, const Gap& gap,
                         const LongitudinalReach& reach, double ego_length,
                         const std::function<std::pair<double, double>(double)>& required,
                         double p_limit, double horizon, double step, double t0) {
  const int n = static_cast<int>(std::floor(horizon / step + 1e-9));
  for (int k = 0; k <= n; ++k) {
    const double t = k * step;
    const auto [lead, lag] = required(std::min(reach.High(t), p_limit));
    const GapWindow window = WindowAt(vehicles, gap, t0 + t, ego_length, lead, lag);
    if (window.Empty() || window.lo > p_limit) continue;
    const double lo = std::max(window.lo, reach.Low(t));
    const double hi = std::min({window.hi, reach.High(t), p_limit});
    if (lo <= hi) return t;
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace merge
