flextune_add_test(test_csv unit test_csv.cpp)
