# Adaptive PID (DESIGN §7): library tests and the `adaptive` / `check` commands.
set(examples ${PROJECT_SOURCE_DIR}/examples/adaptive)
set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)

foreach(test_name IN ITEMS adaptive_files adaptive_assumptions)
  flextune_add_test(${test_name} unit ${test_name}.cpp)
  target_compile_definitions(${test_name} PRIVATE FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
foreach(test_name IN ITEMS adaptive_case_a adaptive_case_b adaptive_lyapunov adaptive_arm)
  flextune_add_test(${test_name} integration ${test_name}.cpp)
  target_compile_definitions(${test_name} PRIVATE FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
# The shipped examples/adaptive/arm_*.json against independently derived expectations.
flextune_add_test(adaptive_arm_examples unit arm_examples.cpp)
target_compile_definitions(adaptive_arm_examples PRIVATE FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# --- flextune check: the verdicts on the four shipped plants.
flextune_add_cli_test(adaptive_cli_check_case_a integration
  "Assumption 3 holds.*case: A .*all assumptions hold"
  check --plant ${examples}/case_a_plant.json --reference ${examples}/case_a_reference.json)
flextune_add_cli_test(adaptive_cli_check_case_b integration
  "case: B .*all assumptions hold"
  check --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json)
flextune_add_cli_test(adaptive_cli_check_arm_theta integration
  "Assumption 3 holds.*case: A .*all assumptions hold"
  check --plant ${examples}/arm_theta_plant.json --reference ${examples}/arm_reference.json)
# The tip output is non-collocated: the checker must reject it (Assumption 3).
flextune_add_cli_test(adaptive_cli_check_arm_tip integration
  "Assumption 3 FAILS.*non-minimum phase.*NOT all assumptions hold"
  check --plant ${examples}/arm_tip_plant.json --reference ${examples}/arm_reference.json)
flextune_add_cli_test(adaptive_cli_check_arm_tip_json integration
  "\"assumption_3\":false"
  check --plant ${examples}/arm_tip_plant.json --reference ${examples}/arm_reference.json --json)

# --- flextune adaptive.
flextune_add_cli_test(adaptive_cli_case_a_json integration
  "\"case\":\"A\".*\"max_abs_error_last_10pct\":.*\"stable\":true"
  adaptive --plant ${examples}/case_a_plant.json --reference ${examples}/case_a_reference.json
  --t-final 25 --json)
flextune_add_cli_test(adaptive_cli_case_b_csv_plot integration
  "case B: stable"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --t-final 10 --csv adaptive_case_b.csv --plot adaptive_case_b.png)
flextune_add_cli_test(adaptive_cli_arm integration
  "\"case\":\"A\".*\"stable\":true"
  adaptive --plant ${examples}/arm_theta_plant.json --reference ${examples}/arm_reference.json
  --gains ${examples}/arm_gains.json --t-final 10 --json)

flextune_add_cli_test(adaptive_cli_forced_case integration
  "case B .forced.: stable"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --case B --t-final 5)

# --- Bad input: a clear message and a non-zero exit.
flextune_add_cli_failure_test(adaptive_cli_bad_nonsquare_A unit "A must be square, got 2x3"
  adaptive --plant ${data}/nonsquare_A_plant.json --reference ${examples}/case_b_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_mismatched_B unit "B is 3x2 but A is 4x4"
  check --plant ${data}/mismatched_B_plant.json --reference ${examples}/case_a_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_nonsquare_system unit "needs a square system"
  check --plant ${data}/nonsquare_system_plant.json --reference ${examples}/case_a_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_cb_indefinite unit
  "cb_indefinite_plant.json: plant: CB = .* is neither zero .* nor symmetric positive definite"
  adaptive --plant ${data}/cb_indefinite_plant.json --reference ${examples}/case_b_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_nan unit "nan_plant.json: malformed JSON"
  adaptive --plant ${data}/nan_plant.json --reference ${examples}/case_b_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_null unit "must be a finite number, got null"
  check --plant ${data}/null_entry_plant.json --reference ${examples}/case_b_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_missing_key unit "missing key 'C'"
  adaptive --plant ${data}/missing_C_plant.json --reference ${examples}/case_b_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_ragged unit "'A' row 1 has 1 entries"
  check --plant ${data}/ragged_plant.json --reference ${examples}/case_b_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_reference_outputs unit
  "C_M is 3x1 but the plant has 2 outputs"
  adaptive --plant ${examples}/case_b_plant.json --reference ${data}/three_output_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_missing_reference_key unit "missing key 'A_M'"
  check --plant ${examples}/case_b_plant.json --reference ${data}/missing_A_M_reference.json)
flextune_add_cli_failure_test(adaptive_cli_bad_gamma unit "gamma_I = -2 must be finite and positive"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --gains ${data}/negative_gamma_gains.json)
flextune_add_cli_failure_test(adaptive_cli_bad_Gamma unit "Gamma_P1 = .* symmetric positive definite"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --gains ${data}/indefinite_Gamma_gains.json)
flextune_add_cli_failure_test(adaptive_cli_bad_case unit "--case"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --case C)
flextune_add_cli_failure_test(adaptive_cli_missing_plant_option unit "--plant is required"
  check --reference ${examples}/case_b_reference.json)
flextune_add_test(adaptive_options unit adaptive_options.cpp)
target_compile_definitions(adaptive_options PRIVATE FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The plot adaptive_cli_case_b_csv_plot writes, opened.
flextune_add_plot_check(adaptive_cli_case_b_csv_plot adaptive_case_b.png 1000 1100 "" 0)
