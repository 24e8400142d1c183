# Reliability layer (issue: reliability and security): bad inputs refused before any work,
# user files never lost, no shell, stopped runs that keep their work, exact restart.
# Each topic adds its ctest cases in a tests/reliability/<topic>.cmake file; the bad-input
# table reads every tests/reliability/cases/*.py.
set(WP $<TARGET_FILE:wetpack>)
set(RD ${CMAKE_CURRENT_BINARY_DIR})
set(PY /usr/bin/python3)
set(REL_CACHE ${CMAKE_BINARY_DIR}/tests/regression/packings)

# One ctest case per cases file (options, files, state_files), each well under 20 s.
file(GLOB BAD_INPUT_GROUPS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cases/*.py)
set(BAD_INPUT_TESTS "")
foreach(group_file ${BAD_INPUT_GROUPS})
  get_filename_component(group ${group_file} NAME_WE)
  add_test(NAME bad_input_table_${group}
    COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_table.py ${WP} ${REL_CACHE} ${MPIEXEC_EXECUTABLE} -g ${group} -j 4)
  set_tests_properties(bad_input_table_${group} PROPERTIES FIXTURES_REQUIRED packing
    ENVIRONMENT "${WETPACK_MPI_ENV}" PROCESSORS 2 TIMEOUT 300)
  list(APPEND BAD_INPUT_TESTS bad_input_table_${group})
endforeach()

file(GLOB RELIABILITY_TOPICS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(topic ${RELIABILITY_TOPICS})
  include(${topic})
endforeach()
