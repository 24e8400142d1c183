# No shell ever sees an option value; -overwrite removes only what the manifest lists.
add_test(NAME no_shell_overwrite
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_no_shell.py ${WP} ${REL_CACHE})
set_tests_properties(no_shell_overwrite PROPERTIES FIXTURES_REQUIRED packing
  ENVIRONMENT "${WETPACK_MPI_ENV};MPLBACKEND=Agg" TIMEOUT 300)
