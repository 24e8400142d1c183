# Outputs layer (issue 14): a reduced run whose XDMF files are checked against the HDF5 they
# reference, its summary.json against its retention.csv (and a user's own material against its
# SI table and r_c), packing import round trips (CSV, LAMMPS dump, x y z r) with refused inputs,
# and a ParaView check (label slow; skipped when pvpython is absent).
set(WP $<TARGET_FILE:wetpack>)
set(OD ${CMAKE_CURRENT_BINARY_DIR})
set(PY /usr/bin/python3)
set(PACKINGS ${CMAKE_BINARY_DIR}/tests/regression/packings)
set(SMALL_PACKING -packing_n 500 -packing_aspect 1,1,2.5 -packing_cache_dir ${PACKINGS} -quiet)

add_executable(wetpack_h5_describe h5_describe.cpp)
target_link_libraries(wetpack_h5_describe PRIVATE wetpack_all)
target_compile_options(wetpack_h5_describe PRIVATE ${WETPACK_WARNINGS})

# One loop of the 0.2-0.8 window (stages at S_r 0.3, 0.5, 0.7 on both branches), with a
# user's own material compared against hand-made measured points.
add_test(NAME outputs_run
  COMMAND ${WP} ${SMALL_PACKING} -scan_s_min 0.2 -scan_s_max 0.8 -scan_cycles 1 -output_plots 0
          -material_d_mean 0.5e-3 -material_gamma 0.072 -material_rho 998 -material_name my_sand
          -scene_measured ${CMAKE_CURRENT_SOURCE_DIR}/data/measured_own.csv -scene_theta_range 0.04,0.30
          -output_dir ${OD}/run -overwrite)
set_tests_properties(outputs_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP outputs_run
                     ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 120)

add_test(NAME outputs_xdmf COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_xdmf.py
         $<TARGET_FILE:wetpack_h5_describe> ${OD}/run)
set_tests_properties(outputs_xdmf PROPERTIES FIXTURES_REQUIRED outputs_run
                     ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 60)

# Snapshot layout (issue 11, item 3): one geometry file for the frozen run, named by every
# snapshot, none of its datasets repeated in them, S = V_w / V_void against it and S_r against
# retention.csv, at most 500 bytes per grain.
add_test(NAME outputs_snapshots COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_snapshots.py
         $<TARGET_FILE:wetpack_h5_describe> ${OD}/run --frozen --max-bytes-per-grain 500)
set_tests_properties(outputs_snapshots PROPERTIES FIXTURES_REQUIRED outputs_run
                     ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 60)

add_test(NAME outputs_summary COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_summary.py
         ${CMAKE_SOURCE_DIR}/benchmarks/study/loop_area.py ${OD}/run --material my_sand,0.5e-3,0.072,998
         --loop-from retention_curve.csv)
set_tests_properties(outputs_summary PROPERTIES FIXTURES_REQUIRED outputs_run TIMEOUT 60)

add_test(NAME outputs_paraview COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_paraview.py ${OD}/run 500)
set_tests_properties(outputs_paraview PROPERTIES FIXTURES_REQUIRED outputs_run LABELS slow
                     SKIP_RETURN_CODE 77 TIMEOUT 120)

add_test(NAME outputs_import COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_import.py ${WP} ${OD}/import
         ${SMALL_PACKING})
set_tests_properties(outputs_import PROPERTIES FIXTURES_REQUIRED packing
                     ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 120)
