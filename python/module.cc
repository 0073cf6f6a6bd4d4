// merge_bench._core: the C++ side of the merge_bench Python package (issue 21). The package's
// Python files (merge_bench/*.py) wrap it: merge_bench.Env is the Gymnasium-shaped environment,
// merge_bench.Planner the base class of Python planners. Errors reach Python as exceptions:
// std::invalid_argument and yaml::YamlError as ValueError, std::logic_error as RuntimeError.

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "experiments/experiment_config.h"
#include "metrics/run_metrics.h"
#include "planners/python/python_convert.h"
#include "python/env_core.h"
#include "scenarios/scenario.h"
#include "simulation/traffic_model.h"

namespace py = pybind11;

namespace merge::python {
namespace {

template <std::size_t N>
py::tuple Names(const std::array<const char*, N>& names) {
  py::tuple tuple(N);
  for (std::size_t i = 0; i < N; ++i) tuple[i] = py::str(names[i]);
  return tuple;
}

// Runs `body`, turning merge-bench's configuration errors into ValueError.
template <typename F>
auto Checked(F&& body) {
  try {
    return body();
  } catch (const yaml::YamlError& error) {
    throw py::value_error(error.what());
  }
}

PomdpAbtRewardSettings ReadReward(const py::object& reward) {
  PomdpAbtRewardSettings settings;
  if (reward.is_none()) return settings;
  yaml::RawNode raw{ToYaml(reward, "reward"), "<Env reward>", "reward", 0};
  yaml::LoadRawNode(raw, &settings);
  return settings;
}

ObservationFeatureSettings Features(int nearest_vehicles, int lane_samples, double spacing) {
  if (nearest_vehicles < 0 || lane_samples < 0 || !(spacing > 0.0) || !std::isfinite(spacing)) {
    throw py::value_error(
        "nearest_vehicles and lane_samples must be >= 0, lane_sample_spacing_m a positive number");
  }
  return ObservationFeatureSettings{nearest_vehicles, lane_samples, spacing};
}

// The environment on `spec`'s scenario; a recording or map that does not load is a ValueError.
std::unique_ptr<EnvCore> EnvOn(const ScenarioSpec& spec, EnvOptions options) {
  std::shared_ptr<const LoadedScenario> scenario;
  try {
    RecordingCache recordings;
    scenario = LoadedScenario::Load(spec, &recordings, options.settings.traffic);
  } catch (const std::runtime_error& error) {
    throw py::value_error(error.what());
  }
  return std::make_unique<EnvCore>(std::move(scenario), std::move(options));
}

std::unique_ptr<EnvCore> MakeEnv(const std::string& scenario_file, std::uint64_t seed,
                                 const std::string& traffic, double control_period_s,
                                 const py::object& reward, int nearest_vehicles, int lane_samples,
                                 double lane_sample_spacing_m) {
  return Checked([&] {
    EnvOptions options;
    options.seed = seed;
    const auto mode = ParseTrafficMode(traffic);
    if (!mode) {
      throw py::value_error("traffic must be \"replay\", \"reactive\" or \"hybrid\", got \"" +
                            traffic + "\"");
    }
    options.settings.traffic.mode = *mode;
    if (!(control_period_s > 0.0) || !std::isfinite(control_period_s)) {
      throw py::value_error("control_period_s must be a positive number");
    }
    options.settings.control_period = control_period_s;
    options.reward = ReadReward(reward);
    options.features = Features(nearest_vehicles, lane_samples, lane_sample_spacing_m);
    return EnvOn(LoadScenario(scenario_file), std::move(options));
  });
}

// The settings of one planner variant of an experiment config, on one of its scenarios.
std::unique_ptr<EnvCore> MakeEnvFromExperiment(const std::string& config_file,
                                               const std::string& scenario_name,
                                               const std::string& planner_name,
                                               const py::object& reward, int nearest_vehicles,
                                               int lane_samples, double lane_sample_spacing_m) {
  return Checked([&] {
    const ExperimentConfig config = LoadExperimentConfig(config_file);
    const ScenarioSpec* spec = nullptr;
    std::string names;
    for (const ScenarioSpec& s : config.scenarios) {
      names += (names.empty() ? "" : ", ") + s.name;
      if (scenario_name.empty() ? spec == nullptr : s.name == scenario_name) spec = &s;
    }
    if (spec == nullptr) {
      throw py::value_error(config_file + ": no scenario '" + scenario_name + "' (" + names + ")");
    }
    const PlannerVariant* variant = nullptr;
    names.clear();
    for (const PlannerVariant& v : config.variants) {
      if (v.is_human()) continue;
      names += (names.empty() ? "" : ", ") + v.name;
      if (planner_name.empty() ? variant == nullptr : v.name == planner_name) variant = &v;
    }
    if (variant == nullptr) {
      throw py::value_error(config_file + ": no planner variant '" + planner_name + "' (" + names +
                            ")");
    }
    EnvOptions options;
    options.seed = config.seed;
    options.settings = variant->simulation;
    options.settings.control_period = variant->control_period;
    options.reward = ReadReward(reward);
    options.features = Features(nearest_vehicles, lane_samples, lane_sample_spacing_m);
    return EnvOn(*spec, std::move(options));
  });
}

py::dict MetricsDict(const RunMetrics& metrics) {
  py::dict out;
  for (const auto& [name, text] : MetricsColumns(metrics)) {
    const std::optional<double> number = ParseMetricNumber(text);
    if (number && name != "outcome") {
      out[py::str(name)] = *number;
    } else {
      out[py::str(name)] = text;
    }
  }
  return out;
}

// The ego per frame: the columns of the runner's <stem>_run<k>.csv trace.
py::array_t<double> EgoTrace(const SimulationTrace& trace) {
  py::array_t<double> out(
      {static_cast<py::ssize_t>(trace.ego.size()), static_cast<py::ssize_t>(12)});
  auto view = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < trace.ego.size(); ++i) {
    const EgoSample& s = trace.ego[i];
    const double row[12] = {s.t, s.x, s.y, s.heading, s.v, s.a, s.dtheta,
                            static_cast<double>(s.lane), s.p, s.d, s.length, s.width};
    for (int j = 0; j < 12; ++j) view(static_cast<py::ssize_t>(i), j) = row[j];
  }
  return out;
}

}  // namespace
}  // namespace merge::python

