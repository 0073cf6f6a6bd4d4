#include "planners/registry.h"

#include <stdexcept>
#include <utility>

#include "planners/idm_mobil/idm_mobil_planner.h"
#include "planners/ompl/ompl_sst_planner.h"
#include "planners/pdm_rules/pdm_rules_planner.h"
#include "planners/mpc/mpc_planner.h"
#include "planners/pomdp_abt/pomdp_abt_planner.h"
#ifdef MERGE_WITH_PYTHON
#include "planners/python/python_planner.h"
#endif

namespace merge {

// One line per planner type. A planner that is not finished is not listed here.
const std::vector<PlannerRegistration>& RegisteredPlanners() {
  // Not const: RegisterPlannerForTesting appends to it.
  static std::vector<PlannerRegistration> kPlanners = {
      {"idm_mobil", "IDM longitudinal + MOBIL mandatory merge (rule-based baseline)",
       &MakeIdmMobilPlanner},
      {"pdm_rules",
       "PDM-Closed-style rules: merge-policy proposals (gap x speed x timing) scored by rollout",
       &MakePdmRulesPlanner},
      {"ompl_sst", "OMPL SST kinodynamic space-time search (sampling-based baseline)",
       &MakeOmplSstPlanner},
      {"mpc", "receding-horizon MPC (Ceres) with the paper's reward as cost, one solve per gap",
       &MakeMpcPlanner},
      {"pomdp_abt", "the paper's POMDP solved online by ABT (Kollarcik & Hanzalek, Table 1)",
       &MakePomdpAbtPlanner},
#ifdef MERGE_WITH_PYTHON  // a build with MERGE_BUILD_PYTHON (not the sanitizer build)
      {"python", "a planner written in Python (a merge_bench.Planner subclass; params.module)",
       &MakePythonPlanner},
#endif
  };
  return kPlanners;
}

std::string RegisteredPlannerTypes() {
  std::string names;
  for (const PlannerRegistration& registration : RegisteredPlanners()) {
    names += (names.empty() ? "" : ", ") + registration.type;
  }
  return names;
}

std::unique_ptr<Planner> CreatePlanner(const std::string& type, const yaml::RawNode& params) {
  for (const PlannerRegistration& registration : RegisteredPlanners()) {
    if (registration.type == type) return registration.factory(params);
  }
  throw yaml::YamlError(params.file, params.line, params.path.empty() ? "type" : params.path,
                        "a planner type (" + RegisteredPlannerTypes() + ")", "'" + type + "'");
}

void RegisterPlannerForTesting(PlannerRegistration registration) {
  for (const PlannerRegistration& existing : RegisteredPlanners()) {
    if (existing.type == registration.type) {
      throw std::invalid_argument("RegisterPlannerForTesting: type '" + registration.type +
                                  "' is already registered");
    }
  }
  // RegisteredPlanners() refers to a non-const static vector: the cast is well-defined.
  const_cast<std::vector<PlannerRegistration>&>(RegisteredPlanners())
      .push_back(std::move(registration));
}

}  // namespace merge
