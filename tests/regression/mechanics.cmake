# Coupled mechanics (README "Coupled mechanics"), reduced 500-grain runs:
#   mech_frozen_check        the frozen boundary run of ranks_np1: no DEM step, eq. 6 = eq. 7
#   mech_quasistatic_*       the same run with the grains relaxing after every step: its loop
#                            within 0.05 % of the frozen one, both with backward Euler
#                            (mech_frozen_be; measured 0.023 %; 0.11 % before the settling
#                            formed the initial bridges anew), the skeleton barely moving
#   mech_ranks_np1|np2|np3   fixed-step homogeneous quasistatic wetting (0.5 to 0.55) at 1, 2
#                            and 3 ranks with -transport_reproducible: the issue's psi_bar
#                            within 1e-6 of its range and every grain's position within 1e-8 d,
#                            and beyond that every row of retention.csv the same bit for bit
#                            (measured: identical at 2 and 3 ranks)
#   mech_ranks_default_*     the same at 1 and 2 ranks with the default solver (GMRES and block
#                            Jacobi ILU, rank-numbered): within 1e-6 of the psi_bar range and
#                            5e-6 d (measured 2.0e-10 and 3.2e-9 d at 2 ranks, 9.5e-8 d at 3:
#                            README "Where the rank dependence comes from")
add_test(NAME mech_frozen_check COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py frozen ${RD}/ranks_np1)
set_tests_properties(mech_frozen_check PROPERTIES FIXTURES_REQUIRED ranks_np1)
add_test(NAME mech_quasistatic_run
  COMMAND ${WP} ${SMALL} -scan_s_min 0.4 -scan_s_max 0.6 -scan_cycles 1 -output_plots 0
          -mech_mode quasistatic -output_dir ${RD}/mech_quasistatic)
set_tests_properties(mech_quasistatic_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP mech_quasistatic
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
# Moving grains take backward Euler steps (BDF2 needs frozen ones), so the frozen loop they are
# held to is ranks_np1's run with -transport_time_scheme be: the comparison measures the
# grains' motion, not the time scheme (ranks_np1's BDF2 loop lies 0.22 % from it).
# Since the seventeenth session frozen grains take longer default steps while coupled runs keep
# 0.1/500/0.035 (README "The retention curve between steps"): the frozen references here are
# run at that step control, so that the comparisons measure the grains' motion alone.
set(MECH_STEPS -dt_target_dS 0.1 -dt_max 500 -dt_target_dSr 0.035)
add_test(NAME mech_frozen_be_run
  COMMAND ${WP} ${SMALL} -scan_s_min 0.4 -scan_s_max 0.6 -scan_cycles 1 -output_plots 0
          -transport_time_scheme be ${MECH_STEPS} -output_dir ${RD}/mech_frozen_be)
set_tests_properties(mech_frozen_be_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP mech_frozen_be
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME mech_frozen_bdf2_run
  COMMAND ${WP} ${SMALL} -scan_s_min 0.4 -scan_s_max 0.6 -scan_cycles 1 -output_plots 0
          ${MECH_STEPS} -output_dir ${RD}/mech_frozen_bdf2)
set_tests_properties(mech_frozen_bdf2_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP mech_frozen_bdf2
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME mech_quasistatic_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py quasistatic ${RD}/mech_quasistatic ${RD}/mech_frozen_be 5e-4 2e-3)
set_tests_properties(mech_quasistatic_check PROPERTIES FIXTURES_REQUIRED "mech_quasistatic;mech_frozen_be")
# BDF2 with moving grains (sixteenth session; refused before): each grain's last change
# V^n - V^{n-1} follows it through re-tessellations and restarts. The quasistatic loop with
# BDF2 lies as far from the frozen BDF2 loop (mech_frozen_bdf2, ranks_np1 before the seventeenth
# session) as backward Euler's pair above
# (measured 0.023 % both; BDF2 against frozen backward Euler 0.214 %), and its continuation
# from the fourth snapshot (17 rows, adaptive steps and a turning point) repeats it bit for bit.
add_test(NAME mech_quasistatic_bdf2_run
  COMMAND ${WP} ${SMALL} -scan_s_min 0.4 -scan_s_max 0.6 -scan_cycles 1 -output_plots 0
          -mech_mode quasistatic -transport_time_scheme bdf2 -output_dir ${RD}/mech_quasistatic_bdf2)
set_tests_properties(mech_quasistatic_bdf2_run PROPERTIES FIXTURES_REQUIRED packing
                     FIXTURES_SETUP mech_quasistatic_bdf2 ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME mech_quasistatic_bdf2_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py quasistatic ${RD}/mech_quasistatic_bdf2 ${RD}/mech_frozen_bdf2 5e-4 2e-3)
set_tests_properties(mech_quasistatic_bdf2_check PROPERTIES FIXTURES_REQUIRED "mech_quasistatic_bdf2;mech_frozen_bdf2")
mech_restart_case(mech_quasistatic_bdf2_restart mech_quasistatic_bdf2 mech_quasistatic_bdf2 state_0003.h5
  ${SMALL} -scan_s_min 0.4 -scan_s_max 0.6 -scan_cycles 1 -output_plots 0 -mech_mode quasistatic
  -transport_time_scheme bdf2)
set(MECH_RANKS ${SMALL} -load_mode homogeneous -load_rate 0.001 -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 0
    -dt_initial 2 -dt_min 2 -dt_max 2 -output_plots 0 -mech_mode quasistatic -output_snapshot_every 10)
foreach(np 1 2 3)
  add_test(NAME mech_ranks_np${np}
    COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} ${np} ${WP} ${MECH_RANKS} -transport_reproducible
            -output_dir ${RD}/mech_ranks_np${np})
  set_tests_properties(mech_ranks_np${np} PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP mech_ranks_np${np}
                       ENVIRONMENT "${WETPACK_MPI_ENV}" PROCESSORS ${np})