PYBIND11_MODULE(_core, m) {
  using merge::python::EnvCore;
  namespace mp = merge::python;
  m.doc() = "merge-bench's C++ core: the closed-loop simulation behind merge_bench.Env";
  m.attr("EGO_FEATURES") = mp::Names(merge::EgoFeatureNames());
  m.attr("VEHICLE_FEATURES") = mp::Names(merge::VehicleFeatureNames());
  m.attr("LANE_FEATURES") = mp::Names(merge::LaneFeatureNames());
  m.attr("EGO_TRACE_COLUMNS") = py::make_tuple("t", "x", "y", "heading", "v", "a", "dtheta",
                                               "lane", "p", "d", "length", "width");
  m.attr("FEATURE_DISTANCE_CAP") = merge::kFeatureDistanceCap;

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const std::logic_error& e) {
      if (dynamic_cast<const std::invalid_argument*>(&e) != nullptr) {
        PyErr_SetString(PyExc_ValueError, e.what());
      } else {
        PyErr_SetString(PyExc_RuntimeError, e.what());
      }
    }
  });

  py::class_<EnvCore>(m, "EnvCore")
      .def(py::init(&mp::MakeEnv), py::arg("scenario"), py::arg("seed"), py::arg("traffic"),
           py::arg("control_period_s"), py::arg("reward"), py::arg("nearest_vehicles"),
           py::arg("lane_samples"), py::arg("lane_sample_spacing_m"))
      .def_static("from_experiment", &mp::MakeEnvFromExperiment, py::arg("config"),
                  py::arg("scenario"), py::arg("planner"), py::arg("reward"),
                  py::arg("nearest_vehicles"), py::arg("lane_samples"),
                  py::arg("lane_sample_spacing_m"))
      .def(
          "reset",
          [](EnvCore& env, std::uint64_t seed, int run) {
            const merge::ObservationFeatures features = env.Reset(seed, run);
            return mp::FeaturesToPython(features, env.options().features);
          },
          py::arg("seed"), py::arg("run"))
      .def(
          "step",
          [](EnvCore& env, py::handle action) {
            const merge::EgoControl control = mp::ControlFromPython(action, "the action");
            EnvCore::StepResult result = env.Step(control);
            return py::make_tuple(mp::FeaturesToPython(result.observation, env.options().features),
                                  result.reward, result.terminated, result.truncated);
          },
          py::arg("action"))
      .def("metrics", [](const EnvCore& env) { return mp::MetricsDict(env.Metrics()); })
      .def("ego_trace", [](const EnvCore& env) { return mp::EgoTrace(env.trace()); })
      .def("termination",
           [](const EnvCore& env) { return std::string(merge::ToString(env.trace().termination)); })
      .def(
          "native_steps",
          [](EnvCore& env, int steps, double a, double dtheta) {
            // The same work as Env.step without Python (the step benchmark's reference): apply,
            // simulate one control period, reward, encode the observation; reset at the end.
            double seconds = 0.0;
            double sink = 0.0;
            {
              py::gil_scoped_release release;
              const auto start = std::chrono::steady_clock::now();
              for (int i = 0; i < steps; ++i) {
                if (env.done()) env.Reset(env.seed(), env.run());
                const EnvCore::StepResult result = env.Step({a, dtheta});
                sink += result.reward + result.observation.ego[0];
              }
              seconds =
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            }
            return py::make_tuple(seconds, sink);
          },
          py::arg("steps"), py::arg("a"), py::arg("dtheta"))
      .def_property_readonly("done", &EnvCore::done)
      .def_property_readonly("started", &EnvCore::started)
      .def_property_readonly("steps", &EnvCore::steps)
      .def_property_readonly("seed", &EnvCore::seed)
      .def_property_readonly("run", &EnvCore::run)
      .def_property_readonly("observation_seed", &EnvCore::observation_seed)
      .def_property_readonly("traffic_seed", &EnvCore::traffic_seed)
      .def_property_readonly("experiment_seed",
                             [](const EnvCore& env) { return env.options().seed; })
      .def_property_readonly("scenario_name",
                             [](const EnvCore& env) { return env.scenario().spec().name; })
      .def_property_readonly("duration_s",
                             [](const EnvCore& env) { return env.scenario().spec().duration_s; })
      .def_property_readonly("target_lane",
                             [](const EnvCore& env) { return env.scenario().target_lane(); })
      .def_property_readonly("ego_length",
                             [](const EnvCore& env) { return env.scenario().ego_length(); })
      .def_property_readonly("ego_width",
                             [](const EnvCore& env) { return env.scenario().ego_width(); })
      .def_property_readonly("traffic",
                             [](const EnvCore& env) {
                               return std::string(merge::ToString(
                                   merge::ApplyTrafficOverride(env.options().settings.traffic,
                                                               env.scenario().spec().traffic)
                                       .mode));
                             })
      .def_property_readonly(
          "control_period_s",
          [](const EnvCore& env) {
            // The simulator holds a control for a whole number of frames.
            const double dt = env.scenario().frame_period();
            return std::max(1L, std::lround(env.options().settings.control_period / dt)) * dt;
          })
      .def_property_readonly("limits",
                             [](const EnvCore& env) {
                               const merge::VehicleLimits& l = env.options().settings.limits;
                               return py::make_tuple(l.a_min, l.a_max, l.dtheta_max);
                             })
      .def_property_readonly(
          "nearest_vehicles",
          [](const EnvCore& env) { return env.options().features.nearest_vehicles; })
      .def_property_readonly("lane_samples",
                             [](const EnvCore& env) { return env.options().features.lane_samples; })
      .def_property_readonly("lane_sample_spacing_m", [](const EnvCore& env) {
        return env.options().features.lane_sample_spacing;
      });
}
