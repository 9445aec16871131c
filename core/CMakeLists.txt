# cellpath_core: the domain library. One object library per module, in dependency order
# (DESIGN.md): a module may use the modules above it, never one below it. Tests of a module
# link only the modules it needs, so a module builds and tests on its own.
function(cellpath_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cc)
  if(NOT sources)
    # Header-only so far: an interface library, so dependents configure.
    add_library(cellpath_${name} INTERFACE)
    target_include_directories(cellpath_${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(cellpath_${name} INTERFACE Eigen3::Eigen absl::status absl::statusor
                          absl::strings ${ARG_DEPS})
    return()
  endif()
  add_library(cellpath_${name} STATIC ${sources})
  target_include_directories(cellpath_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(cellpath_${name} PUBLIC Eigen3::Eigen absl::status absl::statusor
                        absl::strings ${ARG_DEPS} PRIVATE cellpath_warnings ${ARG_LIBS})
endfunction()

cellpath_module(common)  # header-only: Interrupt (deadline and cancel flag)
cellpath_module(geometry)
cellpath_module(robot DEPS cellpath_geometry LIBS urdfdom::urdfdom_model)
cellpath_module(toolpath DEPS cellpath_geometry)
cellpath_module(motion DEPS cellpath_robot cellpath_toolpath)
cellpath_module(scene DEPS cellpath_robot LIBS assimp::assimp fcl ${OCTOMAP_LIBRARIES})
cellpath_module(validate DEPS cellpath_motion cellpath_scene)
cellpath_module(cell DEPS cellpath_validate LIBS yaml-cpp)
cellpath_module(spin DEPS cellpath_validate)  # the spin map (issue 15)

# The mesh sandbox's worker (core/scene/mesh_sandbox.h): parses untrusted meshes in a process
# of its own. It sits beside cellpathd in the build tree (the server looks next to itself
# first), and the library knows its build path for the tests.
set(CELLPATH_MESH_WORKER_DIR ${PROJECT_BINARY_DIR}/server)
add_executable(cellpath-mesh-worker scene/worker/mesh_worker_main.cc)
target_link_libraries(cellpath-mesh-worker PRIVATE cellpath_scene cellpath_warnings)
set_target_properties(cellpath-mesh-worker PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${CELLPATH_MESH_WORKER_DIR})
set_property(SOURCE scene/mesh_sandbox.cc APPEND PROPERTY COMPILE_DEFINITIONS
             CELLPATH_MESH_WORKER_BUILD_PATH="${CELLPATH_MESH_WORKER_DIR}/cellpath-mesh-worker")
# Whatever loads cells (the server, their tests, the benchmarks) gets the worker built.
add_dependencies(cellpath_cell cellpath-mesh-worker)

add_library(cellpath_core INTERFACE)
target_link_libraries(cellpath_core INTERFACE cellpath_common cellpath_geometry cellpath_robot
                      cellpath_toolpath cellpath_motion cellpath_scene cellpath_validate
                      cellpath_cell cellpath_spin)
add_library(cellpath::core ALIAS cellpath_core)
