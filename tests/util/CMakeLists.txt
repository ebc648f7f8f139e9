flextune_add_test(test_ode unit test_ode.cpp)
flextune_add_test(test_number_text unit test_number_text.cpp)
# Calls SUNDIALS's serial kernels directly, as the reference.
flextune_add_test(test_fast_nvector unit test_fast_nvector.cpp)
target_link_libraries(test_fast_nvector PRIVATE SUNDIALS::nvecserial)
flextune_add_test(test_lanes unit test_lanes.cpp)
target_compile_options(test_lanes PRIVATE -Wno-psabi)  # packs by value, all inlined (lanes.hpp)
