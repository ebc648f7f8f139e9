flextune_add_test(test_gradients unit test_gradients.cpp)
flextune_add_test(test_scg unit test_scg.cpp)
flextune_add_test(test_metrics unit test_metrics.cpp)
flextune_add_test(test_model_io unit test_model_io.cpp)
target_compile_definitions(test_model_io PRIVATE FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Several outputs: their fits, censoring of +inf values, gradients, files, 12 inputs.
flextune_add_test(test_model_outputs unit test_model_outputs.cpp)
flextune_add_test(test_train_smooth unit test_train_smooth.cpp)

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
flextune_add_cli_failure_test(cli_train_bad_output_margin unit "output_bound_margin = -1: must be >= 0"
  train --data ${D}/small.csv --out never.json --output-margin -1)

# The staged design around the stability cliff: a library test (about 80 oracle runs and
# four screening fits) and the command.
flextune_add_test(test_adaptive_design integration test_adaptive_design.cpp)
flextune_add_cli_test(cli_dataset_adaptive integration "wrote cli_adaptive.csv: 40 patterns"
  dataset --n 40 --design adaptive --seed 2 --out cli_adaptive.csv --threads 2)
flextune_add_cli_failure_test(cli_dataset_adaptive_bad_fraction unit
  "adaptive design: initial_fraction = 1.5: must be in \\(0, 1\\]"
  dataset --n 40 --design adaptive --initial-fraction 1.5 --out never.csv)
flextune_add_cli_failure_test(cli_dataset_rounds_without_adaptive unit
  "--rounds and --candidates-per-point apply to --design adaptive only"
  dataset --n 40 --design lhs --rounds 3 --out never.csv)

# One domain rule: every prediction call refuses outside the model's domain.
flextune_add_test(test_model_domain unit test_model_domain.cpp)

# A model is compared with the setting it is used in (plant, law, horizon, integrator).
flextune_add_test(test_model_use unit test_model_use.cpp)
target_compile_definitions(test_model_use PRIVATE FLEXTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
flextune_add_test(test_train_options unit test_train_options.cpp)
# The plot cli_train_plot writes, opened.
flextune_add_plot_check(cli_train_plot cli_fit.png 1000 800 "" 0)
