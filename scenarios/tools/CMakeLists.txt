# Command-line tools for researchers working with maps and recordings.
foreach(tool_source IN ITEMS merge_map_info generate_synthetic_exid mine_merges generate_suite)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool_source}.cc)
    add_executable(${tool_source} ${tool_source}.cc)
    target_link_libraries(${tool_source} PRIVATE merge::scenarios CLI11::CLI11 fmt::fmt)
  endif()
endforeach()
