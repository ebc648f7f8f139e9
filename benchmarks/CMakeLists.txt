# Google Benchmark executables; run them from the build folder, e.g.
#   ./build/benchmarks/bench_simulation --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
add_executable(bench_simulation bench_simulation.cpp)
target_link_libraries(bench_simulation PRIVATE flextune::flextune benchmark::benchmark)
# The accuracy counter uses the tests' reference run.
target_include_directories(bench_simulation PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(bench_simulation PRIVATE -Wall -Wextra)

file(GLOB bench_snippets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(snippet IN LISTS bench_snippets)
  include(${snippet})
endforeach()

add_executable(tune_timing tune_timing.cpp)
target_link_libraries(tune_timing PRIVATE flextune::flextune)
target_compile_options(tune_timing PRIVATE -Wall -Wextra)

add_executable(tune_regret tune_regret.cpp)
target_link_libraries(tune_regret PRIVATE flextune::flextune)
# The reference optimum is the one test_tune_regret measures against.
target_include_directories(tune_regret PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(tune_regret PRIVATE -Wall -Wextra)

add_executable(tune_requirements tune_requirements.cpp)
target_link_libraries(tune_requirements PRIVATE flextune::flextune)
target_compile_options(tune_requirements PRIVATE -Wall -Wextra)
# The surrogate of the DESIGN §9 metrics: the choice of each metric's transform by
# cross-validation on the training set, and the default model's accuracy on fresh patterns
# (docs/measurements.md):
#   ./build/benchmarks/metric_surrogate --choose;  ./build/benchmarks/metric_surrogate
add_executable(metric_surrogate metric_surrogate.cpp)
target_link_libraries(metric_surrogate PRIVATE flextune::flextune)
target_compile_options(metric_surrogate PRIVATE -Wall -Wextra)

# The oracle's accuracy on random tasks against the ARKODE reference with the kink located
# (chooses dop853's default tolerances; fast_oracle.hpp and docs/performance.md):
#   ./build/benchmarks/oracle_accuracy [seed] [tasks] [modes] [method] [rtol] [atol]
add_executable(oracle_accuracy oracle_accuracy.cpp)
target_link_libraries(oracle_accuracy PRIVATE flextune::flextune)
target_include_directories(oracle_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(oracle_accuracy PRIVATE -Wall -Wextra)
# The MPI farm's efficiency, overhead and simulated cluster (docs/scale-out.md):
#   bash benchmarks/scale_out.sh build
if(FLEXTUNE_WITH_MPI)
  add_executable(scale_out scale_out.cpp)
  target_link_libraries(scale_out PRIVATE flextune_mpi)
  target_compile_options(scale_out PRIVATE -Wall -Wextra)
endif()

add_executable(robust_tune robust_tune.cpp)
target_link_libraries(robust_tune PRIVATE flextune::flextune)
# The dense reference is the one the regret tests and benchmarks share.
target_include_directories(robust_tune PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(robust_tune PRIVATE -Wall -Wextra)

# The gain schedule's goals (issue 10; docs/measurements.md): wall time of the 5 x 6 schedule
# against the oracle strategy and the sweep per point, the interpolated Kvc's regret:
#   ./build/benchmarks/schedule [--seed 23] [--tasks 50] [--repeat 3]
add_executable(schedule schedule.cpp)
target_link_libraries(schedule PRIVATE flextune::flextune)
target_include_directories(schedule PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(schedule PRIVATE -Wall -Wextra)

# The default surrogate's 400-pattern data set: the batch oracle against single dop853
# runs and the ARKODE oracle of before (docs/performance.md):
#   ./build/benchmarks/dataset_timing [threads] [repetitions]
add_executable(dataset_timing dataset_timing.cpp)
target_link_libraries(dataset_timing PRIVATE flextune::flextune)
target_compile_options(dataset_timing PRIVATE -Wall -Wextra)

add_executable(learn_loop learn_loop.cpp)
target_link_libraries(learn_loop PRIVATE flextune::flextune)
target_include_directories(learn_loop PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(learn_loop PRIVATE -Wall -Wextra)

add_executable(learn_analytic learn_analytic.cpp)
target_link_libraries(learn_analytic PRIVATE flextune::flextune)
target_compile_options(learn_analytic PRIVATE -Wall -Wextra)

# learn_loop --references: a second run reads each task's dense reference from the file and
# prints the same figures (tests/learn_loop_references.cmake).
if(FLEXTUNE_BUILD_TESTS)
  add_test(NAME bench_learn_loop_references
    COMMAND ${CMAKE_COMMAND} -DLOOP=$<TARGET_FILE:learn_loop> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
            -P ${PROJECT_SOURCE_DIR}/tests/learn_loop_references.cmake)
  set_tests_properties(bench_learn_loop_references PROPERTIES LABELS integration TIMEOUT 300)
endif()
