# Inputs are refused (exit 2, naming option, value and rule) or do what they say: never
# silently ignored or reinterpreted; no unbounded work; errors that say what is wrong.
set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(sdata ${PROJECT_SOURCE_DIR}/tests/surrogate/data)
set(examples ${PROJECT_SOURCE_DIR}/examples/adaptive)

# flextune_add_cli_success_test(<name> <label> <regex> <args>...): exit 0 and stdout match.
function(flextune_add_cli_success_test name label regex)
  string(JOIN "|" joined_args ${ARGN})
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -DCLI=${FLEXTUNE_CLI} "-DARGS=${joined_args}" "-DREGEX=${regex}"
            -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR} -P ${PROJECT_SOURCE_DIR}/tests/expect_success.cmake)
  set_tests_properties(${name} PROPERTIES LABELS ${label} TIMEOUT 120)
endfunction()

# --- Numbers: every numeric option parses its whole text and states its rule.
flextune_add_cli_failure_test(ti_rtol_nan unit "--rtol: 'nan' must be a finite number > 0"
  simulate --rtol nan)
flextune_add_cli_failure_test(ti_rtol_negative unit "--rtol: '-1' must be a finite number > 0"
  simulate --rtol -1)
flextune_add_cli_failure_test(ti_rtol_zero unit "--rtol: '0' must be a finite number > 0"
  simulate --rtol 0)
flextune_add_cli_failure_test(ti_rtol_minus_inf unit "--rtol: '-inf' must be a finite number > 0"
  simulate --rtol -inf)
flextune_add_cli_failure_test(ti_u_max_nan unit "--u-max: 'nan' must be a finite number >= 0"
  simulate --u-max nan)
flextune_add_cli_failure_test(ti_relay_epsilon_negative unit
  "--relay-epsilon: '-1' must be a finite number >= 0" simulate --law mpid-relay --relay-epsilon -1)
flextune_add_cli_failure_test(ti_modes_negative unit "--modes: invalid arm parameter N \\(retained modes\\) = -1: must be between 1 and 5"
  simulate --modes -1)
flextune_add_cli_failure_test(ti_theta_nan unit "--theta-ref-deg: 'nan' must be a finite number"
  simulate --theta-ref-deg nan)
flextune_add_cli_failure_test(ti_kp_inf unit "--kp: 'inf' must be a finite number"
  tune --strategy oracle --kp inf)
flextune_add_cli_failure_test(ti_t_final_huge unit
  "--t-final: '1e9' must be a finite number > 0 and <= 700 s" simulate --t-final 1e9)
flextune_add_cli_failure_test(ti_dataset_t_final_huge unit
  "--t-final-s: '800' must be a finite number > 0 and <= 700 s"
  dataset --n 2 --t-final-s 800 --out never.csv)
flextune_add_cli_failure_test(ti_reference_tau_zero unit "--reference-tau: '0' must be a finite number > 0"
  compare --reference-tau 0)
flextune_add_cli_failure_test(ti_adaptive_t_final_nan unit "--t-final: 'nan' must be a finite number > 0"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --t-final nan)

# --- Unsigned and integer options: no sign wrap-around, no exponent, no overflow.
flextune_add_cli_failure_test(ti_seed_negative unit
  "--seed: '-1' must be an integer in 0..18446744073709551615" dataset --n 2 --seed -1 --out never.csv)
flextune_add_cli_failure_test(ti_seed_2_64 unit
  "--seed: '18446744073709551616' must be an integer in 0..18446744073709551615"
  dataset --n 2 --seed 18446744073709551616 --out never.csv)
flextune_add_cli_failure_test(ti_seed_exponent unit "--seed: '1e23' must be an integer"
  dataset --n 2 --seed 1e23 --out never.csv)
flextune_add_cli_failure_test(ti_train_seed_negative unit "--seed: '-1' must be an integer in 0..4294967295"
  train --data ${sdata}/small.csv --out never.json --seed -1)
flextune_add_cli_failure_test(ti_dataset_n_negative unit "--n: '-1' must be an integer in 0..10000000"
  dataset --n -1 --out never.csv)
