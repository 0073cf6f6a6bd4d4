#pragma once
// The traffic of a scenario (config key `traffic`, and a scenario file's `traffic` override): the
// mode (replay, reactive, hybrid), the drivers' parameter distributions and the rules every
// model-driven vehicle shares. What the settings mean in motion is the simulation's reactive
// traffic model (simulation/traffic_model.h); a scenario carries them so that its file can be
// validated when it is loaded.

#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "models/idm.h"
#include "models/yielding.h"
#include "utilities/sampling.h"
#include "utilities/yaml_fields.h"

namespace merge {

enum class TrafficMode { kReplay, kReactive, kHybrid };

/// "replay", "reactive", "hybrid".
const char* ToString(TrafficMode mode);
/// Inverse of ToString; nullopt for any other text.
std::optional<TrafficMode> ParseTrafficMode(std::string_view text);
/// The YAML name table of TrafficMode.
const std::vector<yaml::EnumName<TrafficMode>>& TrafficModeNames();

/// Who drives a model-driven vehicle (key drivers, issue 33):
///   calibrated  its own calibration (simulation/driver_calibration.h): the car-following
///               parameters and reaction delay fitted to its recorded trajectory, plus what the
///               fit does not explain of its record (the recorded acceleration minus the model's
///               on the recorded states), and its recorded lane changes as its plan. In the
///               recorded situation it drives as recorded; where the situation differs (the ego
///               is not where the human was) it responds by the fitted IDM's difference.
///   fitted      the same fit and plan without the residual: the best pure IDM of each vehicle.
///   drawn       a driver drawn from the distributions below (robustness studies: traffic that
///               behaves like the population, not like the recording).
/// A vehicle that cannot be fitted (too short, erratic) gets a drawn driver in every case.
enum class TrafficDrivers { kCalibrated, kFitted, kDrawn };
/// "calibrated", "fitted", "drawn".
const char* ToString(TrafficDrivers drivers);
const std::vector<yaml::EnumName<TrafficDrivers>>& TrafficDriversNames();

/// The traffic of an experiment (config key `traffic`), overridable per scenario (the scenario
/// file's `traffic` mapping, applied on top: ApplyTrafficOverride). YAML keys carry their units.
struct TrafficSettings {
  TrafficMode mode = TrafficMode::kReplay;  ///< key mode: replay, reactive, hybrid
  /// key drivers: calibrated, fitted, drawn
  TrafficDrivers drivers = TrafficDrivers::kCalibrated;
  /// Hybrid: the ego, off its record, within this centre distance in the vehicle's lane or a
  /// neighbour lane switches it to the model [m], key interaction_distance_m.
  double interaction_distance = 50.0;
  /// Hybrid cascade: a model-driven leader further than this from its recorded position [m]
  /// switches its replayed follower within interaction_distance, key cascade_deviation_m. The
  /// same distance tells whether the ego is on its record: within it of where the recording
  /// has the vehicle it replaced, the ego triggers nothing (it is that vehicle).
  double cascade_deviation = 1.0;
  /// Calibrated drivers (with their residual): the natural frequency [rad/s] of a critically
  /// damped pull towards the vehicle's recorded position and speed along its lane (at most
  /// +2 / -4 m/s^2), key record_tracking_radps; 0 turns it off. It holds a vehicle whose
  /// situation is the recorded one on its record where IDM with the residual drifts (a queue
  /// starting from standstill: each driver's small error compounds down the queue; a record that
  /// slows for a merger the model does not yield to). A pull forward never asks for more than
  /// IDM without a desired speed allows behind the vehicle's leaders; the pull ends for the rest
  /// of the run once the ego, off its record, is the vehicle's leader or a merger it yields to:
  /// from then on the ego changed what the vehicle does. 1.0 took the recorded human in reactive
  /// traffic on the suite's test split from 144 to 163 successes of 165.
  double record_tracking = 1.0;

  // ---- Per-vehicle distributions (drawn from the run's traffic seed and the track id).
  /// IDM desired speed / the vehicle's recorded mean speed [-], key desired_speed_factor.
  ClampedNormalDistribution desired_speed_factor{1.0, 0.05, 0.85, 1.2};
  /// IDM time headway tau [s], key time_headway_s (Treiber's typical 1.0-1.5 s, wider spread).
  ClampedNormalDistribution time_headway{1.2, 0.3, 0.6, 2.2};
  /// MOBIL politeness p [-], key politeness (realistic range 0...0.5 per Treiber).
  ClampedNormalDistribution politeness{0.3, 0.15, 0.0, 1.0};
  /// Duration of a lane change's lateral profile [s], key lane_change_duration_s.
  ClampedNormalDistribution lane_change_duration{4.5, 0.75, 3.0, 6.5};

  // ---- IDM shared by every driver (Treiber & Kesting, "Traffic Flow Dynamics", typical values).
  double a_max = 1.4;              ///< maximal acceleration [m/s^2], key a_max_mps2
  /// b [m/s^2] (IdmParams::a_min = -b), key comfortable_decel_mps2.
  double comfortable_decel = 2.0;
  double d_min = 2.0;              ///< standstill gap [m], key d_min_m
  double delta = 4.0;              ///< acceleration exponent [-], key delta
  /// Physical braking limit of every vehicle [m/s^2], key max_decel_mps2: IDM's demand is
  /// clamped to -max_decel.
  double max_decel = 8.0;

