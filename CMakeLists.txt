cmake_minimum_required(VERSION 3.20)
# C is enabled because FindHDF5 needs it.
project(wetpack VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(WETPACK_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)

find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "wetpack needs a parallel (MPI) HDF5: install libhdf5-openmpi-dev")
endif()
find_path(VORO_INCLUDE_DIR voro++.hh PATH_SUFFIXES voro++ REQUIRED)
find_library(VORO_LIBRARY voro++ REQUIRED)
find_package(Catch2 2 REQUIRED)

# Provenance: version and git commit are baked into the binary. The commit is read at every
# build, not only at configure time (a build after new commits used to stamp its outputs with
# the commit it was configured at), and marked "-dirty" when tracked files differ from it. The
# generated source is rewritten only when the text changes, so an unchanged commit rebuilds
# nothing.
set(WETPACK_COMMIT_SOURCE ${CMAKE_BINARY_DIR}/generated/build_commit.cpp)
set(WETPACK_COMMIT_SCRIPT ${CMAKE_BINARY_DIR}/generated/build_commit.cmake)
file(WRITE ${WETPACK_COMMIT_SCRIPT} [=[
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY "${SRC}"
  OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT commit)
  set(commit "unknown")
else()
  execute_process(COMMAND git diff --quiet HEAD -- WORKING_DIRECTORY "${SRC}"
    RESULT_VARIABLE dirty OUTPUT_QUIET ERROR_QUIET)
  if(NOT dirty EQUAL 0)
    set(commit "${commit}-dirty")
  endif()
endif()
set(text "// Generated at build time (CMakeLists.txt, provenance): the git commit of the build.\n#include \"wetpack/io/provenance.hpp\"\n\nconst char* wetpack::io::build_commit() { return \"${commit}\"; }\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
]=])
execute_process(COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${WETPACK_COMMIT_SOURCE}
  -P ${WETPACK_COMMIT_SCRIPT})
add_custom_target(wetpack_build_commit ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${WETPACK_COMMIT_SOURCE}
          -P ${WETPACK_COMMIT_SCRIPT}
  BYPRODUCTS ${WETPACK_COMMIT_SOURCE} COMMENT "" VERBATIM)

set(WETPACK_WARNINGS -Wall -Wextra)

# Layers: one static library per folder of src/, linked in one direction only (README
# "Architecture"). The folder a file sits in is the layer it builds in; what a layer may
# include is what it links, and tests/layers checks the include lines against it.
#   core        errors, Vec3, option pre-scan, processes          (no PETSc, no MPI)
#   core_petsc  WP_PETSC, log stages, OptionReader, collective checks, stop signals
#   water       grain-scale water laws                            (core only)
#   geometry    box, packing, tessellation, cell graph            (core_petsc, voro++)
#   parallel    slab decomposition, reproducible sums             (geometry)
#   dem         grains, contact laws, integrator                  (parallel)
#   transport   residual, Jacobian, time stepping                 (geometry, water)
#   mech        capillary forces on grains, quasistatic relaxation (dem, transport)
#   io          HDF5/XDMF, CSV, provenance                        (core_petsc, HDF5)
#   scene       protocols, controller, outputs                    (everything)
# core_petsc's sources sit in src/core/ beside core's; they are the ones named here. Any
# other file of src/core/ builds without PETSc or MPI include paths.
set(WETPACK_CORE_PETSC_NAMES collective.cpp options.cpp petsc_error.cpp stop_signal.cpp)

# wetpack_layer(<name> [LINK targets...]): the static library wetpack_<name> from
# src/<name>/*.cpp (or SOURCES), with the project's include directory and warnings.
function(wetpack_layer name)
  cmake_parse_arguments(LAYER "" "" "SOURCES;LINK" ${ARGN})
  if(NOT LAYER_SOURCES)
    file(GLOB LAYER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  endif()
  add_library(wetpack_${name} STATIC ${LAYER_SOURCES})
  target_include_directories(wetpack_${name} PUBLIC ${CMAKE_SOURCE_DIR}/include)
  target_compile_options(wetpack_${name} PRIVATE ${WETPACK_WARNINGS})
  target_link_libraries(wetpack_${name} PUBLIC ${LAYER_LINK})
  if(WETPACK_SANITIZE)
    target_compile_options(wetpack_${name} PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(wetpack_${name} PUBLIC -fsanitize=address,undefined)
  endif()
endfunction()

file(GLOB WETPACK_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/core/*.cpp)
set(WETPACK_CORE_PETSC_SOURCES)
foreach(name IN LISTS WETPACK_CORE_PETSC_NAMES)
  list(REMOVE_ITEM WETPACK_CORE_SOURCES ${CMAKE_SOURCE_DIR}/src/core/${name})
  list(APPEND WETPACK_CORE_PETSC_SOURCES ${CMAKE_SOURCE_DIR}/src/core/${name})
endforeach()

wetpack_layer(core SOURCES ${WETPACK_CORE_SOURCES})
wetpack_layer(core_petsc SOURCES ${WETPACK_CORE_PETSC_SOURCES}
  LINK wetpack_core PkgConfig::PETSC MPI::MPI_CXX)
file(GLOB WETPACK_WATER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/water/*.cpp)
wetpack_layer(water SOURCES ${WETPACK_WATER_SOURCES} LINK wetpack_core Eigen3::Eigen)
wetpack_layer(geometry LINK wetpack_core_petsc ${VORO_LIBRARY})
target_include_directories(wetpack_geometry SYSTEM PUBLIC ${VORO_INCLUDE_DIR})
wetpack_layer(parallel LINK wetpack_core_petsc wetpack_geometry)
wetpack_layer(dem LINK wetpack_core_petsc wetpack_geometry wetpack_parallel)
# The DEM force loop: sqrt of a non-negative number needs no errno check (results unchanged).
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/dem/dem_solver.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
wetpack_layer(transport LINK wetpack_core_petsc wetpack_geometry wetpack_water wetpack_parallel)
wetpack_layer(mech LINK wetpack_core_petsc wetpack_water wetpack_geometry wetpack_parallel
  wetpack_dem wetpack_transport)
wetpack_layer(io LINK wetpack_core_petsc ${HDF5_C_LIBRARIES})
target_include_directories(wetpack_io SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(wetpack_io PUBLIC
  WETPACK_VERSION="${PROJECT_VERSION}" WETPACK_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_sources(wetpack_io PRIVATE ${WETPACK_COMMIT_SOURCE})
add_dependencies(wetpack_io wetpack_build_commit)
wetpack_layer(scene LINK wetpack_core_petsc wetpack_water wetpack_geometry wetpack_parallel
  wetpack_dem wetpack_transport wetpack_mech wetpack_io)

# Everything, for the executable, the tests and the benchmarks.
add_library(wetpack_all INTERFACE)
target_link_libraries(wetpack_all INTERFACE wetpack_scene Eigen3::Eigen)

add_executable(wetpack src/main.cpp)
# Generator of the committed exact-bridge table (src/water/exact_bridge_table.inc); not built
# by default: `cmake --build build --target wetpack_make_bridge_table`, then
# `build/wetpack_make_bridge_table > src/water/exact_bridge_table.inc` (about 25 min, one core).
add_executable(wetpack_make_bridge_table EXCLUDE_FROM_ALL tools/make_bridge_table.cpp)
target_link_libraries(wetpack_make_bridge_table PRIVATE wetpack_water)
target_link_libraries(wetpack PRIVATE wetpack_all)
target_compile_options(wetpack PRIVATE ${WETPACK_WARNINGS})

enable_testing()
add_subdirectory(tests)
add_subdirectory(benchmarks)
