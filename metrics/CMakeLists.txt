# merge::metrics — per-run metrics computed from a simulation trace, the same for every planner.
file(GLOB MERGE_METRICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(merge_metrics ${MERGE_METRICS_SOURCES})
add_library(merge::metrics ALIAS merge_metrics)
target_include_directories(merge_metrics PUBLIC ${MERGE_SOURCE_ROOT})
target_link_libraries(merge_metrics PUBLIC merge::simulation)
