file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(cellpath ${cli_sources})
target_link_libraries(cellpath PRIVATE cellpath::core cellpath_warnings)
