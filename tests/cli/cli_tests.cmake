# Bad input gives exit code 2 and a message naming the file and the key (issue 2).
set(OC ${PROJECT_SOURCE_DIR}/cases/oscillating_cylinder/case.toml)
set(BAD ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_cases)
sphfem_cli_test(misspelt_required_key 2
                "misspelt\\.toml: key 'material\\.shear_modulus': missing.*unknown key 'material\\.shear_modulas'"
                run ${BAD}/misspelt.toml)
sphfem_cli_test(misspelt_optional_key 2 "case\\.toml: unknown key \"sph\\.kernal\"" run ${OC} --set sph.kernal=gauss)
sphfem_cli_test(negative_modulus 2 "negative_modulus\\.toml: key 'material\\.bulk_modulus': expected a number > 0, found -1"
                run ${BAD}/negative_modulus.toml)
# A solid's time.courant reaches 2 (sweeps past the linear limit, docs/method.md); above it is refused.
sphfem_cli_test(courant_above_range 2 "key 'time\\.courant': expected a number in \\(0, 2\\], found 2\\.5"
                run ${OC} --set time.courant=2.5)
sphfem_cli_test(zero_spacing 2 "key 'discretisation\\.spacing': expected a number > 0, found 0"
                run ${OC} --set discretisation.spacing=0)
sphfem_cli_test(wrong_type 2 "key 'geometry\\.radius': expected a number > 0, found a string"
                run ${OC} "--set" "geometry.radius=\"big\"")
sphfem_cli_test(missing_key 2 "missing_key\\.toml: key 'time\\.end': missing" run ${BAD}/missing_key.toml)
sphfem_cli_test(unknown_enum 2 "key 'sph\\.kernel': expected one of \"wendland_c2\", \"cubic_spline\", \"wendland_c4\", found \"gauss\""
                run ${OC} --set sph.kernel=gauss)
sphfem_cli_test(syntax_error 2 "syntax_error\\.toml:3:[0-9]+: TOML syntax error" run ${BAD}/syntax_error.toml)
sphfem_cli_test(describe_lists_keys 0 "material\\.shear_modulus +357100 +Pa +shear modulus mu" describe ${OC})
sphfem_cli_test(smoke_oscillating_cylinder 0 "sph: completed" run ${OC} --max-steps 20 --out smoke)
# Fluids (issue 6): every case smoke-tested; --solver fem on a fluid case and a solid-only key in a
# fluid case are bad input.
if(SPHFEM_WITH_FLUIDS)
set(FLUIDS ${PROJECT_SOURCE_DIR}/cases)
sphfem_cli_test(smoke_hydrostatic_column 0 "sph: completed" run ${FLUIDS}/hydrostatic_column/case.toml --max-steps 20 --out smoke_hs)
sphfem_cli_test(smoke_dam_break_2d 0 "sph: completed" run ${FLUIDS}/dam_break_2d/case.toml --max-steps 20 --out smoke_db)
sphfem_cli_test(smoke_dam_break_cylinder 0 "sph: completed" run ${FLUIDS}/dam_break_cylinder/case.toml --max-steps 20 --set discretisation.spacing=0.05 --out smoke_dbc)
sphfem_cli_test(smoke_poiseuille 0 "sph: completed" run ${FLUIDS}/poiseuille/case.toml --max-steps 20 --out smoke_po)
sphfem_cli_test(smoke_taylor_green 0 "sph: completed" run ${FLUIDS}/taylor_green/case.toml --max-steps 20 --out smoke_tg)
sphfem_cli_test(fluid_passes_logged 0 "sph: passes: kick\\+drift.*density \\(Eq\\. 20\\).*wall_pressure.*gravity" run ${FLUIDS}/dam_break_2d/case.toml --max-steps 1 --out smoke_db1)
sphfem_cli_test(fluid_fem_solver 2 "fluid scenes .* run with the SPH solver only" run ${FLUIDS}/dam_break_2d/case.toml --solver fem)
sphfem_cli_test(fluid_rejects_solid_key 2 "unknown key \"material\\.shear_modulus\"" run ${FLUIDS}/dam_break_2d/case.toml --set material.shear_modulus=1e6)
sphfem_cli_test(describe_fluid 0 "fluid\\.mach +0\\.1 +- +Mach number" describe ${FLUIDS}/dam_break_2d/case.toml)
sphfem_cli_test(solid_rejects_fluid_key 2 "unknown key \"fluid\\.density\"" run ${OC} --set fluid.density=1000)
# A fluid at rest without gravity has zero energy: round-off is not a blow-up (runaway detection).
sphfem_cli_test(fluid_at_rest_is_stable 0 "sph: completed.*energy error [0-9.]+e-(1[0-9]|[2-9][0-9])"
                run ${CMAKE_CURRENT_SOURCE_DIR}/cli/good_cases/fluid_block_at_rest.toml --out rest)
