# Small generators for fixtures (run by hand; their outputs are committed).
file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(source ${tool_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE cellpath::core ${OCTOMAP_LIBRARIES} cellpath_warnings)
endforeach()
