# A model is used only with what it was made for: tune --model, sweep and compare refuse a
# model whose data set was made with another law, horizon, number of modes or plant, name
# the first difference, and go on with a warning under --allow-model-mismatch. The actuator
# limit (dataset --u-max) too, against commands run without one. The models
# are made here by the tool itself (small data sets, one small network: about 0.5 s each).
set(P ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(variants law horizon modes plant umax)
set(law_args --law pd)
set(horizon_args --t-final-s 5)
set(modes_args --modes 3)
set(plant_args --plant ${P}/heavy_hub_plant.json)
set(umax_args --u-max 300)
set(law_expected "was trained for law 'pd', this run uses 'mpid'")
set(horizon_expected "was trained for horizon t_final_s = 5 s, this run uses 10 s")
set(modes_expected "was trained for plant N = 3, this run uses N = 2")
set(plant_expected "was trained for plant Jh = 3, this run uses Jh = 2")
set(umax_expected "was trained for actuator limit u_max_V = 300 V, this run uses none")
foreach(v IN LISTS variants)
  flextune_add_cli_test(cli_model_use_data_${v} integration "wrote mu_${v}.csv: 24 patterns"
    dataset --n 24 --seed 5 --threads 2 --out mu_${v}.csv ${${v}_args})
  set_tests_properties(cli_model_use_data_${v} PROPERTIES FIXTURES_SETUP mu_data_${v})
  flextune_add_cli_test(cli_model_use_train_${v} integration "wrote mu_${v}.json"
    train --data mu_${v}.csv --out mu_${v}.json --hidden 5 --restarts 1 --committee 1
          --test-fraction 0 --threads 1)
  set_tests_properties(cli_model_use_train_${v} PROPERTIES
    FIXTURES_REQUIRED mu_data_${v} FIXTURES_SETUP mu_model_${v})
  foreach(command IN ITEMS tune sweep compare)
    flextune_add_cli_failure_test(cli_model_use_${v}_${command} unit
      "mu_${v}.json ${${v}_expected} \\(use --allow-model-mismatch to use it anyway\\)"
      ${command} --model mu_${v}.json)
    set_tests_properties(cli_model_use_${v}_${command} PROPERTIES FIXTURES_REQUIRED mu_model_${v})
  endforeach()
endforeach()

# The comparison is with this run's setting, not with the defaults: the same models are
# accepted where the run matches them.
flextune_add_cli_test(cli_model_use_modes_match integration "\"feasible\":true"
  tune --model mu_modes.json --modes 3 --json)
flextune_add_cli_test(cli_model_use_plant_match integration "\"feasible\":true"
  tune --model mu_plant.json --plant ${P}/heavy_hub_plant.json --json)
set_tests_properties(cli_model_use_modes_match PROPERTIES FIXTURES_REQUIRED mu_model_modes
  FAIL_REGULAR_EXPRESSION "trained for")
set_tests_properties(cli_model_use_plant_match PROPERTIES FIXTURES_REQUIRED mu_model_plant
  FAIL_REGULAR_EXPRESSION "trained for")

# The override: used anyway, and said so (tune as a note in its result, sweep and compare
# as a warning on stderr).
flextune_add_cli_test(cli_model_use_override_tune integration
  "\"feasible\":true.*\"notes\":\\[.*\"mu_law.json was trained for law 'pd', this run uses 'mpid'; used anyway \\(--allow-model-mismatch\\)\""
  tune --model mu_law.json --allow-model-mismatch --json)
flextune_add_cli_test(cli_model_use_override_sweep integration
  "warning: mu_horizon.json was trained for horizon t_final_s = 5 s, this run uses 10 s; used anyway"
  sweep --model mu_horizon.json --allow-model-mismatch --points 2)
flextune_add_cli_test(cli_model_use_override_compare integration
  "warning: mu_plant.json was trained for plant Jh = 3, this run uses Jh = 2; used anyway.*adaptive PID"
  compare --model mu_plant.json --allow-model-mismatch)
set_tests_properties(cli_model_use_override_tune PROPERTIES FIXTURES_REQUIRED mu_model_law)
set_tests_properties(cli_model_use_override_sweep PROPERTIES FIXTURES_REQUIRED mu_model_horizon)
set_tests_properties(cli_model_use_override_compare PROPERTIES FIXTURES_REQUIRED mu_model_plant)

# A model that does not say what it was made for is refused too, naming the missing
# record: one trained on a CSV without its sidecar, and one from before the integrator
# settings were recorded (data/model_without_integrator.json).
flextune_add_cli_test(cli_model_use_train_bare integration "wrote mu_bare.json"
  train --data ${P}/no_sidecar.csv --out mu_bare.json --hidden 5 --restarts 1 --committee 1
        --test-fraction 0 --threads 1)
set_tests_properties(cli_model_use_train_bare PROPERTIES FIXTURES_SETUP mu_model_bare)
flextune_add_cli_failure_test(cli_model_use_bare_tune unit
  "mu_bare.json has no record of the plant it was trained for.*--allow-model-mismatch"
  tune --model mu_bare.json)
set_tests_properties(cli_model_use_bare_tune PROPERTIES FIXTURES_REQUIRED mu_model_bare)
flextune_add_cli_failure_test(cli_model_use_no_integrator_sweep unit
  "model_without_integrator.json has no record of the integrator settings it was trained for"
  sweep --model ${P}/model_without_integrator.json)

# One domain rule: sweep refuses a Kvc beyond the network's domain, as tune and predict do.
flextune_add_cli_failure_test(cli_model_use_sweep_outside_domain unit
  "--kvc-max 2000000 is outside the model's Kvc domain \\[0, 1000000\\]"
  sweep --model ${CMAKE_SOURCE_DIR}/tests/surrogate/data/model.json --kvc-max 2e6 --points 3)

# A data set whose sidecar predates the integrator record (tests/surrogate/data/small.csv,
# computed with ARKODE, the default then) ...
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/old_sidecar)
add_test(NAME cli_model_use_old_sidecar_copy
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_SOURCE_DIR}/tests/surrogate/data/small.csv
          ${CMAKE_SOURCE_DIR}/tests/surrogate/data/small.csv.meta.json
          ${CMAKE_CURRENT_BINARY_DIR}/old_sidecar/)
set_tests_properties(cli_model_use_old_sidecar_copy PROPERTIES FIXTURES_SETUP old_sidecar)
# ... but not resumed by the dop853 oracle: its rows are ARKODE's, and a data set is not
# finished by another integrator than it was begun with.
flextune_add_cli_failure_test(cli_model_use_old_sidecar_not_resumed integration
  "cannot resume: 'integrator' is null there but \\{.*dop853.*\\} in this run"
  dataset --n 60 --seed 11 --threads 1 --out old_sidecar/small.csv)
set_tests_properties(cli_model_use_old_sidecar_not_resumed PROPERTIES FIXTURES_REQUIRED old_sidecar)
