flextune_add_test(test_design unit test_design.cpp)
flextune_add_test(test_dataset_io unit test_dataset_io.cpp)
flextune_add_test(test_dataset_metrics unit test_dataset_metrics.cpp)
# Runs the oracle on a few dozen patterns (about 0.1 s in Release).
flextune_add_test(test_dataset_resume integration test_dataset_resume.cpp)
flextune_add_test(test_dataset_reason integration test_dataset_reason.cpp)
# A failed evaluation (its wall-clock limit), retried, resumed and retried on request; never
# trained on (about 60 oracle runs and 0.1 s of injected hangs).
flextune_add_test(test_eval_failures integration test_eval_failures.cpp)
# A failed save or a failing pattern: a clean error, the last checkpoint kept (0.5 s).
flextune_add_test(test_generate_failures integration test_generate_failures.cpp)
# Metric columns and the actuator limit, generated, resumed and refused (about 50 runs with
# every metric observed).
flextune_add_test(test_generate_metrics integration test_generate_metrics.cpp)
# Job-array parts: ranges, parsing, the farms' guided chunk sizes.
flextune_add_test(test_shard unit test_shard.cpp)
# Parts generated (one interrupted and resumed) and merged into the unsharded file, byte for
# byte; refused merges (about 80 oracle runs).
flextune_add_test(test_shard_merge integration test_shard_merge.cpp)
