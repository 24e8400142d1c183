# Regression layer: every scene in inputs/ runs as a reduced case (few grains, one loop), the
# outputs are checked (water balance on every row, landing on turning points), bad inputs end
# in one line and exit status 2, and the executable agrees with itself across rank counts.
set(WP $<TARGET_FILE:wetpack>)
set(RD ${CMAKE_CURRENT_BINARY_DIR})
set(PY /usr/bin/python3)
set(CHECK ${CMAKE_CURRENT_SOURCE_DIR}/check_retention.py)
set(EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.sh)
# A small sample: 500 grains in a 1:1:2.5 box (every side above 4 diameters).
set(SMALL -packing_n 500 -packing_aspect 1,1,2.5 -packing_cache_dir ${RD}/packings -quiet -overwrite)

# The packing shared by the scene cases (made once; the others reuse it from the cache).
add_test(NAME regress_packing COMMAND ${WP} -run dry ${SMALL} -output_dir ${RD}/dry
         -packing_export ${RD}/dry_packing.csv)
set_tests_properties(regress_packing PROPERTIES FIXTURES_SETUP packing ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME regress_packing_cleanup COMMAND ${CMAKE_COMMAND} -E rm -f ${RD}/dry_packing.csv)
set_tests_properties(regress_packing_cleanup PROPERTIES FIXTURES_SETUP packing)
set_tests_properties(regress_packing PROPERTIES DEPENDS regress_packing_cleanup)

function(wetpack_scene name smin smax)
  add_test(NAME scene_${name}
    COMMAND ${WP} -options_file ${CMAKE_SOURCE_DIR}/inputs/${name}.opts ${SMALL} ${ARGN}
            -scan_cycles 1 -output_dir ${RD}/${name}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(scene_${name} PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP scene_${name}
                       ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 600)
endfunction()

# Reduced windows keep each case to seconds; the full windows live in benchmarks/.
wetpack_scene(fig3b 0.4 0.6 -scene_windows 0.45,0.55,0.4,0.6)
wetpack_scene(fig3a 0.45 0.55 -scene_angles 5,5,60,60 -scan_s_min 0.45 -scan_s_max 0.55)
wetpack_scene(fig3c 0.45 0.55 -scene_angles 5,30,20,60 -scan_s_min 0.45 -scan_s_max 0.55)
wetpack_scene(fig6 0.45 0.55 -scene_angles 5,60,70,100 -scan_s_min 0.45 -scan_s_max 0.55)
wetpack_scene(fig4 0.45 0.55 -scan_s_min 0.45 -scan_s_max 0.55
              -scene_measured ${CMAKE_CURRENT_SOURCE_DIR}/data/measured_head.csv)
wetpack_scene(fig5 0.45 0.55 -scan_s_min 0.45 -scan_s_max 0.55)
set_tests_properties(scene_fig4 PROPERTIES PASS_REGULAR_EXPRESSION "r_c heinse_mix .loop 1.: wetting -?[01][.][0-9]+, drainage -?[01][.][0-9]+")
add_test(NAME check_fig5_si COMMAND ${PY} -c "import csv,sys; r=list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith('#'))); x=r[-1]; g=0.03075; d=0.27e-3; ok=abs(float(x['psi_Pa'])-float(x['psi_bar'])*g/d)<1e-9*abs(float(x['psi_Pa'])) and abs(float(x['head_m'])-float(x['psi_Pa'])/(989*9.81))<1e-12; print('1 passed, 0 failed' if ok else '0 passed, 1 failed'); sys.exit(0 if ok else 1)" ${RD}/fig5/materials/dury_butanol6.csv)
set_tests_properties(check_fig5_si PROPERTIES FIXTURES_REQUIRED scene_fig5)
wetpack_scene(capdem 0.45 0.55 -packing_file ${RD}/dry_packing.csv -scene_windows 0.45,0.55 -scene_angles 5,60)

add_test(NAME check_fig3b COMMAND ${PY} ${CHECK} ${RD}/fig3b/w0.4-0.6_t5-60 0.4 0.6)
set_tests_properties(check_fig3b PROPERTIES FIXTURES_REQUIRED scene_fig3b)
add_test(NAME check_capdem COMMAND ${PY} ${CHECK} ${RD}/capdem 0.45 0.55)
set_tests_properties(check_capdem PROPERTIES FIXTURES_REQUIRED scene_capdem)
add_test(NAME check_fig6_oil COMMAND ${PY} ${CHECK} ${RD}/fig6/w0.45-0.55_t70-100 0.45 0.55)
set_tests_properties(check_fig6_oil PROPERTIES FIXTURES_REQUIRED scene_fig6)

# The same reduced run at 1, 2 and 3 ranks: retention curves agree to step-size accuracy.
foreach(np 1 2 3)
  add_test(NAME ranks_np${np}
    COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} ${np} ${WP} ${SMALL} -scan_s_min 0.4 -scan_s_max 0.6
            -scan_cycles 1 -output_plots 0 -output_dir ${RD}/ranks_np${np})
  set_tests_properties(ranks_np${np} PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP ranks_np${np}
                       ENVIRONMENT "${WETPACK_MPI_ENV}" PROCESSORS ${np} TIMEOUT 600)