endforeach()
foreach(np 2 3)
  add_test(NAME mech_ranks_compare_np${np}
    COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py ranks ${RD}/mech_ranks_np1 ${RD}/mech_ranks_np${np}
            1e-6 1e-8 --positions $<TARGET_FILE:wetpack_h5_describe> --bitwise)
  set_tests_properties(mech_ranks_compare_np${np} PROPERTIES FIXTURES_REQUIRED "mech_ranks_np1;mech_ranks_np${np}"
                       ENVIRONMENT "${WETPACK_MPI_ENV}")
endforeach()
foreach(np 1 2)
  add_test(NAME mech_ranks_default_np${np}
    COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} ${np} ${WP} ${MECH_RANKS} -output_dir ${RD}/mech_ranks_default_np${np})
  set_tests_properties(mech_ranks_default_np${np} PROPERTIES FIXTURES_REQUIRED packing
                       FIXTURES_SETUP mech_ranks_default_np${np} ENVIRONMENT "${WETPACK_MPI_ENV}" PROCESSORS ${np})
endforeach()
add_test(NAME mech_ranks_default_compare
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py ranks ${RD}/mech_ranks_default_np1
          ${RD}/mech_ranks_default_np2 1e-6 5e-6 --positions $<TARGET_FILE:wetpack_h5_describe>)
set_tests_properties(mech_ranks_default_compare PROPERTIES
                     FIXTURES_REQUIRED "mech_ranks_default_np1;mech_ranks_default_np2" ENVIRONMENT "${WETPACK_MPI_ENV}")

# A stress-controlled box (isotropic servo) on a short wetting, 0.5 to 0.55: p_net held at the
# target on every step at rest, the box swelling, strain and porosity tied.
add_test(NAME mech_stress_run
  COMMAND ${WP} ${SMALL} -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 0 -output_plots 0 -mech_mode quasistatic
          -mech_box stress -mech_stress_target 0.02 -output_dir ${RD}/mech_stress)
set_tests_properties(mech_stress_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP mech_stress
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME mech_stress_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py stress ${RD}/mech_stress 0.02 1e-4 5000)
set_tests_properties(mech_stress_check PROPERTIES FIXTURES_REQUIRED mech_stress)
# The same servo in dynamic mode (every -mech_check_every DEM steps of the DEM clock): on every
# step long enough for the servo to have acted (>= 100 DEM steps) p_net within 2e-4 of the
# target (measured 1.04e-4; the first short steps, 4-30 DEM steps, are off by up to 6e-4), and
# the last porosity within 1e-4 of the quasistatic run's (measured 2.7e-6).
add_test(NAME mech_stress_dynamic_run
  COMMAND ${WP} ${SMALL} -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 0 -output_plots 0 -mech_mode dynamic
          -mech_box stress -mech_stress_target 0.02 -output_snapshot_every 5 -output_dir ${RD}/mech_stress_dynamic)