# sphfem bench times the fluid solver on the dam break and derives its memory per fluid particle (issue 7).
sphfem_cli_test(bench_fluid 0 "fluid: peak memory per fluid particle \\(from the two sizes, 1 threads\\): -?[0-9]+ bytes"
                bench --solvers fluid --fluid-case ${FLUIDS}/dam_break_cylinder/case.toml --fluid-spacings 0.06,0.05 --threads 1 --steps 3 --repeat 2 --out bench_fluid)
endif()
sphfem_cli_test(bench_sph 0 "sph +0\\.12 +[0-9]+ +[0-9]+ +1 +[0-9.]+ +particle-step.*sph: peak memory per particle"
                bench --solvers sph --case ${OC} --spacings 0.16,0.12 --threads 1 --steps 3 --repeat 2 --out bench_sph)
# bench --time-to-solution (issue 13 item 4): a malformed study is bad input naming the expected form.
sphfem_cli_test(bench_tts_bad_study 2 "--study 'x\\.toml:abc:2': expected CASE\\.toml:COARSEST_SPACING_M:LEVELS"
                bench --time-to-solution --study x.toml:abc:2 --out bench_tts_bad)

# Solids: every case smoke-tested for a few steps (style.md), on both solvers where deal.II is built.
set(TB ${PROJECT_SOURCE_DIR}/cases/taylor_bar/case.toml)
sphfem_cli_test(smoke_taylor_bar 0 "sph: completed" run ${TB} --max-steps 20 --out smoke_tb)
sphfem_cli_test(solid_passes_logged 0 "sph: passes: deformation_gradient\\+stress.*j2_plasticity.*internal_force.*rigid_wall"
                run ${TB} --max-steps 1 --out smoke_tb1)
# A run that goes unstable (here a fixed step 4.7x the Eq. (13) bound) stops with exit code 3 and
# names step, time and quantity.
sphfem_cli_test(runaway_exit_code 3 "unstable at step [0-9]+ \\(t = [0-9.e+-]+ s\\): (particle [0-9]+|total energy)"
                run ${OC} --set time.step=0.01 --set discretisation.spacing=0.16 --out runaway)
if(SPHFEM_HAVE_DEALII)
  sphfem_cli_test(smoke_fem_oscillating_cylinder 0 "completed" run ${OC} --solver fem --max-steps 20 --out smoke_fem_oc)
  sphfem_cli_test(smoke_fem_taylor_bar 0 "completed" run ${TB} --solver fem --max-steps 20 --out smoke_fem_tb)
  # Through the FE plugin (apps/fem_plugin.h) an instability is still exit 3 with its message.
  sphfem_cli_test(runaway_exit_code_fem 3 "unstable at step [0-9]+ \\(t = [0-9.e+-]+ s\\): .*The last good output is kept"
                  run ${OC} --solver fem --set time.step=0.01 --set discretisation.spacing=0.16 --out runaway_fem)
endif()
# Manufactured solutions (issue 12): the [manufactured] keys are described, validated, and both
# shipped MMS cases run.
set(MMS ${PROJECT_SOURCE_DIR}/cases/mms_box/case.toml)
sphfem_cli_test(mms_describe 0 "manufactured\\.amplitude +0\\.05 +- +peak displacement amplitude" describe ${MMS})
sphfem_cli_test(mms_amplitude_range 2 "key 'manufactured\\.amplitude': expected a number in \\(0, 0\\.15\\], found 0\\.3"
                run ${MMS} --set manufactured.amplitude=0.3)
sphfem_cli_test(mms_rejects_fixed_nodes 2 "key 'boundary\\.fixed': expected none with a manufactured solution"
                run ${MMS} "--set" "boundary.fixed=[\"base\"]")