endforeach()
# The sample step limit: under homogeneous loading every step after the first few sits at
# -dt_target_dSr (the cell limit and -dt_max set far out of the way); fails without the limit.
add_test(NAME step_limit_sample COMMAND ${WP} ${SMALL} -load_mode homogeneous -scan_s_min 0.3
         -scan_s_max 0.7 -scan_cycles 1 -dt_target_dS 0.5 -dt_max 10000 -dt_target_dSr 0.01
         -output_plots 0 -output_dir ${RD}/step_limit_sample)
set_tests_properties(step_limit_sample PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP step_limit_sample
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME step_limit_sample_check
         COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_step_limit.py ${RD}/step_limit_sample 0.01)
set_tests_properties(step_limit_sample_check PROPERTIES FIXTURES_REQUIRED step_limit_sample)

# The capdem flux limiters across ranks: fixed steps, explicit and implicit, 1e-8 of ψ̄. The
# limiters read the void volume of the cell on the other side of each face; before 24 Dec a
# ghost's was read out of range (the graph holds owned cells' only) and 2 ranks failed.
foreach(sch explicit implicit)
  if(sch STREQUAL "explicit")
    set(SCH_ARGS -transport_scheme explicit -dt_initial 0.01 -dt_max 0.01 -scan_max_time 0.2)
  else()
    set(SCH_ARGS -dt_adapt 0 -dt_initial 0.5 -scan_max_time 10)
  endif()
  foreach(np 1 2 3)
    add_test(NAME capdem_limits_${sch}_np${np}
      COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} ${np} ${WP} -options_file ${CMAKE_SOURCE_DIR}/inputs/capdem.opts
              -scene_run 1 -packing_file ${RD}/dry_packing.csv -quiet -overwrite ${SCH_ARGS} -output_plots 0
              -output_dir ${RD}/capdem_limits_${sch}_np${np})
    set_tests_properties(capdem_limits_${sch}_np${np} PROPERTIES FIXTURES_REQUIRED packing
                         FIXTURES_SETUP capdem_limits_${sch}_np${np} ENVIRONMENT "${WETPACK_MPI_ENV}"
                         PROCESSORS ${np} TIMEOUT 120)
  endforeach()
  foreach(np 2 3)
    add_test(NAME capdem_limits_${sch}_compare_np${np}
      COMMAND ${PY} ${CHECK} ${RD}/capdem_limits_${sch}_np${np} 0.4 0.6 --compare ${RD}/capdem_limits_${sch}_np1 1e-8)
    set_tests_properties(capdem_limits_${sch}_compare_np${np} PROPERTIES
                         FIXTURES_REQUIRED "capdem_limits_${sch}_np1;capdem_limits_${sch}_np${np}")
  endforeach()
endforeach()

# A continuation of a coupled run (fixture BASE_FIXTURE, output ${RD}/BASE_DIR) from its snapshot
# SNAPSHOT with the run's arguments ARGN (NAME_run), and the check that every row of it repeats
# the run's bit for bit (NAME_check, check_mechanics.py restart).
function(mech_restart_case name base_fixture base_dir snapshot)
  add_test(NAME ${name}_run
    COMMAND ${WP} ${ARGN} -initial_state ${RD}/${base_dir}/snapshots/${snapshot} -output_dir ${RD}/${name})
  set_tests_properties(${name}_run PROPERTIES FIXTURES_REQUIRED ${base_fixture} FIXTURES_SETUP ${name}
                       ENVIRONMENT "${WETPACK_MPI_ENV}")
  add_test(NAME ${name}_check
    COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py restart ${RD}/${base_dir} ${RD}/${name})
  set_tests_properties(${name}_check PROPERTIES FIXTURES_REQUIRED "${base_fixture};${name}")
endfunction()

# The authors' limiters taken literally (-transport_limit_literal: explicit, one rank) on a
# strongly driven first wetting (Δp 0.2, about 1 s): the boundary clamp destroys water (the run
# says how much), the sample's water follows inflow_cumulative (what came in minus what was
# destroyed) to rounding, and no cell ends above the receiver cap or below the floor.
add_test(NAME literal_limits
  COMMAND ${WP} ${SMALL} -water_s_rc 0.95 -water_angle_driver pair -bridge_rupture authors
          -bridge_force_gap contact -bridge_formation_gap 0.2 -load_mode boundary -load_delta_p 0.2
          -transport_scheme explicit -dt_initial 0.003 -dt_min 0.003 -dt_max 0.003
          -transport_limit_literal -scan_s_min 0.45 -scan_s_max 0.6 -scan_cycles 0 -output_plots 0
          -output_dir ${RD}/literal_limits)
set_tests_properties(literal_limits PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP literal_limits
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME literal_limits_balance COMMAND ${PY} ${CHECK} ${RD}/literal_limits 0.45 0.6)
add_test(NAME literal_limits_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_literal.py ${RD}/literal_limits
          $<TARGET_FILE:wetpack_h5_describe>)
