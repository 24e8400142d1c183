# Stopped runs and exact restart (issue: reliability and security, items 10, 12, 13):
# a run killed with SIGTERM saves its state and exits with status 3, and continuing from that
# state ends where the uninterrupted run ends, bit for bit; a run killed with kill -9 and
# restarted from a mid-branch snapshot ends bit for bit like the uninterrupted one (and to
# solver tolerance at another rank count); NaN injected into residual, Jacobian, bridge forces
# or the solved state cuts the step, and if persistent stops the run with a diagnostic
# snapshot naming the cells. Bad state files are cases of the bad-input table
# (cases/state_files.py), edited from the reference run's snapshot by wetpack_state_edit.
add_executable(wetpack_state_edit ${CMAKE_CURRENT_LIST_DIR}/state_edit.cpp)
target_include_directories(wetpack_state_edit SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(wetpack_state_edit PRIVATE ${HDF5_C_LIBRARIES} MPI::MPI_C)

set(RESTART_DRIVER ${CMAKE_CURRENT_LIST_DIR}/restart_check.py)
set(RESTART_FULL ${RD}/restart_full)

# The uninterrupted reference run (snapshots every 10 steps) that the other cases compare with.
add_test(NAME restart_reference
  COMMAND ${PY} ${RESTART_DRIVER} reference ${WP} ${REL_CACHE} ${RESTART_FULL})
set_tests_properties(restart_reference PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP restart_full
  ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 60)

foreach(mode kill9 sigterm ranks nan)
  add_test(NAME restart_${mode}
    COMMAND ${PY} ${RESTART_DRIVER} ${mode} ${WP} ${REL_CACHE} ${RESTART_FULL} ${RD}/restart_${mode} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(restart_${mode} PROPERTIES FIXTURES_REQUIRED "packing;restart_full"
    ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 60)
endforeach()
set_tests_properties(restart_ranks PROPERTIES PROCESSORS 2)

# The bad state files of the bad-input table are edited copies of the reference snapshot.
set_property(TEST ${BAD_INPUT_TESTS} APPEND PROPERTY FIXTURES_REQUIRED restart_full)
set_property(TEST ${BAD_INPUT_TESTS} APPEND PROPERTY ENVIRONMENT
  "WETPACK_STATE_BASE=${RESTART_FULL}/snapshots/state_0003.h5"
  "WETPACK_STATE_EDIT=$<TARGET_FILE:wetpack_state_edit>")
