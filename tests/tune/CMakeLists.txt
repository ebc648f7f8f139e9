flextune_add_test(test_optimizers unit test_optimizers.cpp)
flextune_add_test(test_tune_regret integration test_tune_regret.cpp)
set_tests_properties(test_tune_regret PROPERTIES ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_CURRENT_BINARY_DIR}/cache")

flextune_add_cli_failure_test(cli_tune_reversed_bounds unit "invalid bounds for kvc"
  tune --strategy oracle --kvc-min 1e6 --kvc-max 0)
flextune_add_cli_failure_test(cli_tune_unknown_strategy unit "--strategy: magic not in"
  tune --strategy magic)
flextune_add_cli_failure_test(cli_tune_unknown_optimizer unit "--optimizer: newton not in"
  tune --optimizer newton)
flextune_add_cli_failure_test(cli_tune_missing_model unit "model file .*does not exist"
  tune --model /nonexistent/model.json)
flextune_add_cli_failure_test(cli_tune_lbfgs_on_oracle unit "needs a gradient"
  tune --strategy oracle --optimizer lbfgs)
flextune_add_cli_failure_test(cli_tune_no_stable_gain unit "no stable gain in bounds"
  tune --strategy oracle --kp -300 --kd 10)
