#pragma once
// Conversions between merge-bench's C++ values and Python objects, shared by the Python planner
// (run_experiment) and the merge_bench module (issue 21). Call with the GIL held.

#include <map>
#include <string>

#include <pybind11/pybind11.h>
#include <yaml-cpp/yaml.h>

#include "simulation/observation_features.h"

namespace merge::python {

/// A YAML value as Python: mappings become dicts, sequences lists, scalars int, float, bool,
/// None or str (a quoted scalar stays a str).
pybind11::object FromYaml(const YAML::Node& node);

/// A Python value (dict, list, tuple, str, int, float, bool, None) as YAML; throws
/// std::invalid_argument naming `where` for anything else.
YAML::Node ToYaml(pybind11::handle value, const std::string& where);

/// The observation arrays: {"ego": (kEgoFeatures,), "vehicles": (K, kVehicleFeatures),
/// "lanes": (2, M, kLaneFeatures)}, float64 numpy arrays owning their data.
pybind11::dict FeaturesToPython(const ObservationFeatures& features,
                                const ObservationFeatureSettings& settings);

/// A control (a [m/s^2], dtheta [rad]) from a sequence or array of two finite numbers. Throws
/// std::invalid_argument, naming `what`, for another shape, a non-number or a NaN / inf.
EgoControl ControlFromPython(pybind11::handle value, const std::string& what);

}  // namespace merge::python
