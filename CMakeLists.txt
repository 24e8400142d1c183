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

# Provenance: version and git commit are baked into the binary.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  OUTPUT_VARIABLE WETPACK_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT WETPACK_GIT_COMMIT)
  set(WETPACK_GIT_COMMIT "unknown")
endif()

set(WETPACK_WARNINGS -Wall -Wextra)

file(GLOB_RECURSE WETPACK_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM WETPACK_SOURCES ${CMAKE_SOURCE_DIR}/src/main.cpp)

add_library(wetpack_core STATIC ${WETPACK_SOURCES})
target_include_directories(wetpack_core PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_include_directories(wetpack_core SYSTEM PUBLIC ${VORO_INCLUDE_DIR} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(wetpack_core PUBLIC
  WETPACK_VERSION="${PROJECT_VERSION}" WETPACK_GIT_COMMIT="${WETPACK_GIT_COMMIT}"
  WETPACK_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_compile_options(wetpack_core PRIVATE ${WETPACK_WARNINGS})
target_link_libraries(wetpack_core PUBLIC PkgConfig::PETSC MPI::MPI_CXX Eigen3::Eigen
  ${HDF5_C_LIBRARIES} ${VORO_LIBRARY})
if(WETPACK_SANITIZE)
  target_compile_options(wetpack_core PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(wetpack_core PUBLIC -fsanitize=address,undefined)
endif()

add_executable(wetpack src/main.cpp)
target_link_libraries(wetpack PRIVATE wetpack_core)
target_compile_options(wetpack PRIVATE ${WETPACK_WARNINGS})

enable_testing()
add_subdirectory(tests)
add_subdirectory(benchmarks)