set_tests_properties(literal_limits_balance literal_limits_check PROPERTIES FIXTURES_REQUIRED literal_limits)
# The same with moving grains (dynamic, the authors' face air force) and -mech_overfill keep:
# cells the re-tessellations overfill keep their water, as in the authors' code (about 3 s);
# the balance still closes, and psi stays finite (the pressures read S clamped at 0.995).
set(LITERAL_KEEP ${SMALL} -water_s_rc 0.95 -water_angle_driver pair -bridge_rupture authors
          -bridge_force_gap contact -bridge_formation_gap 0.2 -load_mode boundary -load_delta_p 0.2
          -transport_scheme explicit -dt_initial 0.003 -dt_min 0.003 -dt_max 0.003
          -transport_limit_literal -scan_s_min 0.45 -scan_s_max 0.6 -scan_cycles 0 -output_plots 0
          -mech_mode dynamic -mech_overfill keep -mech_settle false -mech_air_force faces
          -dem_friction_capillary 0 -output_snapshot_every 600)
add_test(NAME literal_keep COMMAND ${WP} ${LITERAL_KEEP} -output_dir ${RD}/literal_keep)
set_tests_properties(literal_keep PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP literal_keep
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME literal_keep_balance COMMAND ${PY} ${CHECK} ${RD}/literal_keep 0.45 0.6)
add_test(NAME literal_keep_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_literal.py ${RD}/literal_keep
          $<TARGET_FILE:wetpack_h5_describe> --kept)
set_tests_properties(literal_keep_balance literal_keep_check PROPERTIES FIXTURES_REQUIRED literal_keep)
# Continued from its second snapshot (overfilled cells kept in the state it reads): bit for bit.
mech_restart_case(literal_keep_restart literal_keep literal_keep state_0001.h5 ${LITERAL_KEEP})
# The same run with the rest of the authors' contact law (their rolling and twisting springs,
# the linear dashpot on contacts and bridges, the velocity decay in place of Cundall's damping,
# their grain density; README "The authors' contact law") and their re-tessellation every 50
# steps: the balance, the cadence (at least one re-tessellation per 50 steps, at most that plus
# literal_keep's three: the same run on the default contact law, whose grains move further, 3
# re-tessellations on displacement against this law's 1 without the cadence), and a continuation from the second snapshot bit for bit (the rolling and
# twisting histories, the decayed velocities, the masses and the cadence come back).
set(LITERAL_CAPDEM_LAW ${LITERAL_KEEP} -dem_modulus 2121.32 -dem_rolling capdem -dem_twisting capdem
          -dem_damping linear -dem_velocity_decay 1 -dem_global_damping 0 -mech_grain_density 1.909859
          -mech_retess_every 50)
add_test(NAME literal_capdem_law COMMAND ${WP} ${LITERAL_CAPDEM_LAW} -output_dir ${RD}/literal_capdem_law)
set_tests_properties(literal_capdem_law PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP literal_capdem_law
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME literal_capdem_law_balance COMMAND ${PY} ${CHECK} ${RD}/literal_capdem_law 0.45 0.6)
add_test(NAME literal_capdem_law_cadence
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_mechanics.py cadence ${RD}/literal_capdem_law 50
          ${RD}/literal_keep)
set_tests_properties(literal_capdem_law_balance PROPERTIES FIXTURES_REQUIRED literal_capdem_law)
set_tests_properties(literal_capdem_law_cadence PROPERTIES FIXTURES_REQUIRED "literal_capdem_law;literal_keep")
mech_restart_case(literal_capdem_law_restart literal_capdem_law literal_capdem_law state_0001.h5
                  ${LITERAL_CAPDEM_LAW})
# benchmarks/capdem_moving.py on the two reduced runs (their window ends before the authors'
# S_r points: every row written, the points left empty): it reads them, writes its table with
# one row per run and point plus its count of psi jumps, and draws its figure.
add_test(NAME capdem_moving_script
  COMMAND sh -c "rm -rf '${RD}/capdem_moving' && /usr/bin/python3 '${CMAKE_SOURCE_DIR}/benchmarks/capdem_moving.py' 'law=${RD}/literal_capdem_law' 'keep=${RD}/literal_keep' --out '${RD}/capdem_moving' && test -s '${RD}/capdem_moving/capdem_moving.png' && /usr/bin/python3 '${CMAKE_SOURCE_DIR}/benchmarks/check_bench_csv.py' '${RD}/capdem_moving/capdem_moving.csv' --columns run,branch,Sr,time,psi_bar,authors_psi,relative --rows 20")
set_tests_properties(capdem_moving_script PROPERTIES FIXTURES_REQUIRED "literal_capdem_law;literal_keep")

foreach(np 2 3)
  add_test(NAME ranks_compare_np${np}
    COMMAND ${PY} ${CHECK} ${RD}/ranks_np${np} 0.4 0.6 --compare ${RD}/ranks_np1 0.02)
  set_tests_properties(ranks_compare_np${np} PROPERTIES FIXTURES_REQUIRED "ranks_np1;ranks_np${np}")
