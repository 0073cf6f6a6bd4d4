#include "planners/python/python_planner.h"

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <pybind11/pybind11.h>

#include "planners/python/python_convert.h"
#include "planners/python/python_runtime.h"
#include "planners/registry.h"
#include "simulation/observation_features.h"

namespace py = pybind11;

namespace merge {
namespace {

struct PythonObservationSettings {
  int nearest_vehicles = 8;
  int lane_samples = 10;
  double lane_sample_spacing = 10.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("nearest_vehicles", &nearest_vehicles, yaml::InRange{0.0, 1000.0});
    a->Visit("lane_samples", &lane_samples, yaml::InRange{0.0, 10000.0});
    a->Visit("lane_sample_spacing_m", &lane_sample_spacing, yaml::Positive(), yaml::Finite());
  }
};

struct PythonPlannerParams {
  std::string module;                    ///< "package.module:ClassName"
  std::vector<std::string> python_path;  ///< folders for sys.path, relative to the config file
  yaml::RawNode params;                  ///< the class's own parameters, passed as a dict
  PythonObservationSettings observation;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("module", &module, yaml::Required(), yaml::NonEmpty());
    a->Visit("python_path", &python_path);
    a->Visit("params", &params);
    a->Visit("observation", &observation);
  }
};

// Owns a Python object; takes the GIL to let it go (a planner may die on any thread).
class PyRef {
 public:
  PyRef() = default;
  explicit PyRef(py::object object) : object_(std::move(object)) {}
  PyRef(const PyRef&) = delete;
  PyRef& operator=(const PyRef&) = delete;
  ~PyRef() { Reset(); }
  void Reset() {
    if (!object_) return;
    py::gil_scoped_acquire gil;
    object_ = py::object();
  }
  void Set(py::object object) {
    Reset();
    object_ = std::move(object);
  }
  const py::object& get() const { return object_; }

 private:
  py::object object_;
};

// Python's message for the exception being handled, with its traceback.
std::string Describe(const py::error_already_set& error) { return error.what(); }

class PythonPlanner final : public Planner {
 public:
  PythonPlanner(PythonPlannerParams params, py::object cls, py::object params_dict)
      : params_(std::move(params)) {
    features_.nearest_vehicles = params_.observation.nearest_vehicles;
    features_.lane_samples = params_.observation.lane_samples;
    features_.lane_sample_spacing = params_.observation.lane_sample_spacing;
    class_.Set(std::move(cls));
    params_dict_.Set(std::move(params_dict));
  }

  std::string type() const override { return "python"; }
  // gil_wait_ms, and whatever the Python planner's plan() returns as its stats: the Python API
  // names them in the returned dict, not up front.
  std::vector<std::string> StatKeys() const override { return {"gil_wait_ms", "*"}; }

 protected:
  void DoReset(std::uint64_t seed, const ScenarioContext& context) override {
    reset_error_.clear();
    py::gil_scoped_acquire gil;
    try {
      const py::module_ planner_module = py::module_::import("merge_bench.planner");
      // A fresh instance per run: nothing a planner keeps leaks into the next run.
      instance_.Set(class_.get()(params_dict_.get()));
      const py::object python_context = planner_module.attr("Context")(
          py::arg("scenario_name") = context.scenario_name,
          py::arg("target_lane") = context.target_lane,
          py::arg("control_period_s") = context.control_period,
          py::arg("a_min") = context.limits.a_min, py::arg("a_max") = context.limits.a_max,
          py::arg("dtheta_max") = context.limits.dtheta_max,
          py::arg("ego_length") = context.ego_length, py::arg("ego_width") = context.ego_width,
          py::arg("budget_ms") = context.budget_ms,
          py::arg("nearest_vehicles") = features_.nearest_vehicles,
          py::arg("lane_samples") = features_.lane_samples,
          py::arg("lane_sample_spacing_m") = features_.lane_sample_spacing);
      budget_class_.Set(planner_module.attr("Budget"));
      instance_.get().attr("reset")(py::int_(seed), python_context);
    } catch (const py::error_already_set& error) {
      // Not thrown here: the runner has no row for a run whose Reset throws. The run's first
      // call reports it, so the run is a planner_error row with Python's message.
      reset_error_ = "python planner reset: " + Describe(error);
      instance_.Set(py::object());
    }
  }

