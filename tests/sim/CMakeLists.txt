flextune_add_test(test_energy integration test_energy.cpp)
flextune_add_test(test_criterion_accuracy integration test_criterion_accuracy.cpp)
flextune_add_test(test_behaviour integration test_behaviour.cpp)
flextune_add_test(test_simulator_robustness unit test_simulator_robustness.cpp)

# DESIGN §9 through the CLI: a stable run whose joint never enters the 2 % band is said to
# be not settled (overshoot 202 %, final error 45 deg at Kvc = 3e6), and every §8 metric
# name is printed (rise time and peak tip deflection included; +inf as null).
flextune_add_cli_test(cli_simulate_not_settled integration
  "Kvc = 3e\\+06 .*stable, NOT SETTLED" simulate --kvc 3e6)
flextune_add_cli_test(cli_simulate_json_all_metrics integration
  "\"peak_tip_deflection_m\":0\\.023[0-9]+.*\"rise_time_s\":1\\.52[0-9]+,\"settled\":true,\"settling_time_s\":2\\.618"
  simulate --json)
flextune_add_cli_test(cli_simulate_json_not_settled integration
  "\"settled\":false,\"settling_time_s\":null" simulate --kvc 3e6 --json)
# A horizon shorter than the 1 ms metrics grid printed a negative criterion (the first step
# of the integrator is longer than the horizon and the value is interpolated back).
flextune_add_cli_failure_test(cli_simulate_horizon_too_short unit
  "t_final_s = 1e-09: must be >= metrics_interval_s = 0\\.001" simulate --t-final 1e-9)
# A zero step has no settling band (2 % of 0): refused, naming theta_ref.
flextune_add_cli_failure_test(cli_simulate_zero_step unit
  "theta_ref_rad = 0: must be non-zero" simulate --theta-ref-deg 0)
flextune_add_test(test_time_domain_metrics integration test_time_domain_metrics.cpp)
flextune_add_test(test_fast_oracle integration test_fast_oracle.cpp)
flextune_add_test(test_fast_metrics integration test_fast_metrics.cpp)
flextune_add_test(test_batch_oracle integration test_batch_oracle.cpp)
# The per-run wall-clock limit on dop853, SUNDIALS and the batch's lanes: a failure with
# its reason, not unstable (a limit of 1 ns, which has passed at the first check).
flextune_add_test(test_wall_time_limit integration test_wall_time_limit.cpp)
# The sweep's oracle names its integrator; an unknown one is refused before any run.
flextune_add_cli_failure_test(cli_sweep_bad_integrator unit
  "--integrator: bogus not in \\{dop853,arkode-erk,cvode-adams,cvode-bdf\\}"
  sweep --integrator bogus)
