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