set_tests_properties(mech_stress_dynamic_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP mech_stress_dynamic
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME mech_stress_dynamic_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py stress ${RD}/mech_stress_dynamic 0.02 2e-4 1e12
          --min-steps 100 --like ${RD}/mech_stress 1e-4)
set_tests_properties(mech_stress_dynamic_check PROPERTIES FIXTURES_REQUIRED "mech_stress_dynamic;mech_stress")
# Its continuation from the second snapshot (the servo's DEM-step count since its last update,
# /mech attribute servo_phase, and the box come back) repeats it bit for bit.
add_test(NAME mech_stress_dynamic_restart
  COMMAND ${WP} ${SMALL} -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 0 -output_plots 0 -mech_mode dynamic
          -mech_box stress -mech_stress_target 0.02 -output_snapshot_every 5
          -initial_state ${RD}/mech_stress_dynamic/snapshots/state_0001.h5 -output_dir ${RD}/mech_stress_dynamic_b)
set_tests_properties(mech_stress_dynamic_restart PROPERTIES FIXTURES_REQUIRED mech_stress_dynamic
                     FIXTURES_SETUP mech_stress_dynamic_b ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME mech_stress_dynamic_restart_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py restart ${RD}/mech_stress_dynamic ${RD}/mech_stress_dynamic_b)
set_tests_properties(mech_stress_dynamic_restart_check PROPERTIES FIXTURES_REQUIRED "mech_stress_dynamic;mech_stress_dynamic_b")

# Dynamic grains under explicit transport (hydraulic steps of 0.005, mostly shorter than the DEM
# step: those take no DEM step and set no bonds; 116 DEM steps in 400 hydraulic ones), and its
# continuation from the second snapshot, which must repeat it bit for bit (the DEM clock's lag
# comes back, and a step that takes DEM steps sets the bonds the same way in both). About 5 s.
set(XDYN ${SMALL} -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 0 -output_plots 0 -mech_mode dynamic
    -transport_scheme explicit -dt_initial 0.005 -dt_min 0.005 -dt_max 0.005 -scan_max_time 2
    -output_snapshot_every 150)
add_test(NAME mech_explicit_dynamic COMMAND ${WP} ${XDYN} -output_dir ${RD}/mech_explicit_dynamic)
set_tests_properties(mech_explicit_dynamic PROPERTIES FIXTURES_REQUIRED packing
                     FIXTURES_SETUP mech_explicit_dynamic ENVIRONMENT "${WETPACK_MPI_ENV}")
mech_restart_case(mech_explicit_dynamic_restart mech_explicit_dynamic mech_explicit_dynamic
                  state_0001.h5 ${XDYN})

# The drying and collapse scenes, reduced (500 grains); slow (30-60 s each): ctest -L slow.
foreach(scene drying collapse)
  add_test(NAME scene_${scene}_reduced
    COMMAND ${WP} -options_file ${CMAKE_SOURCE_DIR}/inputs/${scene}.opts ${SMALL} -mech_stress_tol 1e-3
            -mech_ke_threshold 1e-11 -output_dir ${RD}/scene_${scene})
  set_tests_properties(scene_${scene}_reduced PROPERTIES FIXTURES_REQUIRED packing
    FIXTURES_SETUP scene_${scene} LABELS slow ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 900)
endforeach()
add_test(NAME scene_drying_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py stress ${RD}/scene_drying 0.005 1e-3 5000)
set_tests_properties(scene_drying_check PROPERTIES FIXTURES_REQUIRED scene_drying LABELS slow)
add_test(NAME scene_collapse_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py stress ${RD}/scene_collapse 0.02 1e-3 5000 --zz)
set_tests_properties(scene_collapse_check PROPERTIES FIXTURES_REQUIRED scene_collapse LABELS slow)
# The collapse scene continued from its S_r 0.5 stage snapshot: every column and the mechanics
# summary (bridges ruptured or formed by the motion included: 4 in the whole run) as in the
# uninterrupted run. Slow (about 15 s).
add_test(NAME scene_collapse_restart
  COMMAND ${WP} -options_file ${CMAKE_SOURCE_DIR}/inputs/collapse.opts ${SMALL} -mech_stress_tol 1e-3
          -mech_ke_threshold 1e-11 -initial_state ${RD}/scene_collapse/snapshots/state_0001.h5
          -output_dir ${RD}/scene_collapse_b)
set_tests_properties(scene_collapse_restart PROPERTIES FIXTURES_REQUIRED scene_collapse
  FIXTURES_SETUP scene_collapse_b LABELS slow ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 900)
