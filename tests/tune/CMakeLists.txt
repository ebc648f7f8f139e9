flextune_add_test(test_optimizers unit test_optimizers.cpp)
flextune_add_test(test_requirements unit test_requirements.cpp)
flextune_add_test(test_custom_surrogate unit test_custom_surrogate.cpp)
flextune_add_test(test_custom_contract unit test_custom_contract.cpp)
# The study file: keys to request fields, defaults, and every refusal with its message.
flextune_add_test(test_study unit test_study.cpp)
set_property(TEST test_study APPEND PROPERTY LABELS study)
flextune_add_test(test_tune_regret integration test_tune_regret.cpp)
# Tests that use the default surrogate share one cache in the build folder (built once,
# by whichever runs first; the lock keeps two from building it at the same time).
set(surrogate_cache "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache")
set_tests_properties(test_tune_regret PROPERTIES ENVIRONMENT ${surrogate_cache}
  RESOURCE_LOCK default_surrogate)

# The README's main job, and the comparison with the adaptive PID.
flextune_add_cli_test(cli_tune_main_job integration "\"feasible\":true.*\"stable\":true"
  tune --theta-ref-deg 24 --payload-kg 0.5 --kp 600 --kd 400 --json
  --plot ${CMAKE_CURRENT_BINARY_DIR}/tuned.png)
# The simulator column at DESIGN §4's check values (Kvc 0 → 6.24308e-3, 8e5 → 7.23167e-4),
# and the default network's beside them, within about 35 % (measured with 4 restarts: 30 %
# below at Kvc = 0, a corner of the domain at 24 deg and 0.5 kg, and 12 % below at 8e5; with
# 2 restarts it was 10 % below at both).
flextune_add_cli_test(cli_sweep integration
  "\"criterion_oracle\":\\[0\\.0062430[0-9]*,0\\.00072316[0-9]*\\],\"criterion_surrogate\":\\[0\\.00[4-7][0-9]*,0\\.000[67][0-9]*\\],\"kvc_grid\":\\[0\\.0,800000\\.0\\]"
  sweep --points 2 --kvc-max 8e5 --json --plot ${CMAKE_CURRENT_BINARY_DIR}/fig16.svg)
flextune_add_cli_test(cli_compare integration "adaptive PID.*"
  compare --plot ${CMAKE_CURRENT_BINARY_DIR}/compare.svg)
set_tests_properties(cli_tune_main_job cli_sweep cli_compare PROPERTIES
  ENVIRONMENT ${surrogate_cache} RESOURCE_LOCK default_surrogate)

# Bad input to tune: each fails with a message naming what is wrong (a small test model,
# so none of them builds the default surrogate).
set(M ${CMAKE_SOURCE_DIR}/tests/surrogate/data/model.json)
flextune_add_cli_failure_test(cli_tune_bounds_reversed unit
  "--kvc-min 500000 must be below --kvc-max 100000" tune --model ${M} --kvc-min 5e5 --kvc-max 1e5)
flextune_add_cli_failure_test(cli_tune_bounds_infinite unit
  "--kvc-max: 'inf' must be a finite number" tune --model ${M} --kvc-max inf)
flextune_add_cli_failure_test(cli_tune_bounds_nan unit
  "--kvc-min: 'nan' must be a finite number" tune --model ${M} --kvc-min nan)
flextune_add_cli_failure_test(cli_tune_bounds_outside_model unit
  "bounds for kvc \\[0, 2e\\+06\\] reach outside the surrogate's domain \\[0, 1e\\+06\\]"
  tune --model ${M} --kvc-max 2e6)
flextune_add_cli_failure_test(cli_tune_task_outside_model unit
  "theta_ref_deg = 40 is outside the model's domain \\[5, 25\\]"
  tune --model ${M} --theta-ref-deg 40)
flextune_add_cli_failure_test(cli_tune_unknown_strategy unit
  "--strategy: magic not in" tune --model ${M} --strategy magic)
flextune_add_cli_failure_test(cli_tune_unknown_optimizer unit
  "--optimizer: newton not in" tune --model ${M} --optimizer newton)
flextune_add_cli_failure_test(cli_tune_missing_model unit
  "model file .*no_such_model.json does not exist" tune --model no_such_model.json)
# Kp 20000 diverges for every Kvc in the default bounds (a 101-point sweep confirms it).
flextune_add_cli_failure_test_code(cli_tune_no_stable_gain unit 3
  "no settled gain found in bounds" tune --strategy oracle --kp 20000)

# Wrong tuning answers (each printed a gain, or "no stable gain", with the wrong meaning).
flextune_add_cli_failure_test(cli_tune_zero_step unit
  "--theta-ref-deg 0: \\|value\\| must be in \\[0.001, 360\\]" tune --strategy oracle --theta-ref-deg 0)
flextune_add_cli_failure_test(cli_tune_kvc_max_beyond_cap unit
  "--kvc-max 1e\\+308: \\|value\\| must be <= 1000000000" tune --strategy oracle --kvc-max 1e308)