sphfem_cli_test(mms_rejects_2d 2 "key 'manufactured\\.motion': a manufactured solution needs case\\.dimension = 3"
                run ${MMS} --set case.dimension=2)
sphfem_cli_test(smoke_mms_box 0 "energy blow-up check is off.*sph: completed" run ${MMS} --max-steps 5 --out smoke_mms)
sphfem_cli_test(smoke_mms_cylinder 0 "manufactured_source.*sph: completed"
                run ${PROJECT_SOURCE_DIR}/cases/mms_cylinder/case.toml --max-steps 5 --out smoke_mmsc)
if(SPHFEM_HAVE_DEALII)
  sphfem_cli_test(smoke_mms_box_fem 0 "manufactured_drive.*energy blow-up check off.*fem: completed"
                  run ${MMS} --solver fem --max-steps 5 --out smoke_mms_fem)
  sphfem_cli_test(smoke_mms_cylinder_fem 0 "manufactured_source.*fem: completed"
                  run ${PROJECT_SOURCE_DIR}/cases/mms_cylinder/case.toml --solver fem --max-steps 5 --out smoke_mmsc_fem)
endif()

# sphfem diff RUN GOLD (issue 12, gold files) on a hand-made gold (cli/gold/gold/tolerances.toml says
# which value is within which tolerance): 0 within, 4 differs (file, column, row, values), 2 bad input.
set(GD ${CMAKE_CURRENT_SOURCE_DIR}/cli/gold)
sphfem_cli_test(diff_within_tolerance 0 "all 5 quantities within tolerance" diff ${GD}/run_ok ${GD}/gold)
sphfem_cli_test(diff_differs 4
                "DIFFERS sph/history.csv tip_displacement_x_m: 1 of 3 values outside tolerance \\(abs 1\\.000e-09, rel 1\\.000e-06.*sph/history.csv tip_displacement_x_m row 3 \\(time_s = 0\\.02\\): run 1\\.01000+e\\+00 gold 1\\.0+e\\+00 .d. 1\\.000e-02 rel 1\\.000e-02.*summary.json sph/analysis/profile_p_Pa \\[1\\]: run 5\\.050+e\\+01 gold 5\\.0+e\\+01.*2 of 5 quantities outside tolerance"
                diff ${GD}/run_differs ${GD}/gold)
sphfem_cli_test(diff_missing_gold 2 "no_such_gold: no such gold directory" diff ${GD}/run_ok ${GD}/no_such_gold)
sphfem_cli_test(diff_missing_run_column 2 "run_missing_column/sph/history.csv: no column 'tip_displacement_x_m' \\(it has: time_s, momentum_z_kg_m_s\\)"
                diff ${GD}/run_missing_column ${GD}/gold)
sphfem_cli_test(diff_unknown_column 2 "unknown_column.toml: quantity 'momentum_y_kg_m_s' is not in the gold file .*sph/history.csv \\(it has: momentum_z_kg_m_s, time_s, tip_displacement_x_m\\)"
                diff ${GD}/run_ok ${GD}/gold --tolerances ${GD}/bad/unknown_column.toml)
sphfem_cli_test(diff_untolerated_column 2 "history.csv: 'momentum_z_kg_m_s' has no \\[\\[quantity\\]\\] in .*untolerated.toml"
                diff ${GD}/run_ok ${GD}/gold --tolerances ${GD}/bad/untolerated.toml)
sphfem_cli_test(diff_below_spread 2 "below_spread.toml: quantity 2 'tip_displacement_x_m' of sph/history.csv: tolerance \\(abs 1\\.000e-11, rel 1\\.000e-06\\) below its measured spread"
                diff ${GD}/run_ok ${GD}/gold --tolerances ${GD}/bad/below_spread.toml)
sphfem_cli_test(diff_unknown_key 2 "unknown_key.toml: quantity entry 2: unknown key 'relative'"
                diff ${GD}/run_ok ${GD}/gold --tolerances ${GD}/bad/unknown_key.toml)

