#pragma once
// Reading a planner's stats in tests: a key the planner type does not declare (Planner::StatKeys)
// fails the test, so a mistyped key is an error rather than a NaN that a test compares against.

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "planners/planner.h"

namespace merge::testing {

/// The stat `key` of `result` (NaN when this call did not report it); fails the test when
/// `planner` does not declare `key`.
inline double StatOf(const Planner& planner, const PlanResult& result, const std::string& key) {
  EXPECT_TRUE(planner.DeclaresStat(key))
      << "stat key '" << key << "' is not declared by " << planner.type() << "'s StatKeys()";
  const auto it = result.stats.find(key);
  return it == result.stats.end() ? std::nan("") : it->second;
}

/// StatOf for a planner type with default parameters (its declarations do not depend on them).
template <typename PlannerType>
double StatOf(const PlanResult& result, const std::string& key) {
  static const PlannerType planner;
  return StatOf(planner, result, key);
}

}  // namespace merge::testing
