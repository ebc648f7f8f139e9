# Cases from a hostile probe run after the trust fixes: each exited 0 with an input it
# ignored or a file it damaged (or ran without bound), now refused naming the option.
set(sdata ${PROJECT_SOURCE_DIR}/tests/surrogate/data)
set(adata ${PROJECT_SOURCE_DIR}/examples/adaptive)
# A copy, so that a regression overwrites the copy and not the shipped fixture.
configure_file(${sdata}/small.csv ${CMAKE_CURRENT_BINARY_DIR}/probe_small.csv COPYONLY)
configure_file(${sdata}/small.csv.meta.json ${CMAKE_CURRENT_BINARY_DIR}/probe_small.csv.meta.json
  COPYONLY)
# train --out onto the data set's sidecar replaced it (the data set could no longer resume).
flextune_add_cli_failure_test(cli_probe_train_out_is_sidecar unit
  "--out .*probe_small.csv.meta.json is the same file as --data \\(its sidecar\\)"
  train --data ${CMAKE_CURRENT_BINARY_DIR}/probe_small.csv
  --out ${CMAKE_CURRENT_BINARY_DIR}/probe_small.csv.meta.json)
# Options without effect in the chosen mode were ignored.
flextune_add_cli_failure_test(cli_probe_relay_epsilon_with_mpid unit
  "--relay-epsilon applies to --law mpid-relay only" simulate --law mpid --relay-epsilon 0.01)
flextune_add_cli_failure_test(cli_probe_lm_patience_with_scg unit
  "--lm-patience applies to --trainer lm only"
  train --data ${sdata}/small.csv --out never.json --lm-patience 5)
flextune_add_cli_failure_test(cli_probe_patience_with_lm unit
  "--patience applies to --trainer scg; use --lm-patience"
  train --data ${sdata}/small.csv --out never.json --trainer lm --patience 5)
# A sample interval longer than the run gave two samples and reported "stable".
flextune_add_cli_failure_test(cli_probe_adaptive_interval_beyond_run unit
  "sample_interval_s = 50 s is longer than t_final_s = 40 s"
  adaptive --plant ${adata}/case_a_plant.json --reference ${adata}/case_a_reference.json
  --t-final 40 --sample-interval 50)
# More adaptive rounds than patterns ran fewer stages than asked; a huge candidate count
# held a candidate pool of gigabytes.
flextune_add_cli_failure_test(cli_probe_dataset_rounds_beyond_patterns unit
  "rounds = 1000000: more than the 9 patterns left after the initial stage of 11"
  dataset --n 20 --design adaptive --rounds 1000000 --out never.csv)
flextune_add_cli_failure_test(cli_probe_dataset_candidates_cap unit
  "candidates_per_point = 1000000: must be in 1..10000"
  dataset --n 20 --design adaptive --candidates-per-point 1000000 --out never.csv)
flextune_add_cli_failure_test(cli_probe_tune_kvc_max_nan unit
  "--kvc-max: 'nan' must be a finite number" tune --strategy oracle --kvc-max nan)
# simulate had no cap on the gains: Kvc 1e14 ran for half a minute, 1e308 without end.
flextune_add_cli_failure_test(cli_probe_simulate_kvc_cap unit
  "--kvc 1e\\+14: \\|value\\| must be <= 1000000000" simulate --kvc 0,1e14)
flextune_add_cli_failure_test(cli_probe_simulate_kd_cap unit
  "--kd 10000000: \\|value\\| must be <= 100000" simulate --kd 1e7)
# A plant value of the wrong type was named without the value given.
flextune_add_cli_failure_test(cli_probe_plant_text_value unit
  "text_rigidity_plant.json: 'EI' must be a number, not \"stiff\""
  simulate --plant ${PROJECT_SOURCE_DIR}/tests/cli/data/text_rigidity_plant.json)
