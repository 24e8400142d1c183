# One -snes_test_jacobian case per residual term (issue 9; DEVELOPERS' rule "each term's
# Jacobian is checked"): PETSc compares every analytic Jacobian of the first steps with its
# finite-difference one, and check_test_jacobian.py requires ||J - Jfd||_F/||J||_F < 1e-5 for
# all of them. The sample is 250 grains in a 1:1:2 box (its own cached packing); -dt_initial 1
# lets the flux terms outweigh the storage's identity, -water_s_rc 0.45 puts every cell above
# S_rc (entrapped air on), and the first steps of wetting have angles both resting on theta_min
# and free. A 10 % error in the term's own derivative makes each case fail (checked by hand:
# fixed flux 2.4e-4, reservoir 9e-3, homogeneous/internal 3e-3, pair driver 2.5, toroidal 3e-3).
set(TJ_PACK -packing_n 250 -packing_aspect 1,1,2 -packing_cache_dir ${RD}/packings -quiet -overwrite)
set(TJ ${TJ_PACK} -output_plots 0 -scan_s_min 0.4 -scan_s_max 0.6 -dt_initial 1 -flow_snes_test_jacobian)
string(REPLACE ";" " " TJ_ARGS "${TJ}")
add_test(NAME term_jacobian_packing COMMAND ${WP} -run dry ${TJ_PACK} -output_dir ${RD}/term_jacobian_dry)
set_tests_properties(term_jacobian_packing PROPERTIES FIXTURES_SETUP packing_250 ENVIRONMENT "${WETPACK_MPI_ENV}")

function(term_jacobian name)
  string(REPLACE ";" " " args "${ARGN}")
  add_test(NAME term_jacobian_${name}
    COMMAND sh -c "${WP} ${TJ_ARGS} ${args} -output_dir ${RD}/term_jacobian_${name} | ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_test_jacobian.py 1e-5")
  set_tests_properties(term_jacobian_${name} PROPERTIES FIXTURES_REQUIRED packing_250
                       ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 60)
endfunction()

# Fixed flux K0 A dp on the top set (authors' strength 0.01), with the internal flux.
term_jacobian(fixed_flux -load_delta_p 0.01 -water_s_rc 0.45 -scan_max_time 3)
# Reservoir (K0 A / l)(psi_i - psi_res) on the top set, psi_res = 0.
term_jacobian(reservoir -load_mode reservoir -water_s_rc 0.45 -scan_max_time 3)
# Homogeneous source (state-independent) with the internal flux.
term_jacobian(homogeneous -load_mode homogeneous -load_rate 0.01 -water_s_rc 0.45 -scan_max_time 3)
# The authors' pair angle driver (theta driven by V_w,i + V_w,j).
term_jacobian(pair_driver -water_angle_driver pair -load_delta_p 0.01 -water_s_rc 0.45 -scan_max_time 3)
# Toroidal neck area at S = 0.2 (no fallback to the authors' rule on these states); one step
# only, since the neck area makes each finite-difference Jacobian cost about 1 s here.
term_jacobian(toroidal_area -water_area toroidal -scan_s_initial 0.2 -scan_s_min 0.1 -scan_s_max 0.3
              -load_delta_p 0.01 -scan_max_time 0.5)
# The capdem flux limiters (flux_limits.hpp), with a fill band 0.45-0.65 around the initial
# S = 0.5 and a link cap of 0.002, so that every limiter and its direct dependence on the
# cell water enter the Jacobian (the receiver blend widened to 1e-3 so that the finite
# differences resolve it: 9e-6 at the default 1e-5, 0.12 with dQ/dV_i dropped).
term_jacobian(limiters -transport_limit 1 -transport_limit_link 0.002 -transport_limit_fill 0.45,0.65 -transport_limit_blend 1e-3
              -load_delta_p 0.01 -water_s_rc 0.45 -scan_max_time 3)
# The cases above assemble J directly (-transport_jacobian auto = direct on one rank); the
# product form G D + H (what several ranks use) on the fixed-flux and limiter cases.
term_jacobian(product_fixed_flux -transport_jacobian product -load_delta_p 0.01 -water_s_rc 0.45 -scan_max_time 3)
term_jacobian(product_limiters -transport_jacobian product -transport_limit 1 -transport_limit_link 0.002 -transport_limit_fill 0.45,0.65
              -transport_limit_blend 1e-3 -load_delta_p 0.01 -water_s_rc 0.45 -scan_max_time 3)
# Exact (tabulated Young–Laplace) bridge law, with its neck as conduction area (issue 13).
# With PETSc's default differencing step (sqrt of machine epsilon) one of the 21 Jacobians
# differs by 5.9e-4 (the 6.4e-4 reported before), the others by ~1e-7: the mismatch sits in
# two columns (the cells of one bridge) and falls to 3.3e-4 with a step of 1e-8 and to 1.6e-8
# with 1e-9, so it is the finite difference's truncation error at a state where the residual
# curves sharply (the force's square-root fold near rupture), not a wrong derivative. The case
# differences with -flow_snes_test_err 1e-9 and holds 1e-6 (worst measured 2.2e-8).
add_test(NAME term_jacobian_exact_law
  COMMAND sh -c "${WP} ${TJ_ARGS} -bridge_law exact -water_area toroidal -load_delta_p 0.01 -water_s_rc 0.45 -scan_max_time 3 -flow_snes_test_err 1e-9 -output_dir ${RD}/term_jacobian_exact_law | ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_test_jacobian.py 1e-6")
set_tests_properties(term_jacobian_exact_law PROPERTIES FIXTURES_REQUIRED packing_250
                     ENVIRONMENT "${WETPACK_MPI_ENV}" TIMEOUT 60)
