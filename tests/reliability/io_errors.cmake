# Disk and run errors that need a real run (issue 8): a full disk during a snapshot (test-only
# hook WETPACK_TEST_ENOSPC_AFTER), a packing export failing on one rank of two (no deadlock),
# and the reservoir-loading stall message. Driver: io_errors.py (argument vectors, no shell).
add_test(NAME io_enospc_snapshot
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/io_errors.py enospc ${WP} ${REL_CACHE})
add_test(NAME io_export_one_rank_np2
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/io_errors.py export_np2 ${WP} ${REL_CACHE} ${MPIEXEC_EXECUTABLE})
add_test(NAME io_reservoir_stall
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/io_errors.py reservoir ${WP} ${REL_CACHE})
set_tests_properties(io_enospc_snapshot io_reservoir_stall PROPERTIES FIXTURES_REQUIRED packing
  ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 60)
set_tests_properties(io_export_one_rank_np2 PROPERTIES FIXTURES_REQUIRED packing
  ENVIRONMENT "${WETPACK_MPI_ENV}" PROCESSORS 2 TIMEOUT 40)
