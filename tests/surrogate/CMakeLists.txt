flextune_add_test(test_gradients unit test_gradients.cpp)
flextune_add_test(test_scg unit test_scg.cpp)
flextune_add_test(test_metrics unit test_metrics.cpp)
flextune_add_test(test_model_io unit test_model_io.cpp)
target_compile_definitions(test_model_io PRIVATE FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Several outputs: their fits, censoring of +inf values, gradients, files, 12 inputs.
flextune_add_test(test_model_outputs unit test_model_outputs.cpp)
flextune_add_test(test_train_smooth unit test_train_smooth.cpp)
flextune_add_test(test_distill unit test_distill.cpp)
# Ordinary kriging, the learning loop's second model, against the equations written out.
flextune_add_test(test_kriging unit test_kriging.cpp)

# ---- The dataset / train / predict commands, end to end and on bad input. Test files are
# in data/ (small.csv: 60 LHS patterns, seed 11; model.json: a 5-5-7-1 network trained on
# it; the others are broken copies named after what is wrong with them).
set(D ${CMAKE_CURRENT_SOURCE_DIR}/data)

flextune_add_cli_test(cli_dataset integration "wrote cli_data.csv: 12 patterns"
  dataset --n 12 --design sobol --seed 3 --out cli_data.csv --threads 2)
flextune_add_cli_test(cli_train_scg integration "test: [0-9]+ stable patterns, log C: NMSE"
  train --data ${D}/small.csv --out cli_model.json --hidden 5,7 --restarts 2 --test-fraction 0.2)
set_tests_properties(cli_train_scg PROPERTIES FIXTURES_SETUP cli_model)
flextune_add_cli_test(cli_train_lm_json integration "\"test\":{\"nmse\":[-0-9.e]+,\"nmse_log\""
  train --data ${D}/small.csv --out cli_model_lm.json --trainer lm --hidden 5,7 --restarts 2
        --committee 2 --json)
flextune_add_cli_test(cli_train_plot integration "wrote cli_model_plot.json"
  train --data ${D}/small.csv --out cli_model_plot.json --hidden 5,7 --restarts 1
        --plot cli_fit.png)
# A single 5-5-7-1 distilled from a small committee (surrogate/distill.hpp).
flextune_add_cli_test(cli_train_distill integration
  "distilled: fitted to the data and to 300 patterns labelled by a committee of 10 x \\[5,8,8,8,1\\].*test: [0-9]+ stable patterns, log C: NMSE"
  train --data ${D}/small.csv --out cli_model_distill.json --hidden 5,7 --committee 1 --restarts 1
        --distill 300 --threads 2)
flextune_add_cli_test(cli_train_distill_json integration
  "\"distillation\":{\"real_patterns\":48,\"synthetic_design\":\"lhs\",\"synthetic_patterns\":200,"
  train --data ${D}/small.csv --out cli_model_distill_json.json --hidden 5,7 --committee 1
        --restarts 1 --distill 200 --threads 2 --json)
flextune_add_cli_failure_test(cli_train_distill_outputs unit
  "--distill fits the criterion alone; drop --outputs or --distill"
  train --data ${D}/small.csv --out cli_model_distill_outputs.json --distill 300
        --outputs settling_time_s)
flextune_add_cli_failure_test(cli_train_distill_too_many unit
  "--distill: .*200000"
  train --data ${D}/small.csv --out cli_model_distill_big.json --distill 300000)
flextune_add_cli_test(cli_predict integration
  "case,theta_ref_deg,payload_kg,kp,kd,kvc,criterion_predicted,stable_predicted,stable_probability\nA,24,"
  predict --model cli_model.json --input ${D}/cases.csv)
set_tests_properties(cli_predict PROPERTIES FIXTURES_REQUIRED cli_model)
flextune_add_cli_test(cli_predict_extrapolation integration "B,24,0.5,600,400,2000000,[-0-9.e]+,[01],[-0-9.e]+,1"
  predict --model ${D}/model.json --input ${D}/cases_outside.csv --allow-extrapolation)

# Bad input: each must fail with a message naming what is wrong.
flextune_add_cli_failure_test(cli_train_missing_column unit "missing column 'kd'"
  train --data ${D}/missing_column.csv --out never.json)
flextune_add_cli_failure_test(cli_train_extra_field unit "line 4 has 9 fields, the header has 8"
  train --data ${D}/extra_field.csv --out never.json)
flextune_add_cli_failure_test(cli_train_text_field unit "line 3, column 'kp': 'fast' is not a number"
  train --data ${D}/text_field.csv --out never.json)
flextune_add_cli_failure_test(cli_train_nan_field unit "column 'kd': 'nan' is not a number"
  train --data ${D}/nan_field.csv --out never.json)
flextune_add_cli_failure_test(cli_train_empty unit "empty file"
  train --data ${D}/empty.csv --out never.json)
flextune_add_cli_failure_test(cli_train_incomplete unit "incomplete data set \\(20 rows missing\\)"
  train --data ${D}/incomplete.csv --out never.json)
flextune_add_cli_failure_test(cli_train_bad_hidden unit "--hidden: 'x' is not a finite number"
  train --data ${D}/small.csv --out never.json --hidden 5,x)
flextune_add_cli_failure_test(cli_train_bad_trainer unit "--trainer: adam not in \\{scg,lm\\}"
  train --data ${D}/small.csv --out never.json --trainer adam)
flextune_add_cli_failure_test(cli_predict_other_version unit "format_version 99 is not supported"
  predict --model ${D}/model_v99.json --input ${D}/cases.csv)
flextune_add_cli_failure_test(cli_predict_wrong_layers unit "regressor 0: 'weights' must hold 93 numbers for layers \\[5,6,7,1\\], got 80"
  predict --model ${D}/model_bad_layers.json --input ${D}/cases.csv)
flextune_add_cli_failure_test(cli_predict_outside_domain unit "line 3: kvc = 2000000 is outside the model's domain \\[0, 1000000\\]"
  predict --model ${D}/model.json --input ${D}/cases_outside.csv)
flextune_add_cli_failure_test(cli_predict_missing_column unit "missing column 'kvc'"
  predict --model ${D}/model.json --input ${D}/cases_missing.csv)
flextune_add_cli_failure_test(cli_dataset_bad_design unit "unknown design 'grid'"
  dataset --n 10 --design grid --out never.csv)
flextune_add_cli_failure_test(cli_dataset_bad_domain unit "'kvc' has range \\[5, 1\\]"
  dataset --n 10 --domain ${D}/bad_domain.json --out never.csv)
flextune_add_cli_failure_test(cli_dataset_resume_mismatch unit "cannot resume: 'seed'"
  dataset --n 60 --seed 999 --out ${D}/small.csv)
# A run past its wall-clock limit is a failed row, not unstable (1 ns: passed at the first
# check whatever the load); the summary counts it and names --retry-failed.
flextune_add_cli_test(cli_dataset_eval_time_limit integration
  "wrote cli_failed.csv: 4 patterns \\(0 unstable, 4 failed\\).*4 failed evaluations .*--retry-failed"
  dataset --n 4 --seed 2 --eval-time-limit-s 1e-9 --retries 1 --out cli_failed.csv --threads 1)
flextune_add_cli_test(cli_dataset_eval_time_limit_json integration
  "\"failed\":4,.*\"retried_failed_rows\":0,"
  dataset --n 4 --seed 2 --eval-time-limit-s 1e-9 --out cli_failed_json.csv --threads 1 --json)
flextune_add_cli_failure_test(cli_dataset_bad_eval_time_limit unit
  "--eval-time-limit-s: '0' must be a finite number > 0"
  dataset --n 4 --eval-time-limit-s 0 --out never.csv)
flextune_add_cli_failure_test(cli_dataset_retry_failed_adaptive unit
  "--retry-failed: applies to lhs, sobol and random designs"
  dataset --n 40 --design adaptive --retry-failed --out never.csv)
flextune_add_cli_failure_test(cli_dataset_bad_retries unit
  "--retries: '101' must be an integer in 0..100"
  dataset --n 4 --retries 101 --out never.csv)
flextune_add_cli_failure_test(cli_train_bad_output_margin unit "output_bound_margin = -1: must be >= 0"
  train --data ${D}/small.csv --out never.json --output-margin -1)

# ---- Metric columns end to end: dataset --metrics, train --outputs, predict prints each
# output (a small model: 40 patterns, committees of two 5-networks, about 1 s).
flextune_add_cli_test(cli_dataset_metrics integration "wrote cli_metrics.csv: 40 patterns"
  dataset --n 40 --seed 4 --metrics --out cli_metrics.csv --threads 2)
set_tests_properties(cli_dataset_metrics PROPERTIES FIXTURES_SETUP cli_metrics_data)
flextune_add_cli_test(cli_dataset_u_max_json integration
  "\"metrics\":\\[\\],\"n\":12,.*\"u_max_V\":150\\.0"
  dataset --n 12 --seed 3 --u-max 150 --json --out cli_u_max.csv --threads 2)
flextune_add_cli_test(cli_train_outputs integration
  "settling_time_s \\([^\n]+\\), test: [0-9]+ patterns, NMSE [-0-9.e]+, r [-0-9.e]+\n  overshoot_percent \\([^\n]+\\), test: [0-9]+ patterns, NMSE"
  train --data cli_metrics.csv --out cli_metrics_model.json --outputs settling_time_s,overshoot_percent
        --hidden 5 --committee 2 --restarts 1 --test-fraction 0.2 --threads 2)
set_tests_properties(cli_train_outputs PROPERTIES FIXTURES_REQUIRED cli_metrics_data
  FIXTURES_SETUP cli_metrics_model)
flextune_add_cli_test(cli_train_outputs_all integration
  "\"outputs\":\\[\\{.*\"name\":\"criterion\".*\"name\":\"integral_delta_sq\".*\"name\":\"peak_tip_deflection_m\""
  train --data cli_metrics.csv --out cli_metrics_all.json --outputs all --hidden 4 --committee 1
        --restarts 1 --max-iterations 50 --threads 2 --json)
set_tests_properties(cli_train_outputs_all PROPERTIES FIXTURES_REQUIRED cli_metrics_data)
flextune_add_cli_test(cli_predict_outputs integration
  "case,theta_ref_deg,payload_kg,kp,kd,kvc,criterion_predicted,stable_predicted,stable_probability,settling_time_s_predicted,overshoot_percent_predicted\nA,24,0.5,600,400,0,[0-9.e-]+,[01],[0-9.e-]+,[0-9.e-]+,[0-9.e-]+\n"
  predict --model cli_metrics_model.json --input ${D}/cases.csv)
set_tests_properties(cli_predict_outputs PROPERTIES FIXTURES_REQUIRED cli_metrics_model)
flextune_add_cli_test(cli_predict_outputs_json integration
  "\"outputs\":\\[\"criterion\",\"settling_time_s\",\"overshoot_percent\"\\],\"rows\":\\[\\{\"inputs\":\\{[^}]*\"kvc\":0\\.0[^}]*\\},\"line\":2,\"predicted\":\\{\"criterion\":[0-9.e-]+,\"overshoot_percent\":[0-9.e-]+,\"settling_time_s\":[0-9.e-]+\\},\"stable_predicted\":(true|false)"
  predict --model cli_metrics_model.json --input ${D}/cases.csv --json)
set_tests_properties(cli_predict_outputs_json PROPERTIES FIXTURES_REQUIRED cli_metrics_model)
# Bad --outputs and --u-max, each named with its value.
flextune_add_cli_failure_test(cli_train_unknown_output unit
  "--outputs: cli_metrics.csv: output 'settle' is not a metric column \\(its metric columns: integral_delta_sq, "
  train --data cli_metrics.csv --out never.json --outputs settle)
set_tests_properties(cli_train_unknown_output PROPERTIES FIXTURES_REQUIRED cli_metrics_data)
flextune_add_cli_failure_test(cli_train_output_not_recorded unit
  "--outputs: .*small.csv: output 'settling_time_s' is not a metric column \\(it has no metric columns: flextune dataset --metrics records them\\)"
  train --data ${D}/small.csv --out never.json --outputs settling_time_s)
flextune_add_cli_failure_test(cli_train_outputs_all_none unit
  "--outputs all: .*small.csv has no metric columns"
  train --data ${D}/small.csv --out never.json --outputs all)
flextune_add_cli_failure_test(cli_train_outputs_empty_name unit
  "--outputs: empty name in 'settling_time_s,,overshoot_percent'"
  train --data ${D}/small.csv --out never.json --outputs settling_time_s,,overshoot_percent)
flextune_add_cli_failure_test(cli_train_outputs_twice unit
  "outputs: 'overshoot_percent' appears twice"
  train --data cli_metrics.csv --out never.json --outputs overshoot_percent,overshoot_percent)
set_tests_properties(cli_train_outputs_twice PROPERTIES FIXTURES_REQUIRED cli_metrics_data)
flextune_add_cli_failure_test(cli_train_outputs_test_data_without unit
  "--test-data: .*small.csv: output 'overshoot_percent' is not a metric column"
  train --data cli_metrics.csv --out never.json --outputs overshoot_percent --test-data ${D}/small.csv)
set_tests_properties(cli_train_outputs_test_data_without PROPERTIES FIXTURES_REQUIRED cli_metrics_data)
flextune_add_cli_failure_test(cli_dataset_bad_u_max unit "--u-max: '-1' must be a finite number >= 0"
  dataset --n 10 --u-max -1 --out never.csv)
flextune_add_cli_failure_test(cli_dataset_nan_u_max unit "--u-max: 'nan' must be a finite number >= 0"
  dataset --n 10 --u-max nan --out never.csv)
flextune_add_cli_failure_test(cli_dataset_resume_u_max unit
  "cannot resume: 'u_max_V' is null there but 300\\.0 in this run"
  dataset --n 40 --seed 4 --metrics --u-max 300 --out cli_metrics.csv)
set_tests_properties(cli_dataset_resume_u_max PROPERTIES FIXTURES_REQUIRED cli_metrics_data)
flextune_add_cli_failure_test(cli_dataset_resume_metrics unit
  "cannot resume: 'metrics' is \\[\\] there but \\[\"integral_delta_sq\","
  dataset --n 60 --seed 11 --metrics --out ${D}/small.csv)

# The staged design around the stability cliff: a library test (about 80 oracle runs and
# four screening fits) and the command.
flextune_add_test(test_adaptive_design integration test_adaptive_design.cpp)
flextune_add_cli_test(cli_dataset_adaptive integration "wrote cli_adaptive.csv: 40 patterns"
  dataset --n 40 --design adaptive --seed 2 --out cli_adaptive.csv --threads 2)
# From scratch each time: a file left by an earlier run of this build folder would be
# resumed, and refused once the recipe changed.
add_test(NAME cli_dataset_adaptive_clean
  COMMAND ${CMAKE_COMMAND} -E rm -f cli_adaptive.csv cli_adaptive.csv.meta.json)
set_tests_properties(cli_dataset_adaptive_clean PROPERTIES LABELS integration
  FIXTURES_SETUP cli_adaptive_fresh)
set_tests_properties(cli_dataset_adaptive PROPERTIES FIXTURES_REQUIRED cli_adaptive_fresh)
flextune_add_cli_failure_test(cli_dataset_adaptive_bad_fraction unit
  "adaptive design: initial_fraction = 1.5: must be in \\(0, 1\\]"
  dataset --n 40 --design adaptive --initial-fraction 1.5 --out never.csv)
flextune_add_cli_failure_test(cli_dataset_rounds_without_adaptive unit
  "--rounds, --candidates-per-point and --disagreement-weight apply to --design adaptive only"
  dataset --n 40 --design lhs --rounds 3 --out never.csv)
flextune_add_cli_failure_test(cli_dataset_disagreement_without_adaptive unit
  "--disagreement-weight apply to --design adaptive only"
  dataset --n 40 --design lhs --disagreement-weight 3 --out never.csv)
flextune_add_cli_failure_test(cli_dataset_adaptive_bad_disagreement unit
  "adaptive design: disagreement_weight = -1: must be finite and >= 0"
  dataset --n 40 --design adaptive --disagreement-weight -1 --out never.csv)

# One domain rule: every prediction call refuses outside the model's domain.
flextune_add_test(test_model_domain unit test_model_domain.cpp)

# A model is compared with the setting it is used in (plant, law, horizon, integrator).
flextune_add_test(test_model_use unit test_model_use.cpp)
target_compile_definitions(test_model_use PRIVATE FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
flextune_add_test(test_train_options unit test_train_options.cpp)
# The plot cli_train_plot writes, opened.
flextune_add_plot_check(cli_train_plot cli_fit.png 1000 800 "" 0)
# The arm's metrics learnt from 160 simulator runs, checked on 120 fresh ones (about 10 s).
flextune_add_test(test_train_metrics integration test_train_metrics.cpp)
