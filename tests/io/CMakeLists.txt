flextune_add_test(test_csv_input unit test_csv_input.cpp)
flextune_add_test(test_csv unit test_csv.cpp)
