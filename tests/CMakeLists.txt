# Test layers (see README "Tests"):
#   unit/          pure functions, derivative checks
#   verification/  closed forms, conservation, convergence order
#   mpi/           distributed cases, each run at 1, 2 and 3 ranks
#   regression/    reduced scenes through the wetpack executable
include(Catch)

set(WETPACK_MPIEXEC ${MPIEXEC_EXECUTABLE} --oversubscribe)
# Running as root (CI, containers) needs Open MPI's explicit consent.
set(WETPACK_MPI_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")

file(GLOB SERIAL_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/verification/*.cpp)
add_executable(wetpack_tests test_main.cpp ${SERIAL_TEST_SOURCES})
target_link_libraries(wetpack_tests PRIVATE wetpack_all Catch2::Catch2)
target_include_directories(wetpack_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(wetpack_tests PRIVATE ${WETPACK_WARNINGS})
# A case that needs ../shared prints "SKIPPED:" when it is absent; ctest reports it skipped.
catch_discover_tests(wetpack_tests
  PROPERTIES ENVIRONMENT "${WETPACK_MPI_ENV};WETPACK_SHARED_DIR=${CMAKE_SOURCE_DIR}/../shared"
             SKIP_REGULAR_EXPRESSION "SKIPPED:")

file(GLOB MPI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
if(MPI_TEST_SOURCES)
  add_executable(wetpack_mpi_tests test_main.cpp ${MPI_TEST_SOURCES})
  target_link_libraries(wetpack_mpi_tests PRIVATE wetpack_all Catch2::Catch2)
  target_include_directories(wetpack_mpi_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(wetpack_mpi_tests PRIVATE ${WETPACK_WARNINGS})
  foreach(np 1 2 3)
    add_test(NAME mpi_np${np}
      COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS}
              $<TARGET_FILE:wetpack_mpi_tests> ${MPIEXEC_POSTFLAGS})
    set_tests_properties(mpi_np${np} PROPERTIES ENVIRONMENT "${WETPACK_MPI_ENV}"
      PROCESSORS ${np} TIMEOUT 600)
  endforeach()
  # Four ranks (oversubscribed on a 2-core machine): the rank-grid, halo and insertion cases.
  add_test(NAME mpi_grid_np4
    COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} 4 ${MPIEXEC_PREFLAGS}
            $<TARGET_FILE:wetpack_mpi_tests> ${MPIEXEC_POSTFLAGS} "[grid],[halo],[insertion]")
  set_tests_properties(mpi_grid_np4 PROPERTIES ENVIRONMENT "${WETPACK_MPI_ENV}"
    PROCESSORS 2 TIMEOUT 600)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regression/CMakeLists.txt)
  add_subdirectory(regression)
endif()

# Plotting script (Debian's python3-matplotlib).
add_test(NAME plot_python
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/plot/test_plot.py ${CMAKE_CURRENT_BINARY_DIR}/plot_tmp)
set_tests_properties(plot_python PROPERTIES TIMEOUT 300 ENVIRONMENT "MPLBACKEND=Agg")
# The stage frames the ParaView render draws (src/plot/wetpack_render.py; no ParaView needed).
add_test(NAME render_frames
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/plot/check_render_frames.py ${CMAKE_CURRENT_BINARY_DIR}/render_tmp)
set_tests_properties(render_frames PROPERTIES TIMEOUT 60)
# Continuum hysteresis fit (src/plot/fit_hysteresis.py, SciPy): known van Genuchten
# parameters recovered from a synthetic loop to 1 %.
add_test(NAME fit_hysteresis
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/plot/check_fit_hysteresis.py ${CMAKE_CURRENT_BINARY_DIR}/fit_tmp)
set_tests_properties(fit_hysteresis PROPERTIES TIMEOUT 120 ENVIRONMENT "MPLBACKEND=Agg")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/reliability/CMakeLists.txt)
  add_subdirectory(reliability)
endif()

# The loop error, defined once in C++ (scene/loop_error.cpp) and in Python
# (src/plot/loop_error.py): the two agree on synthetic loops and on real runs.
add_executable(loop_error_cli tools/loop_error_cli.cpp)
target_link_libraries(loop_error_cli PRIVATE wetpack_all)
target_compile_options(loop_error_cli PRIVATE ${WETPACK_WARNINGS})
add_test(NAME loop_error_twin
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/unit/check_loop_error.py $<TARGET_FILE:loop_error_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/regression/ranks_np2 ${CMAKE_CURRENT_BINARY_DIR}/regression/ranks_np1 0.4 0.6)
set_tests_properties(loop_error_twin PROPERTIES FIXTURES_REQUIRED "ranks_np1;ranks_np2")

add_subdirectory(outputs)

# The layers: water and core build without PETSc, MPI or HDF5; include lines follow the links.
add_subdirectory(layers)

# Formatting: every C++ source follows .clang-format (clang-format 14, Debian 12; wetpack.sh
# installs it). Fails with the first file and line that differ; apply `clang-format -i` to fix.
find_program(WETPACK_CLANG_FORMAT clang-format)
if(WETPACK_CLANG_FORMAT)
  add_test(NAME format_check
    COMMAND sh -c "find src include tests benchmarks tools -name '*.cpp' -o -name '*.hpp' | sort | xargs ${WETPACK_CLANG_FORMAT} --dry-run --Werror"
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endif()
