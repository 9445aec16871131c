# cellpath_proto: the generated C++ of the public API (package cellpath.v1).
include(${PROJECT_SOURCE_DIR}/cmake/proto.cmake)
cellpath_proto_library(cellpath_proto ROOT ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOS cellpath/v1/types.proto cellpath/v1/cell_service.proto
         cellpath/v1/trajectory_service.proto cellpath/v1/kinematics_service.proto)

# cellpath_api: hand-written helpers on those types that the client and the server's tests
# share.
add_library(cellpath_api STATIC joint_sample_chunks.cc)
target_include_directories(cellpath_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cellpath_api PUBLIC cellpath_proto PRIVATE cellpath_warnings)