  // ---- MOBIL (Kesting, Treiber, Helbing 2007; typical values).
  double b_safe = 4.0;            ///< [m/s^2], key b_safe_mps2
  double threshold = 0.2;         ///< switching threshold [m/s^2], key threshold_mps2
  /// Bias to the right, 0: symmetric rule [m/s^2], key keep_right_bias_mps2.
  double keep_right_bias = 0.2;
  double mandatory_bias = 1.0;    ///< bias towards the continuing lane from a lane that ends
                                  ///< [m/s^2], key mandatory_bias_mps2
  /// Bumper gap to the new leader and follower [m], key min_change_gap_m.
  double min_change_gap = 2.0;
  /// [s] between a driver's MOBIL evaluations, key decision_period_s.
  double decision_period = 1.0;
  /// No new change this soon after the last one ended [s], key min_time_between_changes_s.
  double min_time_between_changes = 4.0;
  bool anticipate_mergers = true;  ///< key anticipate_mergers

  // ---- Perception.
  /// Reach into a lane that makes a member of it [m], key lane_overlap_m.
  double lane_overlap = 0.3;
  double cut_in_anticipation = 1.0;  ///< [s], key cut_in_anticipation_s
  /// A lane is usable while at least this wide [m] (the end of an on-ramp's taper), key
  /// usable_lane_width_m.
  double usable_lane_width = 2.3;

  // ---- Yielding to mergers (models/yielding.h; issue 22).
  bool yielding = true;  ///< key yielding
  /// The deceleration a driver accepts to let a signalling merger in [m/s^2], drawn per driver,
  /// key yield_decel_mps2.
  ClampedNormalDistribution yield_decel{1.5, 0.5, 0.5, 3.0};
  YieldingSettings yielding_params;  ///< keys yield_range_m ... zipper_zone_m

  /// Model-driven traffic with calibrated or fitted drivers: the scenario must bring its
  /// recording's calibration (LoadedScenario::Load with the traffic settings).
  bool NeedsCalibration() const {
    return mode != TrafficMode::kReplay && drivers != TrafficDrivers::kDrawn;
  }
  /// The IDM of a driver with the given desired speed [m/s] and headway [s].
  IdmParams Idm(double v_des, double tau) const;
  /// True if every field is usable; otherwise false with *error naming the key.
  bool IsValid(std::string* error = nullptr) const;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->VisitEnum("mode", &mode, TrafficModeNames());
    a->VisitEnum("drivers", &drivers, TrafficDriversNames());
    a->Visit("interaction_distance_m", &interaction_distance, yaml::Positive());
    a->Visit("cascade_deviation_m", &cascade_deviation, yaml::Positive());
    a->Visit("record_tracking_radps", &record_tracking, yaml::NonNegative());
    a->Visit("desired_speed_factor", &desired_speed_factor);
    a->Visit("time_headway_s", &time_headway);
    a->Visit("politeness", &politeness);
    a->Visit("lane_change_duration_s", &lane_change_duration);
    a->Visit("a_max_mps2", &a_max, yaml::Positive());
    a->Visit("comfortable_decel_mps2", &comfortable_decel, yaml::Positive());
    a->Visit("d_min_m", &d_min, yaml::NonNegative());
    a->Visit("delta", &delta, yaml::Positive());
    a->Visit("max_decel_mps2", &max_decel, yaml::Positive());
    a->Visit("b_safe_mps2", &b_safe, yaml::Positive());
    a->Visit("threshold_mps2", &threshold, yaml::NonNegative());
    a->Visit("keep_right_bias_mps2", &keep_right_bias, yaml::NonNegative());
    a->Visit("mandatory_bias_mps2", &mandatory_bias, yaml::NonNegative());
    a->Visit("min_change_gap_m", &min_change_gap, yaml::NonNegative());
    a->Visit("decision_period_s", &decision_period, yaml::Positive());
    a->Visit("min_time_between_changes_s", &min_time_between_changes, yaml::NonNegative());
    a->Visit("anticipate_mergers", &anticipate_mergers);
    a->Visit("lane_overlap_m", &lane_overlap, yaml::NonNegative());
    a->Visit("cut_in_anticipation_s", &cut_in_anticipation, yaml::NonNegative());
    a->Visit("usable_lane_width_m", &usable_lane_width, yaml::Positive());
    a->Visit("yielding", &yielding);
    a->Visit("yield_decel_mps2", &yield_decel);
    yielding_params.SerializeFields(a);
  }
};

/// `base` with the keys of `override_node` (a scenario's `traffic` mapping; absent: no change)
/// read on top, strictly. Throws yaml::YamlError naming the file, line and key for an unknown key
/// or a bad value, or when the result fails IsValid.
TrafficSettings ApplyTrafficOverride(const TrafficSettings& base,
                                     const yaml::RawNode& override_node);

}  // namespace merge