# sphfem converge reuses a finished level only when the case text, the spacing and the build match
# (issue 12 item 5): a first study (forced), the same study again (reused), then one key changed
# (rerun, naming the case text). The build-id case is compare::reuse_decision's unit test
# (tests/unit/test_convergence_reuse.cpp): a CLI test cannot change the build between two calls.
set(CONV_STUDY ${CMAKE_CURRENT_BINARY_DIR}/cli_converge_study)
set(CONV_ARGS converge ${OC} --levels 1 --solver sph --threads 1 --out ${CONV_STUDY}
              --set discretisation.spacing=0.16 --set time.end=0.02)
sphfem_cli_test(converge_first_run 0 "level 0 \\(h = 0\\.16 m\\) sph: running" ${CONV_ARGS} --force)
sphfem_cli_test(converge_reuses_matching_level 0 "level 0 \\(h = 0\\.16 m\\) sph: reusing .*commit" ${CONV_ARGS})
sphfem_cli_test(converge_reruns_changed_case 0 "not reusing .*case text.*rerunning" ${CONV_ARGS} --set time.courant=0.2)
set_tests_properties(cli.converge_first_run PROPERTIES FIXTURES_SETUP converge_study)
set_tests_properties(cli.converge_reuses_matching_level PROPERTIES FIXTURES_REQUIRED converge_study)
set_tests_properties(cli.converge_reruns_changed_case PROPERTIES FIXTURES_REQUIRED converge_study
                     DEPENDS cli.converge_reuses_matching_level)

# Exit-3 paths (issue 15 item 6), each provoked by a small valid case whose explicit step is unstable
# (tests/cli/unstable_cases/, the reason in each file), with its only output at the end so that the
# energy check cannot stop the run first: the message names step, time, particle / element and
# quantity.
set(UNSTABLE ${CMAKE_CURRENT_SOURCE_DIR}/cli/unstable_cases)
sphfem_cli_test(j2_inversion_exit_code 3
                "unstable at step [0-9]+ \\(t = [0-9.e+-]+ s\\): particle [0-9]+ has det F <= 0 \\(det F = -?[0-9.e+-]+\\) at X = "
                run ${UNSTABLE}/j2_inversion.toml --out j2_inversion)
if(SPHFEM_WITH_FLUIDS)
  sphfem_cli_test(fluid_runaway_exit_code 3
                  "unstable at step [0-9]+ \\(t = [0-9.e+-]+ s\\): fluid particle [0-9]+ (moved [0-9.e+-]+ m in one step, more than the kernel support|has a non-finite)"
                  run ${UNSTABLE}/fluid_runaway.toml --out fluid_runaway)
endif()
if(SPHFEM_HAVE_DEALII)
  sphfem_cli_test(fem_inverted_element_exit_code 3
                  "unstable at step [0-9]+ \\(t = [0-9.e+-]+ s\\): element [0-9]+ has det F <= 0 \\(min det F_q = -?[0-9.e+-]+\\) at reference centroid"
                  run ${UNSTABLE}/fem_inverted_element.toml --solver fem --out fem_inverted)
endif()

# Numeric options say what they expect (issue 15 item 6): CLI11's PositiveNumber answered
# "Value 0 not in range 0.000000 to 1797693134862315708...".
sphfem_cli_test(threads_zero 2 "--threads: expected a positive integer \\(1, 2, \\.\\.\\.\\), found 0" run ${OC} --threads 0)
sphfem_cli_test(threads_fraction 2 "--threads: expected a positive integer \\(1, 2, \\.\\.\\.\\), found 1\\.5|--threads.*1\\.5" run ${OC} --threads 1.5)
sphfem_cli_test(max_steps_negative 2 "--max-steps: expected a non-negative integer \\(0, 1, \\.\\.\\.\\), found -1" run ${OC} --max-steps -1)
sphfem_cli_test(converge_threads_zero 2 "--threads: expected a positive integer" converge ${OC} --threads 0)
sphfem_cli_test(converge_times_nan 2 "--times: expected a finite time >= 0 \\[s\\], found nan" converge ${OC} --times nan)
sphfem_cli_test(bench_threads_zero 2 "--threads: expected a positive integer \\(1, 2, \\.\\.\\.\\), found 0" bench --threads 1,0)
sphfem_cli_test(bench_spacing_negative 2 "--spacings: expected a finite length > 0 \\[m\\], found -0\\.1" bench --spacings 0.1,-0.1)
sphfem_cli_test(bench_repeat_zero 2 "--repeat: expected a positive integer" bench --repeat 0)
sphfem_cli_test(compare_times_negative 2 "--times: expected a finite time >= 0 \\[s\\], found -1" compare . --times -1)
sphfem_cli_test(diff_show_negative 2 "--show: expected a non-negative integer" diff . . --show -2)

