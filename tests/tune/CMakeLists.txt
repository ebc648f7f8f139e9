flextune_add_test(test_optimizers unit test_optimizers.cpp)
flextune_add_test(test_tune_regret integration test_tune_regret.cpp)
# Tests that use the default surrogate share one cache in the build folder (built once,
# by whichever runs first; the lock keeps two from building it at the same time).
set(surrogate_cache "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache")
set_tests_properties(test_tune_regret PROPERTIES ENVIRONMENT ${surrogate_cache}
  RESOURCE_LOCK default_surrogate)

# The README's main job, and the comparison with the adaptive PID.
flextune_add_cli_test(cli_tune_main_job integration "\"found\":true.*\"stable\":true"
  tune --theta-ref-deg 24 --payload-kg 0.5 --kp 600 --kd 400 --json
  --plot ${CMAKE_CURRENT_BINARY_DIR}/tuned.png)
flextune_add_cli_test(cli_sweep integration "\"speedup\":"
  sweep --points 12 --json --plot ${CMAKE_CURRENT_BINARY_DIR}/fig16.svg)
flextune_add_cli_test(cli_compare integration "adaptive PID.*"
  compare --plot ${CMAKE_CURRENT_BINARY_DIR}/compare.svg)
set_tests_properties(cli_tune_main_job cli_sweep cli_compare PROPERTIES
  ENVIRONMENT ${surrogate_cache} RESOURCE_LOCK default_surrogate)

# Bad input to tune: each fails with a message naming what is wrong (a small test model,
# so none of them builds the default surrogate).
set(M ${CMAKE_SOURCE_DIR}/tests/surrogate/data/model.json)
flextune_add_cli_failure_test(cli_tune_bounds_reversed unit
  "invalid bounds for kvc: \\[500000, 100000\\]" tune --model ${M} --kvc-min 5e5 --kvc-max 1e5)
flextune_add_cli_failure_test(cli_tune_bounds_infinite unit
  "invalid bounds for kvc: \\[0, inf\\]" tune --model ${M} --kvc-max inf)
flextune_add_cli_failure_test(cli_tune_bounds_nan unit
  "invalid bounds for kvc: \\[nan" tune --model ${M} --kvc-min nan)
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
flextune_add_cli_failure_test_code(cli_tune_no_stable_gain unit 3
  "no stable gain in bounds" tune --strategy oracle --kp 5000)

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