endforeach()

# Bad inputs live in tests/reliability (a table of cases run by bad_input_table.py).
# An -initial_state of another schema (the packing cache file) is refused.
string(REPLACE ";" " " SMALL_ARGS "${SMALL}")
add_test(NAME bad_schema COMMAND sh -c "${EXPECT} 2 'schema wetpack-packing version 1, expected wetpack-state' ${WP} ${SMALL_ARGS} -output_dir ${RD}/bad_schema -initial_state $(ls ${RD}/packings/*.h5 | head -n 1)")
set_tests_properties(bad_schema PROPERTIES FIXTURES_REQUIRED packing ENVIRONMENT "${WETPACK_MPI_ENV}")

# -help lists wetpack's options with units.
# An exception inside a PETSc callback (the test-only WETPACK_TEST_FAULT=throw_residual throws
# in the residual of the second step): one clear line, exit status 1, no PETSc traceback, every
# log stage popped (main reports a stage left open) and -log_view still printed.
add_test(NAME callback_exception COMMAND sh -c "WETPACK_TEST_FAULT=throw_residual:2 ${EXPECT} 1 '^wetpack: error: residual callback of the flow solver: test fault.*; state written to .*/snapshots/state_0001.h5' ${WP} ${SMALL_ARGS} -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 1 -output_plots 0 -output_dir ${RD}/callback_exception -log_view :${RD}/callback_exception.log && grep -q 'Summary of Stages' ${RD}/callback_exception.log && test -s ${RD}/callback_exception/snapshots/state_0001.h5")
set_tests_properties(callback_exception PROPERTIES FIXTURES_REQUIRED packing FAIL_REGULAR_EXPRESSION "left open;PETSC ERROR;0 passed")
add_test(NAME help COMMAND ${WP} -help)
set_tests_properties(help PROPERTIES ENVIRONMENT "${WETPACK_MPI_ENV}"
  PASS_REGULAR_EXPRESSION "-packing_porosity <0.37>.*-water_theta_min <5>: receding contact angle.*deg")

# Solver alternatives give the same retention curve as the analytic Jacobian: finite-difference
# colouring, Jacobian-free Newton-Krylov preconditioned by the analytic matrix, SNESVI bounds.
# The VI run takes other steps (no predictor, cut steps at active bounds): at the default step
# control (BDF2, 0.1/500, sample limit 0.035) the two curves differ by up to 3.2 % pointwise
# while each lies within 0.53 % and 0.20 % (loop error) of a fine reference (-dt_target_dS 0.002
# -dt_max 5), so its bound is 4 % (2.4 % and 3 % at the 23 Dec control, 0.05/200).
# The volume unknown solves the same equations as the default air unknown (the same steps
# but a cell's Newton path above S_rc), so its curve agrees to the solver's tolerance.
foreach(alt fd_color mf_operator vi volume)
  set(ALT_TOL 0.02)
  if(alt STREQUAL "vi")
    set(ALT_ARGS -transport_bounds vi)
    set(ALT_TOL 0.04)
  elseif(alt STREQUAL "volume")
    set(ALT_ARGS -transport_unknown volume)
    set(ALT_TOL 1e-4)
  else()
    set(ALT_ARGS -flow_snes_${alt})
  endif()
  add_test(NAME solver_${alt}
    COMMAND ${WP} ${SMALL} -scan_s_min 0.4 -scan_s_max 0.6 -scan_cycles 1 -output_plots 0
            -output_dir ${RD}/solver_${alt} ${ALT_ARGS})
  set_tests_properties(solver_${alt} PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP solver_${alt}
                       ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 600)
  add_test(NAME solver_${alt}_compare
    COMMAND ${PY} ${CHECK} ${RD}/solver_${alt} 0.4 0.6 --compare ${RD}/ranks_np1 ${ALT_TOL})
  set_tests_properties(solver_${alt}_compare PROPERTIES FIXTURES_REQUIRED "ranks_np1;solver_${alt}")
endforeach()

# The chop at S_rc (default -transport_chop_air 0.1) against none, on the 500-grain column's
# first wetting to S_r 0.9 (the top cells enter the air region): the same steps and curve to
# the solver's tolerance, fewer Newton iterations (check_air_chop.py). At the step control of
# the sixteenth session (0.1/500, sample limit 0.035): with today's longer steps the two runs'
# solver-tolerance differences move one step-size decision (16 against 17 steps), and the
# test compares Newton's path, not the step control.
foreach(chop 0.1 0)
  add_test(NAME air_chop_${chop}
    COMMAND ${WP} ${SMALL} -scan_s_min 0.3 -scan_s_max 0.9 -scan_cycles 0 -output_plots 0
            -dt_target_dS 0.1 -dt_max 500 -dt_target_dSr 0.035
            -output_dir ${RD}/air_chop_${chop} -transport_chop_air ${chop})
  set_tests_properties(air_chop_${chop} PROPERTIES FIXTURES_REQUIRED packing
                       FIXTURES_SETUP air_chop_${chop} ENVIRONMENT "${WETPACK_MPI_ENV}")
