flextune_add_test(test_laws unit test_laws.cpp)
