# What the rule-based planners, MPC and OMPL share (no extra dependencies): the vehicles of a lane
# as a planner sees them, the one gap enumerator, the gap-acceptance rule, the merge scene, the
# rule-based merge policy and its forward rollout against predicted traffic.
target_sources(merge_planners PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/lane_traffic.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/gaps.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/gap_acceptance.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/merge_scene.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/merge_policy.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/rollout.cc)
