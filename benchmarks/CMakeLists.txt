# The tessellation benchmark's program (built with the project: the tiny mode below runs it),
#   benchmarks/tessellation_bench.sh build
add_executable(wetpack_bench_tess tessellation_bench.cpp)
target_link_libraries(wetpack_bench_tess PRIVATE wetpack_all)
target_compile_options(wetpack_bench_tess PRIVATE ${WETPACK_WARNINGS})

# Tiny modes of the speed-against-accuracy benchmarks (benchmarks/speed/*.py --tiny): 300 grains,
# window 0.45-0.55, each checks its CSV's columns and that a run's loop error against itself is 0.
# ctest -L bench (or -R bench_). The full studies: see README "Speed against accuracy".
set(BENCH_TINY ${CMAKE_CURRENT_BINARY_DIR}/tiny)
add_test(NAME bench_packing COMMAND $<TARGET_FILE:wetpack> -run dry -packing_n 300 -packing_aspect 1,1,2.5
         -packing_cache_dir ${BENCH_TINY}/packings -quiet -overwrite -output_dir ${BENCH_TINY}/dry)
set_tests_properties(bench_packing PROPERTIES FIXTURES_SETUP bench_packing LABELS bench
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
foreach(script references work_precision stability_map solver_study dt_convergence cheap_step scenes_vs_base
               twenty_k)
  set(extra)
  if(script STREQUAL "work_precision")
    set(extra --case hom)
  endif()
  add_test(NAME bench_${script}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/speed/${script}.py --tiny ${extra}
                   --build $<TARGET_FILE_DIR:wetpack> --work ${BENCH_TINY} --cache ${BENCH_TINY}/packings
                   --repeats 1 --force)
  set_tests_properties(bench_${script} PROPERTIES FIXTURES_REQUIRED bench_packing LABELS bench TIMEOUT 300
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
endforeach()

# Scaling study (issue 11, item 4), tiny mode: 300 and 600 (tiled) grains, 1 and 2 ranks.
add_test(NAME bench_scaling
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scaling.py --tiny
                 --build $<TARGET_FILE_DIR:wetpack> --out ${BENCH_TINY}/scaling
                 --cache ${BENCH_TINY}/packings)
set_tests_properties(bench_scaling PROPERTIES FIXTURES_REQUIRED bench_packing LABELS bench
                     TIMEOUT 300 PROCESSORS 2
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")

# Snapshot I/O (issue 11, item 3; README "Snapshot I/O"): the tiny mode of
# benchmarks/snapshot_io.py, 300 grains and 16 MB of dd; checks the CSV's columns, positive
# bandwidths and at most 500 bytes per grain per state snapshot (timings are not checked).
add_test(NAME bench_snapshot_io
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/snapshot_io.py --tiny
                 --build $<TARGET_FILE_DIR:wetpack> --work ${BENCH_TINY}/snapshot_io --cache ${BENCH_TINY}/packings)
set_tests_properties(bench_snapshot_io PROPERTIES FIXTURES_REQUIRED bench_packing LABELS bench TIMEOUT 120
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")

# The weak-scaling model (issue 11, item 4): its own checks on the committed scaling table.
add_test(NAME bench_weak_scaling_model
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/weak_scaling_model.py --tiny
                 --csv ${CMAKE_CURRENT_SOURCE_DIR}/results/scaling.csv)
set_tests_properties(bench_weak_scaling_model PROPERTIES LABELS bench TIMEOUT 60)

# Tiled against untiled samples on the loop (issue 11, item 2), tiny mode: the comparison's
# plumbing on 300 grains (one tile is its own packing: loop error 0; two seeds differ).
add_test(NAME bench_tile_loop
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tile_loop.py --tiny
                 --build $<TARGET_FILE_DIR:wetpack> --work ${BENCH_TINY}/tile_loop
                 --cache ${BENCH_TINY}/packings)
set_tests_properties(bench_tile_loop PROPERTIES FIXTURES_REQUIRED bench_packing LABELS bench
                     TIMEOUT 300
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")

# How many grains a loop needs (issue 11, item 5), tiny mode: two 300-grain seeds on a short
# window (a run against itself has loop error 0; two seeds differ).
add_test(NAME bench_rve_study
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/rve_study.py --tiny
                 --build $<TARGET_FILE_DIR:wetpack> --work ${BENCH_TINY}/rve
                 --cache ${BENCH_TINY}/packings)
set_tests_properties(bench_rve_study PROPERTIES FIXTURES_REQUIRED bench_packing LABELS bench
                     TIMEOUT 300
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")

# The shell benchmarks' tiny modes (issue 11): each script on a few hundred grains, writing its
# CSV to a scratch directory (NAME_run), then check_bench_csv.py on its columns and values
# (NAME, the arguments after ENV).
set(BENCH_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
function(bench_script name script env)
  add_test(NAME ${name}_run
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE_DIR:wetpack>)
  set_tests_properties(${name}_run PROPERTIES FIXTURES_SETUP ${name} LABELS bench TIMEOUT 120
                       ENVIRONMENT "${BENCH_ENV};${env}")
  add_test(NAME ${name} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_bench_csv.py
                                ${ARGN})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED ${name} LABELS bench)
endfunction()
# DEM throughput (README "Benchmarks"): 300 grains, 200 dense steps; compiles the benchmark
# program against this build's libraries as the script always does.
bench_script(bench_dem_throughput dem_throughput.sh
             "N_LIST=300;DENSE_STEPS=200;RESULTS_DIR=${BENCH_TINY}/dem"
             ${BENCH_TINY}/dem/dem_throughput.csv
             --columns build,grains,steps,protocol_cpu,dense_cpu,checksum,dense_checksum --rows 1
             --positive steps,protocol_cpu,dense_cpu --hex checksum,dense_checksum --equal grains=300)
# Packings over seeds: two 300-grain seeds, both settle at porosity 0.37.
bench_script(bench_packing_seeds packing_seeds.sh
             "N_LIST=300;SEEDS=1 2;RESULTS_DIR=${BENCH_TINY}/seeds"
             ${BENCH_TINY}/seeds/packing_seeds.csv
             --columns grains,seed,status,dem_steps,porosity,coordination --rows 2
             --positive dem_steps,coordination --equal status=ok --range porosity=0.367:0.373)
# Structure factor of tiled packings: 300 grains tiled 2x1x1, relaxed from one radius scale;
# the exact copies' S is twice the untiled one's (a closed form), the relaxed one near an
# independent packing's.
bench_script(bench_tile_structure tile_structure.sh
             "N=300;TILES=2,1,1;RELAX_LIST=0.9;RESULTS_DIR=${BENCH_TINY}/tiles"
             ${BENCH_TINY}/tiles/tile_structure.csv
             --columns packing,grains,mean_S,n_k --rows 4 --positive mean_S,n_k --tile-ratio 2)
# Tessellation throughput: 540 grains on one rank, 1280 on two.
bench_script(bench_tessellation tessellation_bench.sh
             "TESS_RUNS=1 3 1/2 4 1;TESS_OUT=${BENCH_TINY}/tess.out"
             ${BENCH_TINY}/tess.csv --columns grains,ranks,seconds,cells_per_s_rank
             --rows 2 --positive grains,seconds,cells_per_s_rank,ghosts_per_rank)
set_tests_properties(bench_tessellation_run PROPERTIES PROCESSORS 2)