add_test(NAME scene_collapse_restart_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py restart ${RD}/scene_collapse ${RD}/scene_collapse_b)
set_tests_properties(scene_collapse_restart_check PROPERTIES
  FIXTURES_REQUIRED "scene_collapse;scene_collapse_b" LABELS slow)

# The dynamic mode (the DEM follows the hydraulic clock) on the same loop as
# mech_quasistatic_run: within 0.1 % of the frozen loop (measured 0.061 %; 0.154 % before the
# settling formed the initial bridges anew). About 20 s of CPU: slow.
add_test(NAME mech_dynamic_run
  COMMAND ${WP} ${SMALL} -scan_s_min 0.4 -scan_s_max 0.6 -scan_cycles 1 -output_plots 0
          -mech_mode dynamic -output_dir ${RD}/mech_dynamic)
set_tests_properties(mech_dynamic_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP mech_dynamic
                     LABELS slow ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 600)
add_test(NAME mech_dynamic_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py quasistatic ${RD}/mech_dynamic ${RD}/mech_frozen_be 1e-3 2e-3)
set_tests_properties(mech_dynamic_check PROPERTIES FIXTURES_REQUIRED "mech_dynamic;mech_frozen_be" LABELS slow)

# Restart of a coupled run: mech_ranks_np1 (a snapshot every 10 steps, -transport_reproducible)
# continued from its second snapshot repeats the uninterrupted run bit for bit (every column).
add_test(NAME mech_restart_continue
  COMMAND ${WP} ${MECH_RANKS} -transport_reproducible
          -initial_state ${RD}/mech_ranks_np1/snapshots/state_0001.h5 -output_dir ${RD}/mech_restart_b)
set_tests_properties(mech_restart_continue PROPERTIES FIXTURES_REQUIRED mech_ranks_np1 FIXTURES_SETUP mech_restart_b
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME mech_restart_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py restart ${RD}/mech_ranks_np1 ${RD}/mech_restart_b)
set_tests_properties(mech_restart_check PROPERTIES FIXTURES_REQUIRED "mech_ranks_np1;mech_restart_b")
# The same at 2 ranks (mech_ranks_np2's second snapshot): each rank reads one block of every
# /mech table and of the geometry file's positions and sends the rows to the grains' owners
# (mech/owner_rows.hpp), so the continuation must still repeat the 2-rank run bit for bit.
add_test(NAME mech_restart_continue_np2
  COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} 2 ${WP} ${MECH_RANKS} -transport_reproducible
          -initial_state ${RD}/mech_ranks_np2/snapshots/state_0001.h5 -output_dir ${RD}/mech_restart_np2)
set_tests_properties(mech_restart_continue_np2 PROPERTIES FIXTURES_REQUIRED mech_ranks_np2
                     FIXTURES_SETUP mech_restart_np2 ENVIRONMENT "${WETPACK_MPI_ENV}" PROCESSORS 2)
add_test(NAME mech_restart_check_np2
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py restart ${RD}/mech_ranks_np2 ${RD}/mech_restart_np2)
set_tests_properties(mech_restart_check_np2 PROPERTIES FIXTURES_REQUIRED "mech_ranks_np2;mech_restart_np2")

# The coupled mechanics on a rank grid split along x (the 3-D decomposition): a wide 400-grain
# sample (8.7 x 8.7 x 4.4 diameters) at 1 rank and at 2 ranks cut 2x1x1, both with
# -transport_reproducible: the issue's 1e-6 of the psi_bar range and 1e-8 d on every grain, and
# every row the same bit for bit (measured: identical). The DEM keeps its owners between
# tessellations (DemSolver::set_keep_owners), so both runs re-tessellate at the same steps.
# History: with the default solver the relaxations stopped at different checks and the final
# positions followed Newton's tolerance (grain 236: 1.17e-5 d at the default tolerances with the
# direct assembly, 7.1e-7 d with -flow_snes_rtol 1e-12 -flow_ksp_rtol 1e-13, which this case
# used until the twentieth session; 1.17e-5 d again after that session's changes of rounding).
set(WIDE -packing_n 400 -packing_aspect 2,2,1 -packing_cache_dir ${RD}/packings -quiet -overwrite)
add_test(NAME mech_grid_packing COMMAND ${WP} -run dry ${WIDE} -output_dir ${RD}/mech_grid_dry)
set_tests_properties(mech_grid_packing PROPERTIES FIXTURES_SETUP mech_grid_packing
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
foreach(np 1 2)
  if(np EQUAL 1)
    set(grid 1,1,1)
  else()
    set(grid 2,1,1)
  endif()
  add_test(NAME mech_grid_np${np}
    COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} ${np} ${WP} ${WIDE} -load_mode homogeneous
            -load_rate 0.001 -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 0 -dt_initial 2
            -dt_min 2 -dt_max 2 -scan_max_time 20 -output_plots 0 -mech_mode quasistatic
            -transport_reproducible -decomp_grid ${grid} -output_dir ${RD}/mech_grid_np${np})
  set_tests_properties(mech_grid_np${np} PROPERTIES FIXTURES_REQUIRED mech_grid_packing
                       FIXTURES_SETUP mech_grid_np${np} ENVIRONMENT "${WETPACK_MPI_ENV}"
                       PROCESSORS ${np})