flextune_add_cli_failure_test(cli_tune_kd_beyond_cap unit
  "kd = 1e\\+07.*<= 100000" tune --strategy oracle --kd 1e7)
flextune_add_cli_failure_test(cli_tune_oracle_budget_absurd unit
  "--oracle-budget: '1000000000' must be an integer in 1..1000" tune --strategy oracle --oracle-budget 1000000000)
flextune_add_cli_failure_test(cli_tune_refine_budget_zero unit
  "--refine-budget: '0' must be an integer in 1..1000" tune --model ${M} --refine-budget 0)
flextune_add_cli_failure_test(cli_tune_refine_budget_oracle unit
  "--refine-budget applies to --strategy surrogate-then-oracle only"
  tune --strategy oracle --refine-budget 3)
# the budget of 7, and the report's all-metrics run at the answer
flextune_add_cli_test(cli_tune_oracle_budget_used unit "\"oracle_evaluations\":8[,}]"
  tune --strategy oracle --oracle-budget 7 --json)
# Kd = 1e5 makes every Kvc's joint creep: stable runs that never settle. The sweep took the
# smallest criterion among them; a tuner accepts only settled runs (DESIGN §9).
flextune_add_cli_failure_test_code(cli_tune_no_settled_gain integration 3
  "no settled gain found in bounds" tune --strategy sweep --kd 1e5 --points 12)
# A wide linear range defeated DIRECT (Kvc 6.7e7, 5000x the optimum, C 1.2 where the
# optimum is ~2e-4): the tuned Kvc must be within the optimum's decade.
flextune_add_cli_test(cli_tune_wide_kvc_range integration "\"kvc\":[1-9][0-9][0-9][0-9][0-9][0-9]?\\.[0-9]+,"
  tune --strategy oracle --kvc-max 1e8 --json)
# An optimum at a bound is named with the bound (the true optimum may lie beyond it).
flextune_add_cli_test(cli_tune_at_bound_note integration
  "note: kvc = [0-9.e+]+ is within 1 % of its upper bound 100000"
  tune --strategy oracle --kvc-max 1e5)
# Kp 5000 was "no stable gain" above: the linear search never tried a small Kvc, yet Kvc 0
# settles (C 0.0715) and the optimum is near Kvc 170 (C 0.0711, 0.6 % lower); the log
# coordinate finds that corner, and the note says the optimum may lie beyond the bound.
flextune_add_cli_test(cli_tune_small_optimum integration
  "objective on the oracle 0\\.071[0-9]*, stable and settled.*within 1 % of its lower bound 0"
  tune --strategy oracle --kp 5000)
flextune_add_test(test_tune_trust integration test_tune_trust.cpp)
target_compile_definitions(test_tune_trust PRIVATE
  FLEXTUNE_TEST_MODEL="${CMAKE_SOURCE_DIR}/tests/surrogate/data/model.json")

# The optimisers keep to the bounds exactly (the network's domain check has no tolerance).
flextune_add_test(test_minimize_bounds unit test_minimize_bounds.cpp)

