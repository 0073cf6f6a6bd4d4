# The paper's POMDP-ABT merging planner ("pomdp_abt"): the merging POMDP model on top of the
# generic ABT solver (merge::abt_solver, added by planners/CMakeLists.txt; not added again here).
target_sources(merge_planners PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/lane_tables.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/merging_model.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/merging_model_step.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/paper_reward.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pomdp_abt_params.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pomdp_abt_planner.cc)
target_link_libraries(merge_planners PUBLIC merge::abt_solver PRIVATE TBB::tbb)