endforeach()
add_test(NAME air_chop_compare
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_air_chop.py ${RD}/air_chop_0.1 ${RD}/air_chop_0)
set_tests_properties(air_chop_compare PROPERTIES FIXTURES_REQUIRED "air_chop_0.1;air_chop_0")
# Fixed-step time convergence with moving angles started mid-range (-water_theta_initial 45 in
# 0-170 deg, so no bridge reaches a clamp in this window): the loop error between DT and DT/2
# falls >= 2.5x per halving (measured 3.8x, 3.5x; from theta_min, at the clamp, 1.7x and 1.8x).
foreach(dt 4 2 1 0.5)
  add_test(NAME time_order_dt${dt}
    COMMAND ${WP} ${SMALL} -load_mode homogeneous -load_rate 0.001 -scan_s_min 0.45 -scan_s_max 0.55
            -scan_cycles 1 -dt_adapt 0 -dt_initial ${dt} -dt_max 50 -scan_dt_after_turn 100
            -water_theta_min 0 -water_theta_max 170 -water_theta_initial 45 -output_plots 0
            -output_dir ${RD}/time_order_dt${dt})
  set_tests_properties(time_order_dt${dt} PROPERTIES FIXTURES_REQUIRED packing
                       FIXTURES_SETUP time_order_dt${dt} ENVIRONMENT "${WETPACK_MPI_ENV}")
endforeach()
add_test(NAME time_order_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_time_order.py 2.5 ${RD}/time_order_dt4
          ${RD}/time_order_dt2 ${RD}/time_order_dt1 ${RD}/time_order_dt0.5)
set_tests_properties(time_order_check PROPERTIES
                     FIXTURES_REQUIRED "time_order_dt4;time_order_dt2;time_order_dt1;time_order_dt0.5")
# The retention curve inside the steps (-output_curve_dSr, README "The retention curve between
# steps"): long steps (no sample limit, cell limit 0.2, dt_max 1000) on the 500-grain column,
# window 0.3-0.7. The curve changes no step (retention.csv byte for byte), its points sit at
# multiples of 0.01 inside their steps, and against a small-step reference its loop error is
# at most 0.2 of the steps' (measured 0.30 % against 4.4 %) and below 0.6 %. At 2 ranks the
# curve is one rank's within 1e-6 (loop error of one against the other).
set(CURVE_OPTS ${SMALL} -scan_s_min 0.3 -scan_s_max 0.7 -scan_cycles 1 -output_plots 0)
set(CURVE_LONG -dt_target_dSr 0 -dt_target_dS 0.2 -dt_max 1000)
add_test(NAME curve_reference
  COMMAND ${WP} ${CURVE_OPTS} -dt_target_dS 0.01 -dt_target_dSr 0.002 -dt_max 20 -output_dir ${RD}/curve_reference)
add_test(NAME curve_plain COMMAND ${WP} ${CURVE_OPTS} ${CURVE_LONG} -output_dir ${RD}/curve_plain)
foreach(np 1 2)
  add_test(NAME curve_np${np}
    COMMAND ${WETPACK_MPIEXEC} ${MPIEXEC_NUMPROC_FLAG} ${np} ${WP} ${CURVE_OPTS} ${CURVE_LONG}
            -output_curve_dSr 0.01 -output_dir ${RD}/curve_np${np})
  set_tests_properties(curve_np${np} PROPERTIES PROCESSORS ${np})
endforeach()
foreach(t curve_reference curve_plain curve_np1 curve_np2)
  set_tests_properties(${t} PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP ${t}
                       ENVIRONMENT "${WETPACK_MPI_ENV}")
endforeach()
add_test(NAME curve_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_curve.py ${RD}/curve_np1 ${RD}/curve_plain
          ${RD}/curve_reference 0.01 0.2 0.006 0.3,0.7)
set_tests_properties(curve_check PROPERTIES FIXTURES_REQUIRED "curve_reference;curve_plain;curve_np1")
add_test(NAME curve_ranks
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_curve.py --ranks ${RD}/curve_np2 ${RD}/curve_np1 1e-6 0.3,0.7)
set_tests_properties(curve_ranks PROPERTIES FIXTURES_REQUIRED "curve_np1;curve_np2")
# Stage files inside the steps (README "Stage files"): the long-step run's stages sit at their
# S_r (the state interpolated inside the step that passed it, as the curve's points), their
# snapshots at that step's end; each stage's cells within 0.01 RMS of S of the small-step
# reference's (measured 0.0015-0.0045), and the same at 2 ranks (to 1e-6).
add_test(NAME stages_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_stages.py ${RD}/curve_np1 ${RD}/curve_reference
          0.01 wetting_c0_S0.70,drainage_c1_S0.50,wetting_c1_S0.50 --ranks ${RD}/curve_np2)
set_tests_properties(stages_check PROPERTIES
                     FIXTURES_REQUIRED "curve_reference;curve_np1;curve_np2")
