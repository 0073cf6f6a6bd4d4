# merge::scenarios — lanelet2 map reader, ExiD recording reader, scenario definitions, simulator.
# synthetic/: the synthetic ExiD generator (location, traffic, paper scenarios, drone writer).
# mining/: the merge miner (every on-ramp merge of a dataset as a scenario) and scenario indexes.
# suite/: the scenario suite (generated locations x traffic regimes, tiers, dev/test splits).
file(GLOB MERGE_SCENARIOS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/synthetic/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/suite/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/mining/*.cc)
add_library(merge_scenarios ${MERGE_SCENARIOS_SOURCES})
add_library(merge::scenarios ALIAS merge_scenarios)
# The generated data (synthetic/, suite/) must be the same bytes with every compiler and on every
# machine: no fused multiply-adds (g++ contracts by default where the target has FMA).
target_compile_options(merge_scenarios PRIVATE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>)
target_include_directories(merge_scenarios PUBLIC ${MERGE_SOURCE_ROOT} PRIVATE ${GeographicLib_INCLUDE_DIRS})
find_package(Threads REQUIRED)
target_link_libraries(merge_scenarios PUBLIC merge::utilities merge::models merge::recordings yaml-cpp Threads::Threads PRIVATE pugixml::pugixml ${GeographicLib_LIBRARIES} fmt::fmt)

add_subdirectory(tools)
