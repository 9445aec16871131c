# The plot writer is a library of its own (it needs only abseil), shared by the client and
# its tests.
add_library(cellpath_client_plot STATIC plot.cc)
target_include_directories(cellpath_client_plot PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cellpath_client_plot PUBLIC absl::status absl::strings
                      PRIVATE cellpath_warnings)

# cellpath: a gRPC client of cellpathd; it needs the generated API, not core/.
file(GLOB client_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM client_sources ${CMAKE_CURRENT_SOURCE_DIR}/plot.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(cellpath_client_lib STATIC ${client_sources})
target_include_directories(cellpath_client_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cellpath_client_lib PUBLIC cellpath_proto cellpath_api cellpath_client_plot
                      gRPC::grpc++ PRIVATE cellpath_warnings)
add_executable(cellpath main.cc)
target_link_libraries(cellpath PRIVATE cellpath_client_lib cellpath_warnings)