flextune_add_cli_failure_test(ti_dataset_threads_negative unit "--threads: '-1' must be an integer in 0..256"
  dataset --n 2 --threads -1 --out never.csv)
flextune_add_cli_failure_test(ti_train_restarts_fraction unit "--restarts: '1.5' must be an integer"
  train --data ${sdata}/small.csv --out never.json --restarts 1.5)

# --- Plant: the payload is the task's; parameters within physical ranges, named.
flextune_add_cli_failure_test(ti_plant_payload unit
  "payload_plant.json: 'Mt' is not a plant parameter here: the payload is the task's \\(--payload-kg"
  simulate --plant ${data}/payload_plant.json --payload-kg 0.5)
flextune_add_cli_failure_test(ti_payload_huge unit
  "--payload-kg: invalid arm parameter Mt \\(payload mass, kg\\) = 1e\\+308: must be at most 10000"
  simulate --payload-kg 1e308)
# The same rule for dataset names the domain's bound, which is where its payload comes from.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/ti_negative_payload_domain.json
  "{\"payload_kg\": [-1, 0.5]}")
flextune_add_cli_failure_test(ti_dataset_payload_domain unit
  "--domain's payload_kg lower bound: invalid arm parameter Mt \\(payload mass, kg\\) = -1"
  dataset --n 4 --domain ${CMAKE_CURRENT_BINARY_DIR}/ti_negative_payload_domain.json
          --out ti_negative_payload.csv)
flextune_add_cli_failure_test(ti_rigidity_huge unit
  "EI \\(flexural rigidity, N m\\^2\\) = 1e\\+308: must be at most 1000000000"
  simulate --plant ${data}/huge_rigidity_plant.json)

# --- Options without effect in the chosen mode are refused.
flextune_add_cli_failure_test(ti_sweep_with_optimizer unit
  "--optimizer bobyqa: the sweep strategy evaluates a grid of --points"
  tune --strategy sweep --optimizer bobyqa)
flextune_add_cli_failure_test(ti_points_without_grid unit
  "--points applies to --strategy sweep and --optimizer grid only" tune --strategy oracle --points 5)
flextune_add_cli_failure_test(ti_model_with_oracle unit
  "--model: the oracle strategy uses the simulator only"
  tune --strategy oracle --model ${sdata}/model.json)
# (Before: accepted and ignored by the oracle, sweep and learn strategies.)
flextune_add_cli_failure_test(ti_mismatch_flag_with_learn unit
  "--allow-model-mismatch: the learn strategy uses the simulator only, no model"
  tune --strategy learn --allow-model-mismatch)
# --optimizer grid honours --points in a surrogate strategy (it used the surrogate budget, 200).
flextune_add_cli_test(ti_grid_honours_points integration
  "\"evaluations\":5,\"evaluator\":\"surrogate\",\"optimizer\":\"grid\",\"stage\":\"search\",\"termination\":\"grid-complete\""
  tune --strategy surrogate --optimizer grid --points 5 --model ${sdata}/model.json --json)

# --- Bounded work.
flextune_add_cli_failure_test(ti_sweep_points_huge unit "--points: '1e9' must be an integer in 2..10000"
  sweep --points 1e9)
flextune_add_cli_failure_test(ti_tune_points_huge unit
  "--points: '1000000000' must be an integer in 2..10000" tune --strategy sweep --points 1000000000)
flextune_add_cli_failure_test(ti_adaptive_long unit
  "= 100000000 samples: more than max_samples = 200000"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --t-final 1e6)
flextune_add_cli_failure_test(ti_adaptive_fine unit "= 1e\\+11 samples: more than max_samples"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --sample-interval 1e-9)
# These overflowed the step count and reported "stable, t_end 0 s, 0 steps".
flextune_add_cli_failure_test(ti_adaptive_overflow unit "= 1e\\+310|= inf samples: more than max_samples"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --t-final 1e308)
flextune_add_cli_failure_test(ti_adaptive_tiny_interval unit "= 1e\\+22 samples: more than max_samples"
  adaptive --plant ${examples}/case_b_plant.json --reference ${examples}/case_b_reference.json
  --sample-interval 1e-20)
