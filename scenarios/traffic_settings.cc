// Traffic settings (traffic_settings.h): mode names, distributions, TrafficSettings validation
// and overrides. Drawing a driver from them and the reactive traffic model are the simulation's
// (simulation/traffic_drivers.cc, simulation/traffic_model.cc).
#include "scenarios/traffic_settings.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "utilities/sampling.h"

namespace merge {
namespace {

bool ValidDistribution(const ClampedNormalDistribution& d, const char* key, double lo, double hi,
                       std::string* error) {
  std::string inner;
  if (!d.IsValid(&inner)) {
    if (error != nullptr) *error = fmt::format("{}: {}", key, inner);
    return false;
  }
  if (d.min < lo || d.max > hi) {
    if (error != nullptr) {
      *error = fmt::format("{}: min and max must lie in [{}, {}]", key, yaml::FormatDouble(lo),
                           yaml::FormatDouble(hi));
    }
    return false;
  }
  return true;
}

}  // namespace

// ---- Names, distributions, settings -------------------------------------------------------------

const char* ToString(TrafficMode mode) {
  switch (mode) {
    case TrafficMode::kReplay: return "replay";
    case TrafficMode::kReactive: return "reactive";
    case TrafficMode::kHybrid: return "hybrid";
  }
  return "unknown";
}

std::optional<TrafficMode> ParseTrafficMode(std::string_view text) {
  for (const auto& entry : TrafficModeNames()) {
    if (entry.name == text) return entry.value;
  }
  return std::nullopt;
}

const std::vector<yaml::EnumName<TrafficMode>>& TrafficModeNames() {
  static const std::vector<yaml::EnumName<TrafficMode>> names = {
      {"replay", TrafficMode::kReplay},
      {"reactive", TrafficMode::kReactive},
      {"hybrid", TrafficMode::kHybrid}};
  return names;
}

const char* ToString(TrafficDrivers drivers) {
  switch (drivers) {
    case TrafficDrivers::kCalibrated:
      return "calibrated";
    case TrafficDrivers::kFitted:
      return "fitted";
    case TrafficDrivers::kDrawn:
      return "drawn";
  }
  return "unknown";
}

const std::vector<yaml::EnumName<TrafficDrivers>>& TrafficDriversNames() {
  static const std::vector<yaml::EnumName<TrafficDrivers>> names = {
      {"calibrated", TrafficDrivers::kCalibrated},
      {"fitted", TrafficDrivers::kFitted},
      {"drawn", TrafficDrivers::kDrawn}};
  return names;
}

IdmParams TrafficSettings::Idm(double v_des, double tau) const {
  IdmParams idm;
  idm.a_max = a_max;
  idm.a_min = -comfortable_decel;
  idm.tau = tau;
  idm.delta = delta;
  idm.d_min = d_min;
  idm.v_des = v_des;
  idm.clip_desired_gap = true;
  return idm;
}

bool TrafficSettings::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error != nullptr) *error = "TrafficSettings: " + message;
    return false;
  };
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  std::string inner;
  if (!ValidDistribution(desired_speed_factor, "desired_speed_factor", 0.1, 3.0, &inner) ||
      !ValidDistribution(time_headway, "time_headway_s", 0.0, 10.0, &inner) ||
      !ValidDistribution(politeness, "politeness", -1.0, 1.0, &inner) ||
      !ValidDistribution(lane_change_duration, "lane_change_duration_s", 0.5, 20.0, &inner) ||
      !ValidDistribution(yield_decel, "yield_decel_mps2", 0.0, 20.0, &inner)) {
    return fail(inner);
  }
  if (!positive(interaction_distance)) return fail("interaction_distance_m must be > 0");
  if (!positive(cascade_deviation)) return fail("cascade_deviation_m must be > 0");
  if (!non_negative(record_tracking) || record_tracking > 5.0) {
    return fail("record_tracking_radps must be in [0, 5]");
  }
  if (!positive(a_max)) return fail("a_max_mps2 must be > 0");
  if (!positive(comfortable_decel)) return fail("comfortable_decel_mps2 must be > 0");
  if (!non_negative(d_min)) return fail("d_min_m must be >= 0");
  if (!positive(delta)) return fail("delta must be > 0");
  if (!positive(max_decel) || max_decel < comfortable_decel) {
    return fail("max_decel_mps2 must be >= comfortable_decel_mps2");
  }
  if (!positive(b_safe)) return fail("b_safe_mps2 must be > 0");
  if (!non_negative(threshold)) return fail("threshold_mps2 must be >= 0");
  if (!non_negative(keep_right_bias)) return fail("keep_right_bias_mps2 must be >= 0");
  if (!non_negative(mandatory_bias)) return fail("mandatory_bias_mps2 must be >= 0");
  if (!non_negative(min_change_gap)) return fail("min_change_gap_m must be >= 0");
  if (!positive(decision_period)) return fail("decision_period_s must be > 0");
  if (!non_negative(min_time_between_changes)) {
    return fail("min_time_between_changes_s must be >= 0");
  }
  if (!non_negative(lane_overlap)) return fail("lane_overlap_m must be >= 0");
  if (!non_negative(cut_in_anticipation)) return fail("cut_in_anticipation_s must be >= 0");
  if (!positive(usable_lane_width)) return fail("usable_lane_width_m must be > 0");
  return true;
}

TrafficSettings ApplyTrafficOverride(const TrafficSettings& base,
                                     const yaml::RawNode& override_node) {
  TrafficSettings out = base;
  if (!override_node.present()) return out;
  yaml::LoadRawNode(override_node, &out);
  std::string error;
  if (!out.IsValid(&error)) {
    throw yaml::YamlError(override_node.file, override_node.line, override_node.path,
                          "valid traffic settings", error);
  }
  return out;
}

}  // namespace merge
