# merge::utilities — the bottom room, which every other room may use and which uses none of them:
# the strict YAML field reader (typed structs, file:line:key errors), atomic file writes, stable
# hashing and the run seeds, numeric formatting.
file(GLOB MERGE_UTILITIES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(merge_utilities ${MERGE_UTILITIES_SOURCES})
add_library(merge::utilities ALIAS merge_utilities)
# Seeds and hashes must be the same bits with every compiler and on every machine.
target_compile_options(merge_utilities PRIVATE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>)
target_include_directories(merge_utilities PUBLIC ${MERGE_SOURCE_ROOT})
target_link_libraries(merge_utilities PUBLIC yaml-cpp fmt::fmt)
