# The layers the build enforces (README "Architecture").
#
# layers_water_core_build: src/water/ and core's PETSc-free files of src/core/, compiled and
# linked by the plain system compiler with no include path but include/ and Eigen's headers
# (no PETSc, MPI or HDF5) into a tiny program; layers_water_core_run runs it (one Soulié force).
# layers_includes: every #include "wetpack/<layer>/..." in src/ and include/ names a layer
# the including folder links (check_includes.cmake).
set(WETPACK_STANDALONE ${CMAKE_CURRENT_BINARY_DIR}/water_without_petsc)
add_test(NAME layers_water_core_build
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -O0 -Wall -Wextra -I${CMAKE_SOURCE_DIR}/include
          -isystem ${EIGEN3_INCLUDE_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/water_without_petsc.cpp ${WETPACK_CORE_SOURCES}
          ${WETPACK_WATER_SOURCES} -o ${WETPACK_STANDALONE})
set_tests_properties(layers_water_core_build PROPERTIES TIMEOUT 120
  FIXTURES_SETUP water_without_petsc)
add_test(NAME layers_water_core_run COMMAND ${WETPACK_STANDALONE})
set_tests_properties(layers_water_core_run PROPERTIES TIMEOUT 20
  FIXTURES_REQUIRED water_without_petsc PASS_REGULAR_EXPRESSION "without PETSc, MPI or HDF5")

add_test(NAME layers_includes
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.cmake)
set_tests_properties(layers_includes PROPERTIES TIMEOUT 60)