# The same comparison by the benchmark script (benchmarks/study/stage_profiles.py), its CSV:
# the reference against itself (RMS 0) and the long-step run, each stage within 0.01.
add_test(NAME bench_stage_profiles
  COMMAND ${PY} ${CMAKE_SOURCE_DIR}/benchmarks/study/stage_profiles.py ${RD}/curve_reference
          ${RD}/curve_reference ${RD}/curve_np1 --max-rms 0.01 --csv ${RD}/stage_profiles.csv)
set_tests_properties(bench_stage_profiles PROPERTIES FIXTURES_REQUIRED "curve_reference;curve_np1"
                     LABELS bench)
# -scan_loop_tol on the curve (README "Loop change"): the 500-grain column, window 0.3-0.7,
# six cycles asked at a tolerance of 1e-4. The loop changes (7.3e-3, then 1.2e-6) are read off
# retention_curve.csv and logged in run.log, and the run stops as converged after loop 3.
add_test(NAME loop_tol_run
  COMMAND ${WP} ${CURVE_OPTS} -scan_cycles 6 -scan_loop_tol 1e-4 -output_dir ${RD}/loop_tol)
set_tests_properties(loop_tol_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP loop_tol
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME loop_tol_check
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_loop_tol.py ${RD}/loop_tol 1e-4 3)
set_tests_properties(loop_tol_check PROPERTIES FIXTURES_REQUIRED loop_tol)
# A failed line search after a chopped update: the step is solved again without the chop, and
# a line search that PETSc reports as convergence by step norm is a failed solve (before, the
# step was accepted unchanged and the run stalled at S_r 0.45; stability map, Delta p 0.04).
add_test(NAME air_chop_retry_run
  COMMAND ${WP} ${SMALL} -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 1 -load_mode boundary
          -load_delta_p 0.04 -dt_adapt 0 -dt_initial 10 -dt_max 50 -scan_dt_after_turn 10
          -transport_time_scheme be -output_plots 0 -output_dir ${RD}/air_chop_retry)
set_tests_properties(air_chop_retry_run PROPERTIES FIXTURES_REQUIRED packing
                     FIXTURES_SETUP air_chop_retry ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME air_chop_retry
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_air_chop.py --retry ${RD}/air_chop_retry)
set_tests_properties(air_chop_retry PROPERTIES FIXTURES_REQUIRED air_chop_retry)

# PETSc's own Jacobian test on a wet 2500-grain sample (the first step of a run: bridges,
# entrapped air, angles resting on theta_min and free ones): every Jacobian's relative
# Frobenius difference to PETSc's finite-difference one must be small.
add_test(NAME packing_2500 COMMAND ${WP} -run dry -packing_cache_dir ${RD}/packings -quiet -overwrite
         -output_dir ${RD}/dry2500)
set_tests_properties(packing_2500 PROPERTIES FIXTURES_SETUP packing_2500 ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 600)
add_test(NAME snes_test_jacobian_2500
  COMMAND sh -c "${WP} -packing_cache_dir ${RD}/packings -quiet -overwrite -scan_s_min 0.4 -scan_s_max 0.6 -output_plots 0 -output_dir ${RD}/testjac -scan_max_time 0.05 -flow_snes_test_jacobian | ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_test_jacobian.py 1e-5")
set_tests_properties(snes_test_jacobian_2500 PROPERTIES FIXTURES_REQUIRED packing_2500 ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 900)

# The explicit baseline runs and reports its stability estimate.
add_test(NAME explicit_baseline
  COMMAND ${WP} ${SMALL} -scan_s_min 0.48 -scan_s_max 0.52 -scan_cycles 0 -output_plots 0
          -output_dir ${RD}/explicit -transport_scheme explicit -dt_initial 0.05)
set_tests_properties(explicit_baseline PROPERTIES FIXTURES_REQUIRED packing ENVIRONMENT "${WETPACK_MPI_ENV}"
                     TIMEOUT 600 PASS_REGULAR_EXPRESSION "stability estimate at the start: dt < [0-9]")

# Issue 5 physics: contact-angle hysteresis against rate-dependent (wetting-front) hysteresis.
# Homogeneous runs and nested windows on the shared 500-grain packing; boundary runs on a
# 1000-grain column as tall as the default scene (41.7 diameters).
set(TALL -packing_n 1000 -packing_aspect 1,1,8.3333 -packing_cache_dir ${RD}/packings -quiet -overwrite -output_plots 0)
set(PHYS_HOMOG -load_mode homogeneous -load_rate 0.001)
set(PHYS_FIXED -water_theta_min 45 -water_theta_max 45)
set(PHYS_W46 -scan_s_min 0.4 -scan_s_max 0.6)
add_test(NAME physics_packing_tall COMMAND ${WP} -run dry ${TALL} -output_dir ${RD}/physics_dry_tall)
set_tests_properties(physics_packing_tall PROPERTIES FIXTURES_SETUP packing_tall ENVIRONMENT "${WETPACK_MPI_ENV}")
function(physics_run name fixture)
  add_test(NAME physics_run_${name} COMMAND ${WP} ${ARGN} -output_dir ${RD}/physics_${name})
  set_tests_properties(physics_run_${name} PROPERTIES FIXTURES_REQUIRED ${fixture}
                       FIXTURES_SETUP physics_${name} ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 600)
