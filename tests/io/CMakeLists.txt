flextune_add_test(test_csv_input unit test_csv_input.cpp)
flextune_add_test(test_csv unit test_csv.cpp)
# Saving: what write_file_atomically does to each kind of path, and the checks before work.
flextune_add_test(test_atomic_file unit test_atomic_file.cpp)
flextune_add_test(test_output_checks unit test_output_checks.cpp)