flextune_add_cli_failure_test(ti_train_classifier_decay_inf unit
  "--classifier-decay: 'inf' must be a finite number >= 0"
  train --data ${sdata}/small.csv --out never.json --classifier-decay inf)
flextune_add_cli_failure_test(ti_train_too_many_patterns unit
  "small.csv: 60 patterns, more than max_patterns = 50"
  train --data ${sdata}/small.csv --out never.json --max-patterns 50)

# --- Errors that say what is wrong.
flextune_add_cli_failure_test(ti_model_overflow unit
  "overflow_model.json: malformed JSON: .*number overflow"
  predict --model ${data}/overflow_model.json --input ${sdata}/cases.csv)
flextune_add_cli_failure_test(ti_csv_directory unit "data is a directory, not a CSV file"
  train --data ${data} --out never.json)
flextune_add_cli_failure_test(ti_json_directory unit "data is a directory, not a JSON file"
  simulate --plant ${data})
flextune_add_cli_test(ti_csv_byte_order_mark integration
  "^theta_ref_deg,payload_kg,kp,kd,kvc,criterion_predicted"
  predict --model ${sdata}/model.json --input ${data}/bom_cases.csv)
flextune_add_cli_failure_test(ti_unknown_command unit
  "unknown command 'tnue'; did you mean 'tune'\\? \\(commands: simulate, tune, sweep"
  tnue)
flextune_add_cli_failure_test(ti_no_command unit "a command is required: simulate, tune")
flextune_add_cli_success_test(ti_help unit "Subcommands:.*simulate.*adaptive.*check" help)
flextune_add_cli_success_test(ti_help_command unit "--theta-ref-deg" help simulate)
flextune_add_cli_success_test(ti_version unit "^flextune 0\\.1\\.0\n$" --version)
flextune_add_cli_failure_test(ti_unknown_option unit
  "flextune simulate: unknown option '--theta-ref'; did you mean '--theta-ref-deg'\\?"
  simulate --theta-ref 24)
flextune_add_cli_failure_test(ti_unknown_option_far unit "unknown option '--frobnicate' \\(flextune"
  simulate --frobnicate 3)
flextune_add_cli_failure_test_code(ti_check_fails unit 3
  "Assumption 4 FAILS.*flextune: an assumption fails"
  check --plant ${PROJECT_SOURCE_DIR}/tests/adaptive/data/cb_indefinite_plant.json
  --reference ${examples}/case_b_reference.json)
flextune_add_cli_failure_test(ti_adaptive_forced_b_on_case_a unit
  "case_a_plant.json: case B forced on a plant with CB = .* = 0"
  adaptive --plant ${examples}/case_a_plant.json --reference ${examples}/case_a_reference.json
  --case B)
flextune_add_cli_failure_test_code(ti_compare_unstable integration 3
  "adaptive PID .*UNSTABLE.*flextune: adaptive PID is unstable"
  compare --reference-tau 1e-9 --model ${sdata}/model.json)
# An empty string as its own argument (CLI11 read it as 0 for numbers: --payload-kg ""
# ran at 0 kg). The '|'-joined wrapper cannot carry an empty argument, so these call
# the CLI directly; the message appears only on refusal.
add_test(NAME ti_empty_number_argument COMMAND ${FLEXTUNE_CLI} simulate --payload-kg "")
set_tests_properties(ti_empty_number_argument PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--payload-kg: '' must be a finite number")
add_test(NAME ti_empty_path_argument COMMAND ${FLEXTUNE_CLI} simulate --plant "")
set_tests_properties(ti_empty_path_argument PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--plant: an empty value is not allowed")
flextune_add_cli_failure_test(ti_modes_fraction unit
  "flextune simulate: error: --modes: .2\\.5. must be an integer \\(flextune simulate --help lists the options\\)\n"
  simulate --modes 2.5)
