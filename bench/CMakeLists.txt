# The time-optimal reference (time_optimal_reference.h): a library of its own, built with the
# tests too (tests/bench) and not only with the benchmarks.
add_library(cellpath_time_optimal_reference STATIC time_optimal_reference.cc)
target_include_directories(cellpath_time_optimal_reference PUBLIC ${PROJECT_SOURCE_DIR})
# core/motion for the JointSample type only: the reference shares no code with its schedule.
target_link_libraries(cellpath_time_optimal_reference PUBLIC cellpath_motion
                      PRIVATE cellpath_warnings)
if(NOT CELLPATH_BUILD_BENCHMARKS)
  return()
endif()

# Google Benchmark programs; build with -DCELLPATH_BUILD_BENCHMARKS=ON in Release.
function(cellpath_bench name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE cellpath::core benchmark::benchmark benchmark::benchmark_main
                        cellpath_warnings)
  target_compile_definitions(${name} PRIVATE CELLPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             CELLPATH_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
endfunction()
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  if(name STREQUAL "server_load_bench")
    if(CELLPATH_BUILD_SERVER)  # a real cellpathd process, and the generated stubs
      cellpath_bench(${name})
      target_link_libraries(${name} PRIVATE cellpath_proto gRPC::grpc++)
      target_compile_definitions(${name} PRIVATE CELLPATHD="$<TARGET_FILE:cellpathd>")
      add_dependencies(${name} cellpathd)
    endif()
  elseif(name STREQUAL "time_optimal_reference_bench")
    cellpath_bench(${name})
    target_link_libraries(${name} PRIVATE cellpath_time_optimal_reference)
  elseif(name STREQUAL "server_bench")
    if(CELLPATH_BUILD_SERVER)  # a real cellpathd in process, and the generated stubs
      cellpath_bench(${name})
      target_link_libraries(${name} PRIVATE cellpath_server_lib)
    endif()
  else()
    cellpath_bench(${name})
  endif()
endforeach()

# The feed schedule's acceptance table (a program that prints it, not a Google Benchmark).
add_executable(motion_acceptance motion_acceptance.cc)
target_link_libraries(motion_acceptance PRIVATE cellpath::core cellpath_time_optimal_reference
                      cellpath_warnings)
target_compile_definitions(motion_acceptance PRIVATE CELLPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           CELLPATH_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
