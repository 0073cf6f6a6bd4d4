# Planners. The generic ABT POMDP solver (no road knowledge) is its own target; every planner
# folder adds its sources (and its private heavy dependencies) to merge::planners through its own
# CMakeLists.txt, found here automatically: adding a planner is one folder plus one registry line
# in planners/registry.cc.
add_subdirectory(pomdp_abt/solver)

file(GLOB MERGE_PLANNERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(merge_planners ${MERGE_PLANNERS_SOURCES})
add_library(merge::planners ALIAS merge_planners)
target_include_directories(merge_planners PUBLIC ${MERGE_SOURCE_ROOT})
target_link_libraries(merge_planners PUBLIC merge::observation merge::utilities merge::models yaml-cpp)

file(GLOB MERGE_PLANNER_FOLDERS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(folder IN LISTS MERGE_PLANNER_FOLDERS)
  if(IS_DIRECTORY ${folder} AND EXISTS ${folder}/CMakeLists.txt)
    add_subdirectory(${folder})
  endif()
endforeach()
