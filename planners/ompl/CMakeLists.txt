# The OMPL sampling-based kinodynamic baseline ("ompl_sst"). OMPL (Debian libompl-dev) stays
# PRIVATE to merge::planners: no OMPL header appears in a header of this folder. Debian's
# omplConfig.cmake exports OMPL_INCLUDE_DIRS and OMPL_LIBRARIES (libompl plus the Boost
# serialization/filesystem/system and ODE libraries it links against).
find_package(ompl REQUIRED)
target_sources(merge_planners PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/space_time_merge.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ompl_sst_params.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ompl_sst_phases.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ompl_sst_search.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ompl_sst_fallback.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ompl_sst_planner.cc)
target_include_directories(merge_planners SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(merge_planners PRIVATE ${OMPL_LIBRARIES})
