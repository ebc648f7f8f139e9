# Surrogate benchmarks: one prediction (single and batched), and the end-to-end
# costs: generating 220 oracle patterns and training on them.
#   ./build/benchmarks/bench_surrogate --benchmark_filter=Predict
add_executable(bench_surrogate ${CMAKE_CURRENT_LIST_DIR}/bench_surrogate.cpp)
target_link_libraries(bench_surrogate PRIVATE flextune::flextune benchmark::benchmark)
target_compile_options(bench_surrogate PRIVATE -Wall -Wextra)

# The criterion surrogate's accuracy on fresh uniform-random sets, mean and spread over
# several, or by cross-validation on the training designs (docs/surrogate.md):
#   ./build/benchmarks/surrogate_accuracy --design adaptive --train-seeds 21-28 --sets 5001-5004
add_executable(surrogate_accuracy ${CMAKE_CURRENT_LIST_DIR}/surrogate_accuracy.cpp)
target_link_libraries(surrogate_accuracy PRIVATE flextune::flextune)
target_compile_options(surrogate_accuracy PRIVATE -Wall -Wextra)