endfunction()
physics_run(fixed_homog packing ${SMALL} -output_plots 0 ${PHYS_HOMOG} ${PHYS_FIXED} ${PHYS_W46} -scan_cycles 1)
physics_run(dyn_homog packing ${SMALL} -output_plots 0 ${PHYS_HOMOG} ${PHYS_W46} -scan_cycles 3)
physics_run(dyn_w0.2-0.8 packing ${SMALL} -output_plots 0 ${PHYS_HOMOG} -scan_s_min 0.2 -scan_s_max 0.8 -scan_cycles 1)
physics_run(dyn_w0.1-0.9 packing ${SMALL} -output_plots 0 ${PHYS_HOMOG} -scan_s_min 0.1 -scan_s_max 0.9 -scan_cycles 1)
# Boundary loading at the default -load_delta_p (0.00125) and at half of it.
physics_run(fixed_boundary packing_tall ${TALL} ${PHYS_FIXED} ${PHYS_W46} -scan_cycles 1)
physics_run(dyn_boundary packing_tall ${TALL} ${PHYS_W46} -scan_cycles 2)
physics_run(fixed_boundary_half packing_tall ${TALL} ${PHYS_FIXED} ${PHYS_W46} -scan_cycles 1 -load_delta_p 0.000625)
add_test(NAME physics_hysteresis
  COMMAND ${PY} ${CMAKE_SOURCE_DIR}/tests/physics/hysteresis_checks.py
          ${RD}/physics_fixed_homog ${RD}/physics_dyn_homog ${RD}/physics_fixed_boundary
          ${RD}/physics_dyn_boundary ${RD}/physics_fixed_boundary_half
          ${RD}/physics_dyn_homog ${RD}/physics_dyn_w0.2-0.8 ${RD}/physics_dyn_w0.1-0.9)
set_tests_properties(physics_hysteresis PROPERTIES FIXTURES_REQUIRED
  "physics_fixed_homog;physics_dyn_homog;physics_dyn_w0.2-0.8;physics_dyn_w0.1-0.9;physics_fixed_boundary;physics_dyn_boundary;physics_fixed_boundary_half")

# Restart: a run continues from the end snapshot of another (water by grain id, bridges and
# angles, stepping and controller state); its first row is the state it was started from.
add_test(NAME restart_first COMMAND ${WP} ${SMALL} -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 1
         -output_plots 0 -output_dir ${RD}/restart_a)
set_tests_properties(restart_first PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP restart_a
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME restart_continue COMMAND sh -c "${WP} ${SMALL_ARGS} -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 2 -output_plots 0 -output_dir ${RD}/restart_b -initial_state $(ls ${RD}/restart_a/snapshots/state_*.h5 | tail -n 1) && ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_restart.py ${RD}/restart_a ${RD}/restart_b")
set_tests_properties(restart_continue PROPERTIES FIXTURES_REQUIRED restart_a ENVIRONMENT "${WETPACK_MPI_ENV}")

# Results must not change: reduced runs against stored retention tables (tests/regression/golden).
# The boundary (ranks_np1), homogeneous (physics_dyn_homog) and capdem (scene_capdem) runs are
# adaptive; golden_fixed_dt runs homogeneous loading at a fixed step.
set(GOLDEN ${CMAKE_CURRENT_SOURCE_DIR}/golden)
set(CHECK_GOLDEN ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.py)
add_test(NAME golden_fixed_dt COMMAND ${WP} ${SMALL} -load_mode homogeneous -load_rate 0.001 -scan_s_min 0.45
         -scan_s_max 0.55 -scan_cycles 1 -dt_initial 2 -dt_min 2 -dt_max 2 -output_plots 0 -output_dir ${RD}/golden_fixed_dt)
set_tests_properties(golden_fixed_dt PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP golden_fixed_dt
                     ENVIRONMENT "${WETPACK_MPI_ENV}")
foreach(g "fixed_dt;golden_fixed_dt;fixed;0.45;0.55" "boundary;ranks_np1;adaptive;0.4;0.6"
          "homogeneous;physics_dyn_homog;adaptive;0.4;0.6" "capdem;capdem;adaptive;0.45;0.55")
  list(GET g 0 name)
  list(GET g 1 dir)
  list(GET g 2 mode)
  list(GET g 3 lo)
  list(GET g 4 hi)
  set(fixture ${dir})
  if(dir STREQUAL "capdem")
    set(fixture scene_capdem)
  elseif(dir STREQUAL "physics_dyn_homog")
    set(fixture physics_dyn_homog)
  endif()
  add_test(NAME golden_compare_${name} COMMAND ${PY} ${CHECK_GOLDEN} ${RD}/${dir} ${GOLDEN}/${name}.csv ${mode} ${lo} ${hi})
  set_tests_properties(golden_compare_${name} PROPERTIES FIXTURES_REQUIRED ${fixture})