  PlanResult DoPlan(const Observation& observation, const PlanningBudget& budget) override {
    if (!reset_error_.empty()) throw std::runtime_error(reset_error_);
    const ObservationFeatures features = EncodeObservation(observation, features_);
    const auto wait_start = std::chrono::steady_clock::now();
    py::gil_scoped_acquire gil;
    const double gil_wait_ms = std::chrono::duration<double, std::milli>(
                                   std::chrono::steady_clock::now() - wait_start)
                                   .count();
    PlanResult result;
    try {
      py::dict python_observation = python::FeaturesToPython(features, features_);
      python_observation["time"] = observation.time;
      const double deadline_s =
          std::chrono::duration<double>(budget.Deadline().time_since_epoch()).count();
      const py::object python_budget = budget_class_.get()(py::arg("time_ms") = budget.time_ms,
                                                           py::arg("deadline") = deadline_s);
      const py::object returned = instance_.get().attr("plan")(python_observation, python_budget);
      py::object control = returned;
      if (py::isinstance<py::tuple>(returned) && py::len(returned) == 3) {
        const py::tuple items = returned.cast<py::tuple>();
        control = py::make_tuple(items[0], items[1]);
        if (!py::isinstance<py::dict>(items[2])) {
          throw std::invalid_argument(
              "plan() returned a third element that is not a dict of stats");
        }
        for (const auto& [key, value] : items[2].cast<py::dict>()) {
          result.stats[py::str(key).cast<std::string>()] = value.cast<double>();
        }
      }
      result.control = python::ControlFromPython(control, "plan()'s return value");
    } catch (const py::error_already_set& error) {
      throw std::runtime_error("python planner: " + Describe(error));
    }
    result.stats["gil_wait_ms"] = gil_wait_ms;
    return result;
  }

 private:
  PythonPlannerParams params_;
  ObservationFeatureSettings features_;
  PyRef class_;
  PyRef params_dict_;
  PyRef instance_;
  PyRef budget_class_;
  std::string reset_error_;  // what the last Reset raised ("" if nothing)
};

}  // namespace

std::unique_ptr<Planner> MakePythonPlanner(const yaml::RawNode& raw) {
  PythonPlannerParams params = ReadPlannerParams<PythonPlannerParams>(raw);
  const std::string where = (raw.path.empty() ? std::string("params") : raw.path) + ".module";
  const auto colon = params.module.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == params.module.size()) {
    throw yaml::YamlError(raw.file, raw.line, where, "\"package.module:ClassName\"",
                          "'" + params.module + "'");
  }
  const std::string module_name = params.module.substr(0, colon);
  const std::string class_name = params.module.substr(colon + 1);
  const std::filesystem::path base = std::filesystem::path(raw.file).parent_path();

  python::EnsureInterpreter();
  py::gil_scoped_acquire gil;
  try {
    py::list sys_path = py::module_::import("sys").attr("path");
    for (const std::string& folder : params.python_path) {
      const std::filesystem::path path = std::filesystem::path(folder).is_absolute()
                                             ? std::filesystem::path(folder)
                                             : base / folder;
      const py::str entry(std::filesystem::absolute(path).lexically_normal().string());
      if (!sys_path.contains(entry)) sys_path.insert(0, entry);
    }
    py::object cls = py::module_::import(module_name.c_str()).attr(class_name.c_str());
    for (const char* method : {"reset", "plan"}) {
      if (!py::hasattr(cls, method)) {
        throw yaml::YamlError(raw.file, raw.line, where,
                              "a class with reset(seed, context) and plan(observation, budget)",
                              "'" + params.module + "' without " + method + "()");
      }
    }
    py::object params_dict = python::FromYaml(params.params.node);
    if (params_dict.is_none()) params_dict = py::dict();
    // Construct one instance now so a constructor that rejects its params fails at load.
    cls(params_dict);
    return std::make_unique<PythonPlanner>(std::move(params), std::move(cls),
                                           std::move(params_dict));
  } catch (const py::error_already_set& error) {
    throw yaml::YamlError(raw.file, raw.line, where, "an importable Python class taking its params",
                          "'" + params.module + "': " + Describe(error));
  }
}

}  // namespace merge
