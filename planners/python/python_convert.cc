#include "planners/python/python_convert.h"

#include <cmath>
#include <stdexcept>

#include <pybind11/numpy.h>

namespace py = pybind11;

namespace merge::python {

py::object FromYaml(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return py::none();
  if (node.IsMap()) {
    py::dict dict;
    for (const auto& item : node)
      dict[py::str(item.first.as<std::string>())] = FromYaml(item.second);
    return dict;
  }
  if (node.IsSequence()) {
    py::list list;
    for (const auto& item : node) list.append(FromYaml(item));
    return list;
  }
  const std::string text = node.Scalar();
  if (node.Tag() == "!") return py::str(text);  // quoted: a string whatever it reads like
  long long integer = 0;
  if (YAML::convert<long long>::decode(node, integer)) return py::int_(integer);
  double number = 0.0;
  if (YAML::convert<double>::decode(node, number)) return py::float_(number);
  bool flag = false;
  if (YAML::convert<bool>::decode(node, flag)) return py::bool_(flag);
  return py::str(text);
}

YAML::Node ToYaml(py::handle value, const std::string& where) {
  if (value.is_none()) return YAML::Node(YAML::NodeType::Null);
  if (py::isinstance<py::bool_>(value)) return YAML::Node(value.cast<bool>());
  if (py::isinstance<py::int_>(value)) return YAML::Node(value.cast<long long>());
  if (py::isinstance<py::float_>(value)) return YAML::Node(value.cast<double>());
  if (py::isinstance<py::str>(value)) return YAML::Node(value.cast<std::string>());
  if (py::isinstance<py::dict>(value)) {
    YAML::Node map(YAML::NodeType::Map);
    for (const auto& [key, item] : value.cast<py::dict>()) {
      const std::string name = py::str(key).cast<std::string>();
      map[name] = ToYaml(item, where + "." + name);
    }
    return map;
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    YAML::Node sequence(YAML::NodeType::Sequence);
    std::size_t i = 0;
    for (const auto& item : value)
      sequence.push_back(ToYaml(item, where + "[" + std::to_string(i++) + "]"));
    return sequence;
  }
  throw std::invalid_argument(where + ": expected a dict, list, str, number, bool or None, got " +
                              py::str(py::type::of(value).attr("__name__")).cast<std::string>());
}

py::dict FeaturesToPython(const ObservationFeatures& features,
                          const ObservationFeatureSettings& settings) {
  const auto k = static_cast<py::ssize_t>(settings.nearest_vehicles);
  const auto m = static_cast<py::ssize_t>(settings.lane_samples);
  py::array_t<double> ego(kEgoFeatures, features.ego.data());
  py::array_t<double> vehicles({k, static_cast<py::ssize_t>(kVehicleFeatures)},
                               features.vehicles.data());
  py::array_t<double> lanes(
      {static_cast<py::ssize_t>(2), m, static_cast<py::ssize_t>(kLaneFeatures)},
      features.lanes.data());
  py::dict out;
  out["ego"] = std::move(ego);
  out["vehicles"] = std::move(vehicles);
  out["lanes"] = std::move(lanes);
  return out;
}

EgoControl ControlFromPython(py::handle value, const std::string& what) {
  const auto fail = [&](const std::string& why) {
    throw std::invalid_argument(what + " must be (a, dtheta): two finite numbers; " + why);
  };
  py::array_t<double, py::array::forcecast> array;
  try {
    array = py::array_t<double, py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
    array = py::array_t<double, py::array::forcecast>();
  }
  if (!array) {
    fail("got " + py::repr(value).cast<std::string>());
  }
  if (array.ndim() != 1 || array.shape(0) != 2) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < array.ndim(); ++i)
      shape += (i ? ", " : "") + std::to_string(array.shape(i));
    fail("got shape " + shape + (array.ndim() == 1 ? ",)" : ")"));
  }
  const EgoControl control{array.at(0), array.at(1)};
  if (!std::isfinite(control.a) || !std::isfinite(control.dtheta)) {
    fail("got a = " + std::to_string(control.a) + ", dtheta = " + std::to_string(control.dtheta));
  }
  return control;
}

}  // namespace merge::python
