// The reactive traffic's overlap guard (traffic_model.h, issue 33): after every vehicle has moved,
// no model-driven vehicle may overlap another. IDM clamped to the braking limit cannot promise that
// alone (a queue that backed up further than recorded, a vehicle entering at its recorded speed, a
// replayed vehicle changing lanes into a model-driven one), and vehicles passing through each other
// are a broken simulation, not a traffic condition.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

#include "simulation/traffic_model.h"
#include "simulation/traffic_model_parts.h"

namespace merge {

using namespace traffic_internal;  // NOLINT(build/namespaces): the model's own constants

namespace {

// `other`'s centre lies ahead of `self` along self's heading.
bool IsAhead(const AgentSample& other, const AgentSample& self) {
  return (other.x - self.x) * std::cos(self.heading) + (other.y - self.y) * std::sin(self.heading) >
         0.0;
}

// Bisection steps for the largest overlap-free fraction of a step (1/256 of the step's distance).
constexpr int kBisectionSteps = 8;
// Rounds of the pair scan: shortening one vehicle's step can make its follower overlap it.
constexpr int kMaxPasses = 8;

}  // namespace

int TrafficModel::SeparateOverlaps(std::vector<Vehicle>* before) {
  const int n = static_cast<int>(vehicles_.size());
  const int n_before = static_cast<int>(before->size());
  std::vector<AgentSample> pose(static_cast<std::size_t>(n));
  std::vector<char> present(static_cast<std::size_t>(n), 0);
  std::vector<double> fraction(static_cast<std::size_t>(n), 1.0);
  for (int i = 0; i < n; ++i) {
    const Vehicle& vehicle = vehicles_[i];
    if (!vehicle.alive || vehicle.pending) continue;
    present[i] = 1;
    pose[i] = vehicle.model ? SampleOf(vehicle) : vehicle.sample;
  }
  const auto existed = [&](int i) { return i < n_before && (*before)[i].alive; };
  // Model-driven before this step's motion: its step can be taken again, shorter.
  const auto movable = [&](int i) { return existed(i) && (*before)[i].model; };
  // Entered this step (a reactive entry taken over at its recorded state, or a replayed one).
  const auto entered = [&](int i) { return !existed(i) || (*before)[i].pending; };
  const auto place = [&](int i, double f) {
    vehicles_[i] = (*before)[i];
    Integrate(&vehicles_[i], f);
    fraction[i] = f;
    present[i] = vehicles_[i].alive ? 1 : 0;
    if (present[i]) pose[i] = SampleOf(vehicles_[i]);
  };
  const auto overlaps_any = [&](int i) {
    for (int j = 0; j < n; ++j) {
      if (j != i && present[j] && SamplesOverlap(pose[i], pose[j])) return true;
    }
    return false;
  };
  std::vector<char> intervened(static_cast<std::size_t>(n), 0);
  // The largest part of its step (below the current one) at which vehicle i overlaps no one;
  // false if even standing where it was overlaps (then it stays there).
  const auto shorten = [&](int i) {
    const double upper = fraction[i];
    intervened[i] = 1;
    place(i, 0.0);
    if (overlaps_any(i)) return false;
    double lo = 0.0, hi = upper;
    for (int k = 0; k < kBisectionSteps; ++k) {
      const double mid = 0.5 * (lo + hi);
      place(i, mid);
      if (present[i] && !overlaps_any(i)) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    place(i, lo);
    return true;
  };
  // A replayed vehicle about to drive into a model-driven one is handed to its model from its
  // state at the step's start, then moves as far as it can.
  const auto hand_over = [&](int i) {
    Vehicle& vehicle = vehicles_[i];
    vehicle.sample = (*before)[i].sample;
    TakeOver(&vehicle);
    Accelerate(&vehicle);
    (*before)[i] = vehicle;
    place(i, 1.0);
    intervened[i] = 1;
    ++guard_takeovers_;
    if (present[i] && overlaps_any(i)) shorten(i);
  };
  // An entry that would overlap waits for room at its entry state (Admit tries again each step).
  const auto hold_back = [&](int i) {
    Vehicle& vehicle = vehicles_[i];
    if (!existed(i) || !(*before)[i].pending) vehicle.entry_sample = vehicle.sample;
    vehicle.model = false;
    vehicle.pending = true;
    present[i] = 0;
    intervened[i] = 1;
    ++guard_held_entries_;
  };
  const auto can_hand_over = [&](int i) {
    return existed(i) && !(*before)[i].model && !(*before)[i].pending &&
           !vehicles_[i].replay_only && OnItsLane((*before)[i].sample);
  };

  // Candidate pairs by a sweep in x: two vehicles further apart in x than the sum of their half
  // diagonals cannot overlap (the order is taken at the start of each round).
  double max_reach = 0.0;
  for (int i = 0; i < n; ++i) {
    max_reach = std::max(max_reach, 0.5 * std::hypot(vehicles_[i].length, vehicles_[i].width));
  }
  std::vector<int> order;
  const auto sort_by_x = [&]() {
    order.clear();
    for (int i = 0; i < n; ++i) {
      if (present[i]) order.push_back(i);
    }
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return pose[a].x != pose[b].x ? pose[a].x < pose[b].x : a < b; });
  };
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    bool changed = false;
    sort_by_x();
    for (std::size_t u = 0; u < order.size(); ++u) {
      for (std::size_t w = u + 1; w < order.size(); ++w) {
        // The pair in index order: which one is behind does not depend on the sweep.
        const int i = std::min(order[u], order[w]), j = std::max(order[u], order[w]);
        if (!present[order[u]]) break;
        if (pose[order[w]].x - pose[order[u]].x >
            0.5 * std::hypot(vehicles_[order[u]].length, vehicles_[order[u]].width) + max_reach) {
          break;
        }
        if (!present[j] || !present[i]) continue;
        if (!vehicles_[i].model && !vehicles_[j].model) continue;
        if (!SamplesOverlap(pose[i], pose[j])) continue;
        changed = true;
        if (entered(j) || entered(i)) {
          hold_back(entered(j) ? j : i);
          continue;
        }
        // The vehicle behind first (it drove into the other); then the other.
        const bool j_behind = IsAhead(pose[i], pose[j]);
        const int turn[2] = {j_behind ? j : i, j_behind ? i : j};
        bool resolved = false;
        for (const int k : turn) {
          if (movable(k) && shorten(k) && !SamplesOverlap(pose[i], pose[j])) {
            resolved = true;
            break;
          }
        }
        if (resolved || !present[i] || !present[j]) continue;
        for (const int k : turn) {
          if (can_hand_over(k)) {
            hand_over(k);
            break;
          }
        }
      }
    }
    if (!changed) break;
  }
  for (int i = 0; i < n; ++i) {
    guard_interventions_ += intervened[i];
    if (present[i] && vehicles_[i].model) vehicles_[i].sample = pose[i];  // what Emit writes
  }
  // What is left: pairs with a model-driven vehicle (its pose is reactive) that still overlap.
  std::vector<AgentSample> now;
  for (int i = 0; i < n; ++i) {
    if (present[i]) now.push_back(pose[i]);
  }
  const std::vector<std::pair<int, int>> left = OverlappingTrafficPairs(now);
  for ([[maybe_unused]] const auto& [a, b] : left) {
    // Only a vehicle that no mode drives (off every lane) can drive into a model-driven one so
    // that nothing is left to do; every other overlap is the guard's defect.
    assert(vehicles_[index_of_track_.at(a)].replay_only ||
           vehicles_[index_of_track_.at(b)].replay_only);
  }
  return static_cast<int>(left.size());
}

}  // namespace merge