endforeach()
add_test(NAME mech_grid_compare
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py ranks ${RD}/mech_grid_np1 ${RD}/mech_grid_np2 1e-6 1e-8
          --positions $<TARGET_FILE:wetpack_h5_describe> --bitwise)
set_tests_properties(mech_grid_compare PROPERTIES FIXTURES_REQUIRED "mech_grid_np1;mech_grid_np2")

# Snapshots of a re-tessellating coupled run (issue 11, item 3; -mech_retess_fraction 1e-5
# re-tessellates after every step): a new geometry file at the first snapshot after each
# re-tessellation, each snapshot naming the newest, the cells' S against that file's void
# volumes. The DEM's contact histories (/mech/springs, 40 B per contact) make a coupled
# snapshot about 800 B per grain, hence the looser bound.
add_test(NAME mech_retess_run
  COMMAND ${WP} ${SMALL} -load_mode homogeneous -load_rate 0.001 -scan_s_min 0.45 -scan_s_max 0.55
          -scan_cycles 0 -dt_initial 2 -dt_min 2 -dt_max 2 -output_plots 0 -mech_mode quasistatic
          -mech_retess_fraction 1e-5 -output_snapshot_every 5 -output_dir ${RD}/mech_retess)
set_tests_properties(mech_retess_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP mech_retess
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME mech_retess_snapshots
  COMMAND ${PY} ${CMAKE_SOURCE_DIR}/tests/outputs/check_snapshots.py $<TARGET_FILE:wetpack_h5_describe>
          ${RD}/mech_retess --moving --max-bytes-per-grain 1000)