# The default surrogate's cache: a stable key, invalidation, and no use of a cached model
# or data set of another recipe (small builds of 24 patterns in a temporary folder).
flextune_add_test(test_default_surrogate_cache unit test_default_surrogate_cache.cpp)
target_compile_definitions(test_default_surrogate_cache PRIVATE
  FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# cli_compare prints three rows, each with its own content and none UNSTABLE: PD at the
# DESIGN §4 value C(Kvc = 0) = 6.24308e-3, the tuned MPID well below it (< 1e-3), the
# adaptive PID at its measured criterion; peak |u| = Kp θref = 251.3 V for the fixed laws.
set_tests_properties(cli_compare PROPERTIES PASS_REGULAR_EXPRESSION
  "\nPD +0\\.0062431 +[0-9.]+ s +[0-9.]+ % +251\\.3 V +[-0-9.e+]+ deg\nMPID \\(tuned Kvc [0-9]+\\) +0\\.000[0-9]+ +[0-9.]+ s +[0-9.]+ % +251\\.3 V +[-0-9.e+]+ deg\nadaptive PID +0\\.0003357 +[0-9.]+ s +[0-9.]+ % +109\\.7 V +[-0-9.e+]+ deg\n")
# The plots the tune tests write, opened.
flextune_add_plot_check(cli_tune_main_job ${CMAKE_CURRENT_BINARY_DIR}/tuned.png 1000 1100 "" 0)
flextune_add_plot_check(cli_sweep ${CMAKE_CURRENT_BINARY_DIR}/fig16.svg 900 600
  "simulator|network|criterion against Kvc (oracle ...|Kvc (V s/m^2)" 12)
flextune_add_plot_check(cli_compare ${CMAKE_CURRENT_BINARY_DIR}/compare.svg 1000 1100
  "PD|MPID (tuned Kvc ...|adaptive PID|PD vs tuned MPID vs adaptive PID: theta_ref 24 deg, Mt 0.5 kg|joint angle (deg)|tip deflection (mm)|command u (V)|t (s)"
  10001)

# The default surrogate's cache key covers what changes the data (a private cache folder).
flextune_add_test(test_surrogate_cache_key integration test_surrogate_cache_key.cpp)

# examples/custom_objective, built here against the library as well as in CI against the
# installed package: a user's own Objective (a two-mass drive) tuned under its own
# requirement metrics; exits non-zero unless the answer meets them.
flextune_add_test(example_custom_objective integration
  ${PROJECT_SOURCE_DIR}/examples/custom_objective/custom_objective.cpp)
set_property(TEST example_custom_objective APPEND PROPERTY LABELS study)

# Robust tuning over an uncertainty set (issue 10): measures, sets, Brent, and the loop
# against brute force on the simulator.
flextune_add_test(test_robust integration test_robust.cpp)
target_compile_definitions(test_robust PRIVATE
  FLEXTUNE_TEST_MODEL="${CMAKE_SOURCE_DIR}/tests/surrogate/data/model.json")

# Gain schedules (issue 10): grids, the interpolation and the schedule file, without tuning;
# then a small grid tuned, whose points are tune()'s at their tasks.
flextune_add_test(test_schedule unit test_schedule.cpp)
flextune_add_test(test_schedule_build integration test_schedule_build.cpp)
target_compile_definitions(test_schedule_build PRIVATE
  FLEXTUNE_TEST_MODEL="${CMAKE_SOURCE_DIR}/tests/surrogate/data/model.json")
# The learning loop: analytic objectives, the cliff, a requirement, budget, seed, the arm.
flextune_add_test(test_learn unit test_learn.cpp)
target_include_directories(test_learn PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# The learn strategy from the command line: the default task, its loop's report (3 initial
# runs; measured: 12 loop runs, stopped converged at Kvc 215 325; 11 at Kvc 222 597 from the
# initial design <random> drew), and misuse refused.
flextune_add_cli_test(cli_tune_learn integration
  "\"learn\":\\{\"global_steps\":[0-9]+,\"initial_points\":3,.*\"stop\":\"converged\".*\"stages\":\\[\\{\"evaluations\":12,\"evaluator\":\"oracle\",\"optimizer\":null,\"stage\":\"learning-loop\",\"termination\":\"converged\"\\}\\].*\"strategy\":\"learn\""
  tune --strategy learn --json)
# Batches while no run has settled (Kvc beyond the stability cliff everywhere): the liars
# asked an unfitted model for a prediction and the command died with "predict before
# fit" (exit 1); now exit 3, no settled gain, with either model.
foreach(model committee kriging)
  flextune_add_cli_failure_test_code(cli_tune_learn_batch_unsettled_${model} integration 3
    "note: no settled gain found in bounds"
    tune --strategy learn --learn-model ${model} --learn-batch 2 --kvc-min 3e6 --kvc-max 1e7)
endforeach()
# The text report names the loop's model and why it stopped.
flextune_add_cli_test(cli_tune_learn_report integration
  "note: the learning loop \\(kriging\\) stopped: the model of the runs expects no step to improve the objective by the tolerance \\([0-9]+ oracle evaluations\\)"
  tune --strategy learn --learn-model kriging)
# Kriging as the loop's model, from the command line: named in the report, converged.
flextune_add_cli_test(cli_tune_learn_kriging integration
  "\"learn\":\\{.*\"model\":\"kriging\",\"restoring_steps\":0,\"stop\":\"converged\".*\"strategy\":\"learn\""
  tune --strategy learn --learn-model kriging --json)
flextune_add_cli_failure_test(cli_tune_learn_model_elsewhere unit
  "--learn-model applies to --strategy learn only \\(the strategy is 'oracle'\\)"
  tune --strategy oracle --learn-model kriging)
# The option named as given, and no hint of a 0 the option refuses (hostile review).
flextune_add_cli_failure_test(cli_tune_learn_budget_one unit
  "error: --oracle-budget 1: the learn strategy needs at least 2 runs \\(its models need two points; its initial design alone is \\(n\\+1\\)\\(n\\+2\\)/2 runs for n gains, 3 for one\\)\n"
  tune --strategy learn --oracle-budget 1)
flextune_add_cli_failure_test(cli_tune_learn_budget_cap unit
  "error: --oracle-budget 401: the learn strategy runs at most 400 \\(it refits its models after every run"
  tune --strategy learn --oracle-budget 401)
flextune_add_cli_failure_test(cli_tune_learn_model_unknown unit
  "--learn-model: gp not in \\{committee,kriging\\}" tune --strategy learn --learn-model gp)
flextune_add_cli_failure_test(cli_tune_learn_batch_elsewhere unit
  "--learn-batch applies to --strategy learn only" tune --strategy oracle --learn-batch 2)
flextune_add_cli_failure_test(cli_tune_learn_negative_seed unit
  "--learn-seed: '-1' must be an integer in 0..2147483647" tune --strategy learn --learn-seed -1)
flextune_add_cli_failure_test(cli_tune_learn_optimizer unit
  "--optimizer bobyqa: the learn strategy chooses its points itself"
  tune --strategy learn --optimizer bobyqa)
flextune_add_test(test_run_farm unit test_run_farm.cpp)
