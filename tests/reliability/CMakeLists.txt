# Reliability layer (issue: reliability and security): bad inputs refused before any work,
# user files never lost, no shell, stopped runs that keep their work, exact restart.
# Each topic adds its ctest cases in a tests/reliability/<topic>.cmake file; the bad-input
# table reads every tests/reliability/cases/*.py.
set(WP $<TARGET_FILE:wetpack>)
set(RD ${CMAKE_CURRENT_BINARY_DIR})
set(PY /usr/bin/python3)
set(REL_CACHE ${CMAKE_BINARY_DIR}/tests/regression/packings)

add_test(NAME bad_input_table
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_table.py ${WP} ${REL_CACHE} ${MPIEXEC_EXECUTABLE} -j 4)
set_tests_properties(bad_input_table PROPERTIES FIXTURES_REQUIRED packing
  ENVIRONMENT "${WETPACK_MPI_ENV}" PROCESSORS 2 TIMEOUT 300)

file(GLOB RELIABILITY_TOPICS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(topic ${RELIABILITY_TOPICS})
  include(${topic})
endforeach()
