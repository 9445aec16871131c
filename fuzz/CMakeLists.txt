# libFuzzer targets (CELLPATH_BUILD_FUZZERS, clang only): one per untrusted input the server
# parses. The project's libraries are built with -fsanitize=fuzzer-no-link,address,undefined
# (the top-level CMakeLists.txt), the targets link libFuzzer's main. scripts/fuzz builds and
# runs them with the seeds of corpus/<target>/, the dictionaries of dict/ and the inputs of
# regressions/<target>/ (each once crashed a target).
function(cellpath_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} cellpath_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE CELLPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(cellpath_fuzzers ${name})
endfunction()

add_custom_target(cellpath_fuzzers)
cellpath_fuzzer(pose_csv_fuzzer LIBS cellpath_toolpath)
cellpath_fuzzer(gcode_fuzzer LIBS cellpath_toolpath)
cellpath_fuzzer(apt_cl_fuzzer LIBS cellpath_toolpath)
cellpath_fuzzer(cell_yaml_fuzzer LIBS cellpath_cell)
cellpath_fuzzer(urdf_fuzzer LIBS cellpath_robot)
cellpath_fuzzer(mesh_fuzzer LIBS cellpath_scene)
