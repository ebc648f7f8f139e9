# Saving and its failures through the CLI. Cases needing a setup (a symlink, a FIFO, a
# device, a held lock, a file size limit standing in for a full disk) run in
# trust_io_cli.cpp, one scenario per test; the rest are plain command lines.
add_executable(trust_io_cli trust_io_cli.cpp)
target_compile_options(trust_io_cli PRIVATE -Wall -Wextra)
target_include_directories(trust_io_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests)
foreach(scenario symlink_out fifo_out device_out output_is_input empty_output_name
        concurrent_dataset dataset_write_fails tune_cache_write_fails result_before_plot)
  add_test(NAME cli_io_${scenario}
    COMMAND trust_io_cli ${FLEXTUNE_CLI} ${scenario} ${PROJECT_SOURCE_DIR}/tests)
  set_tests_properties(cli_io_${scenario} PROPERTIES LABELS integration TIMEOUT 120)
endforeach()

# An output into a missing folder, or under a regular file (which fails for root too),
# is refused before any work, with exit 1 and a message naming the option, the file and
# what is wrong with its folder. (Each used to do its work first; some then failed with
# "cannot create a temporary file beside ...", dataset even after the lock and sidecar.)
set(M ${PROJECT_SOURCE_DIR}/tests/surrogate/data/model.json)
set(S ${PROJECT_SOURCE_DIR}/tests/surrogate/data/small.csv)
set(examples ${PROJECT_SOURCE_DIR}/examples/adaptive)
set(missing /nonexistent-folder)
set(under_file ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
flextune_add_cli_failure_test_code(cli_io_train_out_missing_folder unit 1
  "--out: cannot write ${missing}/m.json: folder ${missing} does not exist"
  train --data ${S} --out ${missing}/m.json)
flextune_add_cli_failure_test_code(cli_io_train_plot_missing_folder unit 1
  "--plot: cannot write ${missing}/fit.svg: folder ${missing} does not exist"
  train --data ${S} --out io_never.json --plot ${missing}/fit.svg)
flextune_add_cli_failure_test_code(cli_io_dataset_out_missing_folder unit 1
  "--out: cannot write ${missing}/d.csv: folder ${missing} does not exist"
  dataset --n 4 --threads 1 --out ${missing}/d.csv)
flextune_add_cli_failure_test_code(cli_io_dataset_out_under_file unit 1
  "--out: cannot write .*/CMakeLists.txt/d.csv: .*/CMakeLists.txt is not a folder"
  dataset --n 4 --threads 1 --out ${under_file}/d.csv)
flextune_add_cli_failure_test_code(cli_io_predict_out_missing_folder unit 1
  "--out: cannot write ${missing}/p.csv: folder ${missing} does not exist"
  predict --model ${M} --input ${PROJECT_SOURCE_DIR}/tests/surrogate/data/cases.csv
  --out ${missing}/p.csv)
flextune_add_cli_failure_test_code(cli_io_simulate_plot_under_file unit 1
  "--plot: cannot write .*/CMakeLists.txt/r.svg: .*/CMakeLists.txt is not a folder"
  simulate --plot ${under_file}/r.svg)
flextune_add_cli_failure_test_code(cli_io_tune_plot_missing_folder unit 1
  "--plot: cannot write ${missing}/t.svg: folder ${missing} does not exist"
  tune --model ${M} --plot ${missing}/t.svg)
flextune_add_cli_failure_test_code(cli_io_sweep_plot_missing_folder unit 1
  "--plot: cannot write ${missing}/s.svg: folder ${missing} does not exist"
  sweep --model ${M} --points 2 --plot ${missing}/s.svg)
flextune_add_cli_failure_test_code(cli_io_compare_plot_missing_folder unit 1
  "--plot: cannot write ${missing}/c.svg: folder ${missing} does not exist"
  compare --model ${M} --plot ${missing}/c.svg)
flextune_add_cli_failure_test_code(cli_io_adaptive_csv_missing_folder unit 1
  "--csv: cannot write ${missing}/a.csv: folder ${missing} does not exist"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --t-final 1 --csv ${missing}/a.csv)
flextune_add_cli_failure_test_code(cli_io_adaptive_plot_under_file unit 1
  "--plot: cannot write .*/CMakeLists.txt/a.svg: .*/CMakeLists.txt is not a folder"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --t-final 1 --plot ${under_file}/a.svg)
# A folder where a file is wanted.
flextune_add_cli_failure_test_code(cli_io_simulate_csv_is_folder unit 1
  "--csv: cannot write .*: it is a folder" simulate --csv ${CMAKE_CURRENT_BINARY_DIR})
