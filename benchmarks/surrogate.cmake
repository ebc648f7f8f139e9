# Surrogate benchmarks: one prediction (single and batched), and the end-to-end
# costs: generating 220 oracle patterns and training on them.
#   ./build/benchmarks/bench_surrogate --benchmark_filter=Predict
add_executable(bench_surrogate ${CMAKE_CURRENT_LIST_DIR}/bench_surrogate.cpp)
target_link_libraries(bench_surrogate PRIVATE flextune::flextune benchmark::benchmark)
target_compile_options(bench_surrogate PRIVATE -Wall -Wextra)