set_tests_properties(mech_retess_snapshots PROPERTIES FIXTURES_REQUIRED mech_retess
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
# A continuation from a snapshot whose step ended with a re-tessellation repeats the run bit
# for bit (sixteenth session; 132-234 values differed, from the first row): the restart keeps
# the tessellation's faces instead of moving them with the grains (the run had not), and the
# snapshot holds the contact histories the re-tessellation's DEM set-up advanced.
mech_restart_case(mech_retess_restart mech_retess mech_retess state_0002.h5
  ${SMALL} -load_mode homogeneous -load_rate 0.001 -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 0
  -dt_initial 2 -dt_min 2 -dt_max 2 -output_plots 0 -mech_mode quasistatic -mech_retess_fraction 1e-5
  -output_snapshot_every 5)
# The same in dynamic mode (every DEM step a force evaluation, the tangential springs advanced
# once more by each re-tessellation's set-up): the snapshot keeps the stress sums its row
# reports, so the continuation's first row too is the run's (q_eff and sigma_zz_net differed by
# 1.5e-5 and 1.8e-7 relative; 148 values of the later rows before the fixes above).
set(DYN_RETESS ${SMALL} -load_mode homogeneous -load_rate 0.001 -scan_s_min 0.45 -scan_s_max 0.55
    -scan_cycles 0 -dt_initial 2 -dt_min 2 -dt_max 2 -output_plots 0 -mech_mode dynamic
    -mech_retess_fraction 1e-5 -output_snapshot_every 3 -scan_max_time 18)
add_test(NAME mech_retess_dynamic_run COMMAND ${WP} ${DYN_RETESS} -output_dir ${RD}/mech_retess_dyn)
set_tests_properties(mech_retess_dynamic_run PROPERTIES FIXTURES_REQUIRED packing
                     FIXTURES_SETUP mech_retess_dyn ENVIRONMENT "${WETPACK_MPI_ENV}")
mech_restart_case(mech_retess_dynamic_restart mech_retess_dyn mech_retess_dyn state_0002.h5 ${DYN_RETESS})
# A coupled snapshot copied without its geometry file is refused before any work, in one line
# naming the missing file (exit status 2): its restart tessellates at the positions there.
add_test(NAME mech_retess_lone_copy
  COMMAND ${CMAKE_COMMAND} -E copy ${RD}/mech_retess/snapshots/state_0003.h5 ${RD}/mech_retess_lone_state.h5)
set_tests_properties(mech_retess_lone_copy PROPERTIES FIXTURES_REQUIRED mech_retess FIXTURES_SETUP mech_retess_lone)
add_test(NAME mech_retess_missing_geometry
  COMMAND ${EXPECT} 2 "mech_retess_lone_state.h5: its geometry file .*geometry_[0-9]+.h5 is missing"
          ${WP} ${SMALL} -load_mode homogeneous -load_rate 0.001 -scan_s_min 0.45 -scan_s_max 0.55
          -scan_cycles 0 -dt_initial 2 -dt_min 2 -dt_max 2 -output_plots 0 -mech_mode quasistatic
          -mech_retess_fraction 1e-5 -initial_state ${RD}/mech_retess_lone_state.h5
          -output_dir ${RD}/mech_retess_lone_out)
set_tests_properties(mech_retess_missing_geometry PROPERTIES FIXTURES_REQUIRED mech_retess_lone
                     ENVIRONMENT "${WETPACK_MPI_ENV}")

# The step control of coupled runs (README "The retention curve between steps"): moving grains
# keep 0.1/500/0.035 unless given, frozen ones take the defaults 0.3/2000/0, and a value given
# (mech_ranks_np1's -dt_max 2) is kept; run.log's resolved options show what the run used.
add_test(NAME mech_step_control_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_resolved.py ${RD}/mech_quasistatic
          dt_target_dS=0.1 dt_max=500 dt_target_dSr=0.035)
set_tests_properties(mech_step_control_check PROPERTIES FIXTURES_REQUIRED mech_quasistatic)
add_test(NAME mech_step_control_given
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_resolved.py ${RD}/mech_ranks_np1
          dt_target_dS=0.1 dt_max=2 dt_target_dSr=0.035)
set_tests_properties(mech_step_control_given PROPERTIES FIXTURES_REQUIRED mech_ranks_np1)
add_test(NAME frozen_step_control_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_resolved.py ${RD}/ranks_np1
          dt_target_dS=0.3 dt_max=2000 dt_target_dSr=0)
set_tests_properties(frozen_step_control_check PROPERTIES FIXTURES_REQUIRED ranks_np1)

# -mech_settle false: the run starts from the packing as read (no settling relaxation; the
# reduced column's settling takes 3775 DEM steps and moves it 0.06 d), and the grains still
# move in the first hydraulic steps.
add_test(NAME mech_no_settle
  COMMAND ${WP} ${MECH_RANKS} -mech_settle false -scan_max_time 4 -output_dir ${RD}/mech_no_settle)
set_tests_properties(mech_no_settle PROPERTIES FIXTURES_REQUIRED packing ENVIRONMENT "${WETPACK_MPI_ENV}"
  PASS_REGULAR_EXPRESSION "settling 0 DEM steps, 0 d; then largest displacement [1-9][0-9.e-]* d")

# The explicit scheme has no linear solve, so with the face vectors, gaps, sums and J order of
# the twentieth session it is the same bit for bit at 1 and 2 ranks without
# -transport_reproducible (frozen grains, boundary wetting, 20 time units; --bitwise).
foreach(np 1 2)
  add_test(NAME explicit_ranks_np${np}
    COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} ${np} ${WP} ${SMALL} -scan_s_min 0.45 -scan_s_max 0.55
            -scan_cycles 0 -output_plots 0 -transport_scheme explicit -scan_max_time 20
            -output_dir ${RD}/explicit_ranks_np${np})
  set_tests_properties(explicit_ranks_np${np} PROPERTIES FIXTURES_REQUIRED packing
                       FIXTURES_SETUP explicit_ranks_np${np} ENVIRONMENT "${WETPACK_MPI_ENV}" PROCESSORS ${np})
endforeach()
add_test(NAME explicit_ranks_compare
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py ranks ${RD}/explicit_ranks_np1
          ${RD}/explicit_ranks_np2 1e-12 1e-12 --bitwise)
set_tests_properties(explicit_ranks_compare PROPERTIES FIXTURES_REQUIRED "explicit_ranks_np1;explicit_ranks_np2")