# Memory preflight (issue 15 item 3, cases/memory_estimate.h): a spacing that would not fit the
# machine is refused before anything is allocated, naming the key, the estimate and what is
# available (it ended in std::bad_alloc, exit 1); describe prints the estimate.
sphfem_cli_test(memory_preflight_refuses 2
                "key 'discretisation\\.spacing' = 1e-05 m: the SPH run needs an estimated [0-9.]+ [kMGTPE]?B: [0-9]+ nodes x \\(1302 B \\+ 32\\.5 neighbours x 8\\.1 B\\) \\+ 21 MB fixed, more than the [0-9.]+ [kMGTPE]?B available \\((MemAvailable|cgroup)"
                run ${OC} --set discretisation.spacing=1e-5)
sphfem_cli_test(memory_preflight_refuses_fem 2 "the FE run needs an estimated .* available"
                run ${OC} --solver fem --set discretisation.spacing=1e-5)
sphfem_cli_test(converge_memory_preflight 2 "key 'discretisation\\.spacing' = 1\\.25e-05 m: the SPH run needs an estimated"
                converge ${OC} --levels 4 --set discretisation.spacing=1e-4 --out converge_preflight)
sphfem_cli_test(describe_memory_estimate 0 "# memory \\(sph\\): estimated [0-9.]+ [kMG]B: 2394 nodes x \\(1302 B \\+ 32\\.5 neighbours x 8\\.1 B\\) \\+ 21 MB fixed; available"
                describe ${OC})
if(SPHFEM_WITH_FLUIDS)
  sphfem_cli_test(memory_preflight_refuses_fluid 2 "the fluid run needs an estimated .* particles x"
                  run ${FLUIDS}/dam_break_cylinder/case.toml --set discretisation.spacing=1e-5)
endif()

# Momentum in the run summary (issue 15 item 6): a body with supports prints the support reaction
# impulse (momentum is not conserved), a free body its momentum drift.
sphfem_cli_test(summary_support_reaction_impulse 0
                "sph: completed.*support reaction impulse \\|p\\(t\\) - p\\(0\\) - M g t\\| = [0-9.e+-]+ N s \\(fixed nodes base; momentum is not conserved\\)"
                run ${OC} --max-steps 20 --out summary_supported)
sphfem_cli_test(summary_free_body_drift 0 "sph: completed.*momentum drift [0-9.e+-]+, angular momentum drift"
                run ${OC} --max-steps 20 "--set" "boundary.fixed=[]" --out summary_free)
# The same for a fluid: a tank's walls hold it (io::momentum_report, shared with the solids); the
# periodic Taylor-Green box has none and prints the drift.
if(SPHFEM_WITH_FLUIDS)
  sphfem_cli_test(summary_fluid_wall_reaction_impulse 0
                  "sph: completed.*support reaction impulse \\|p\\(t\\) - p\\(0\\) - M g t\\| = [0-9.e+-]+ N s \\(the walls; momentum is not conserved\\), 0 particles outside"
                  run ${FLUIDS}/dam_break_2d/case.toml --max-steps 20 --out summary_fluid_walls)
  sphfem_cli_test(summary_fluid_periodic_drift 0 "sph: completed.*energy error [0-9.e+-]+, momentum drift [0-9.e+-]+, 0 particles outside"
                  run ${FLUIDS}/taylor_green/case.toml --max-steps 20 --out summary_fluid_periodic)
endif()
# Checkpoint and restart (issue 15 item 4; tests/regression/test_checkpoint_restart.cpp runs them):
# the case key is described, a restart without a checkpoint or a run without a case is bad input.
sphfem_cli_test(describe_checkpoint_key 0 "output\\.checkpoint_interval +0 +s +simulated time between checkpoints"
                describe ${OC})
sphfem_cli_test(restart_without_checkpoint 2 "checkpoint \\./sph/checkpoint/state\\.bin: cannot be read" run --restart .)
sphfem_cli_test(run_without_case 2 "a case file is required \\(or --restart DIR\\)" run --max-steps 1)