endforeach()

# -dt_adapt 0: a fixed step, shortened only to land on the turning points.
add_test(NAME dt_fixed_run COMMAND ${WP} ${SMALL} -load_mode homogeneous -load_rate 0.001 -scan_s_min 0.45
         -scan_s_max 0.55 -scan_cycles 1 -dt_adapt 0 -dt_initial 4 -scan_dt_after_turn 100 -output_plots 0
         -output_dir ${RD}/dt_fixed)
set_tests_properties(dt_fixed_run PROPERTIES FIXTURES_REQUIRED packing FIXTURES_SETUP dt_fixed ENVIRONMENT "${WETPACK_MPI_ENV}")
add_test(NAME dt_fixed_check COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_fixed_dt.py ${RD}/dt_fixed 4 0.45 0.55)
set_tests_properties(dt_fixed_check PROPERTIES FIXTURES_REQUIRED dt_fixed)
include(${CMAKE_CURRENT_SOURCE_DIR}/term_jacobians.cmake)

# Tiled packings (-packing_tile): grain count, porosity, overlaps and the structure factor at
# the tile wavevectors, exact copies at 1 and 2 ranks, and the relaxation that breaks the
# tile periodicity (check_tiling.py).
add_test(NAME tiling_exact
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_tiling.py exact ${WP} ${RD}/packings ${RD}/tiling
          ${WETPACK_MPIEXEC})
add_test(NAME tiling_relaxed
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_tiling.py relaxed ${WP} ${RD}/packings ${RD}/tiling_relaxed)
set_tests_properties(tiling_exact tiling_relaxed PROPERTIES FIXTURES_REQUIRED packing
                     ENVIRONMENT "${WETPACK_MPI_ENV}" PASS_REGULAR_EXPRESSION "1 passed, 0 failed")
set_tests_properties(tiling_exact PROPERTIES PROCESSORS 2)

# The loose packing protocol (-packing_protocol loose): porosity and coordination against
# the dense packing, drawn radii kept, identical at 1 and 2 ranks (check_loose_packing.py).
add_test(NAME packing_loose
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_loose_packing.py ${WP} ${RD}/packings ${RD}/packing_loose
          ${WETPACK_MPIEXEC})
set_tests_properties(packing_loose PROPERTIES FIXTURES_REQUIRED packing PROCESSORS 2
                     ENVIRONMENT "${WETPACK_MPI_ENV}" PASS_REGULAR_EXPRESSION "1 passed, 0 failed")

# Packing files read in parallel: a CSV, an x y z r file and a LAMMPS dump imported at 1, 2 and
# 3 ranks export the same CSV byte for byte (check_import_ranks.py).
add_test(NAME packing_import_ranks
  COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_import_ranks.py ${WP} ${RD}/packings ${RD}/import_ranks
          ${WETPACK_MPIEXEC})
set_tests_properties(packing_import_ranks PROPERTIES FIXTURES_REQUIRED packing PROCESSORS 2
                     ENVIRONMENT "${WETPACK_MPI_ENV}" PASS_REGULAR_EXPRESSION "1 passed, 0 failed")

include(${CMAKE_CURRENT_SOURCE_DIR}/mechanics.cmake)

# The Soulie calibration warning belongs to runs that use Soulie's fit: an exact-law run
# (-bridge_law exact, its bridges far outside v <= 0.05 as well) prints none.
add_test(NAME warning_soulie_not_exact
  COMMAND ${WP} ${SMALL} -bridge_law exact -scan_s_min 0.45 -scan_s_max 0.55 -scan_cycles 0
          -scan_max_time 2 -output_plots 0 -output_dir ${RD}/warning_exact)
set_tests_properties(warning_soulie_not_exact PROPERTIES FIXTURES_REQUIRED packing
  ENVIRONMENT "${WETPACK_MPI_ENV}" FAIL_REGULAR_EXPRESSION "Soulie's force was fitted")

# A run on a packing just made equals, bit for bit, a run on its cached copy (the made packing
# is what the cache file holds: no protocol springs, grains in id order).
add_test(NAME packing_fresh_equals_cached
  COMMAND sh -c "rm -rf '${RD}/fresh_cache' '${RD}/fresh_a' '${RD}/fresh_b' && for r in fresh_a fresh_b; do '$<TARGET_FILE:wetpack>' -packing_n 300 -packing_aspect 1,1,2 -packing_cache_dir '${RD}/fresh_cache' -quiet -overwrite -scan_s_min 0.45 -scan_s_max 0.55 -scan_max_time 40 -output_plots 0 -output_dir '${RD}/'$r || exit 1; done && grep -q '(generated)' '${RD}/fresh_a/run.log' && grep -q '(cache)' '${RD}/fresh_b/run.log' && cmp '${RD}/fresh_a/retention.csv' '${RD}/fresh_b/retention.csv'")
set_tests_properties(packing_fresh_equals_cached PROPERTIES ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 120)
