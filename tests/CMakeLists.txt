# One GoogleTest executable per core module (tests/core/<module>/*_test.cc).
set(CELLPATH_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The shared/ folder with third-party fixtures; tests that need it skip when absent")

function(cellpath_test name)
  cmake_parse_arguments(ARG "" "" "DIR;LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_DIR}/*_test.cc)
  if(NOT sources)
    return()  # no tests in this folder yet
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main
                        cellpath_warnings)
  # CELLPATH_SLOWDOWN scales the few bounds the tests put on how soon work stops (deadline,
  # cancellation, drain): sanitizers run the code 5-15 times slower.
  set(slowdown 1)
  if(CELLPATH_ENABLE_TSAN)
    set(slowdown 10)
  elseif(CELLPATH_ENABLE_SANITIZERS)
    set(slowdown 3)
  endif()
  target_compile_definitions(${name} PRIVATE
    CELLPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CELLPATH_SHARED_DIR="${CELLPATH_SHARED_DIR}"
    CELLPATH_SLOWDOWN=${slowdown})
  set(environment "")
  if(CELLPATH_ENABLE_TSAN)
    # Reports fail the test (exit code 66); the child cellpathd processes inherit this.
    set(environment ENVIRONMENT "TSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/server/\
tsan.supp ignore_noninstrumented_modules=1 exitcode=66")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ${environment})
endfunction()

cellpath_test(core_geometry_test DIR core/geometry LIBS cellpath_geometry)
cellpath_test(core_robot_test DIR core/robot LIBS cellpath_robot)
cellpath_test(core_toolpath_test DIR core/toolpath LIBS cellpath_toolpath)
cellpath_test(core_motion_test DIR core/motion LIBS cellpath_motion cellpath_cell)
cellpath_test(core_scene_test DIR core/scene LIBS cellpath_scene)
add_dependencies(core_scene_test cellpath-mesh-worker)  # the mesh sandbox's tests start it
cellpath_test(core_validate_test DIR core/validate LIBS cellpath_validate cellpath_cell)
cellpath_test(core_cell_test DIR core/cell LIBS cellpath_cell)
cellpath_test(core_spin_test DIR core/spin LIBS cellpath_spin cellpath_cell)
cellpath_test(bench_test DIR bench LIBS cellpath_time_optimal_reference)  # bench/'s libraries
if(CELLPATH_BUILD_CLI AND CELLPATH_BUILD_SERVER)
  # The cellpath binary against a real cellpathd process; the plot writer and the regress
  # comparison as libraries.
  cellpath_test(client_test DIR client LIBS cellpath_core cellpath_client_plot cellpath_client_lib)
  target_compile_definitions(client_test PRIVATE CELLPATH_CLI="$<TARGET_FILE:cellpath>"
                             CELLPATHD="$<TARGET_FILE:cellpathd>")
  target_include_directories(client_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(client_test cellpath cellpathd)
endif()
if(CELLPATH_BUILD_SERVER)
  # A real cellpathd on loopback (in process, and the binary for the signal tests), called
  # through the generated stubs.
  cellpath_test(server_test DIR server LIBS cellpath_server_lib cellpath_api)
  # GCC 12's -Wnull-dereference fires inside gRPC's inline headers (grpcpp/impl/
  # call_op_set.h, through the generic stub the health and reflection clients use): a false
  # positive in code we do not own.
  set_source_files_properties(server/health_reflection_test.cc PROPERTIES COMPILE_OPTIONS
                              $<$<CXX_COMPILER_ID:GNU>:-Wno-null-dereference>)
  target_compile_definitions(server_test PRIVATE CELLPATHD="$<TARGET_FILE:cellpathd>")
  add_dependencies(server_test cellpathd)
endif()
