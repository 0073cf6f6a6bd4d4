# The PDM-Closed-style rule planner ("pdm_rules"): proposals of the shared merge policy
# (planners/common) scored by forward simulation. No extra dependencies.
target_sources(merge_planners PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/pdm_rules_planner.cc)
