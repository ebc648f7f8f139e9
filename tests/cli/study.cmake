# tune --study and the study command (issue 9): bad study files refused with exit 2 and a
# message naming key, value and rule; the template tunes as printed; an infeasible study
# exits 3 naming the requirement; the shipped examples run. Labels: unit or integration,
# and study.
set(studies ${CMAKE_CURRENT_SOURCE_DIR}/data/studies)
set(example_studies ${PROJECT_SOURCE_DIR}/examples/studies)
set(test_model ${PROJECT_SOURCE_DIR}/tests/surrogate/data/model.json)
set(study_tests "")

# flextune_add_study_test(<name> <label> <study|TEMPLATE> <exit code> <regex>
#   [SET k=v…] [REMOVE k…] [ARGS a…]): tune --study on a copy (tune_study.cmake), labelled
#   <label> and study.
function(flextune_add_study_test name label study code regex)
  cmake_parse_arguments(PARSE_ARGV 5 arg "" "" "SET;REMOVE;ARGS")
  string(JOIN "|" joined_args ${arg_ARGS})
  string(JOIN "|" joined_set ${arg_SET})
  string(JOIN "|" joined_remove ${arg_REMOVE})
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -DCLI=${FLEXTUNE_CLI} "-DSTUDY=${study}" "-DSET=${joined_set}"
            "-DREMOVE=${joined_remove}" "-DARGS=${joined_args}" -DEXIT_CODE=${code}
            "-DREGEX=${regex}" -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR} -DNAME=${name}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/tune_study.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "${label};study" TIMEOUT 300)
endfunction()

# --- Refused study files: exit 2, the file, the key, the value and the rule named.
flextune_add_cli_failure_test(study_unknown_key unit
  "unknown_key.json: unknown key 'gian' \\(study keys: task, gains, objective, requirements"
  tune --study ${studies}/unknown_key.json)
flextune_add_cli_failure_test(study_unknown_metric unit
  "requirements: unknown metric 'settle_time' \\(metrics: criterion, integral_delta_sq, .*settling_time_s"
  tune --study ${studies}/unknown_metric.json)
flextune_add_cli_failure_test(study_inverted_bounds unit
  "gains.kvc: min 1000000 must be below max 1000" tune --study ${studies}/inverted_bounds.json)
flextune_add_cli_failure_test(study_zero_weight unit
  "objective.criterion = 0: a weight must be > 0" tune --study ${studies}/zero_weight.json)
flextune_add_cli_failure_test(study_no_tuned_gain unit
  "gains: no tuned gain \\(give at least one of kp, kd, kvc as" tune --study ${studies}/no_tuned_gain.json)
flextune_add_cli_failure_test(study_gain_beyond_cap unit
  "gains.kvc.max = 1e\\+12: \\|value\\| must be <= 1000000000" tune --study ${studies}/gain_beyond_cap.json)
flextune_add_cli_failure_test(study_zero_step unit
  "task.theta_ref_deg = 0: must be non-zero" tune --study ${studies}/zero_step.json)
flextune_add_cli_failure_test(study_wrong_type unit
  "task.theta_ref_deg must be a number, not \"24\"" tune --study ${studies}/wrong_type.json)
# Robust tuning (issue 10): a plant parameter the network does not take is refused with
# the surrogate strategies, naming the ones that can; the oracle strategy tunes over it and
# reports the worst point found (J grows with the payload here: its end, 0.5 kg).
flextune_add_cli_failure_test(study_robust unit
  "robust.json: uncertain.EI: the network has no input for EI, so the 'surrogate-then-oracle' strategy cannot tune over it: give \"strategy\": \"oracle\" or \"sweep\""
  tune --study ${studies}/robust.json)
flextune_add_cli_test(study_robust_oracle integration
  "\"robust\":\"worst-case\".*\"robust_objective_oracle\":[0-9.e-]+.*\"worst_case\":{\"objective\":[0-9.e-]+,\"parameters\":{\"payload_kg\":0\.5}}"
  tune --study ${studies}/robust_oracle.json --json --plot ${CMAKE_CURRENT_BINARY_DIR}/robust.svg)
flextune_add_plot_check(study_robust_oracle ${CMAKE_CURRENT_BINARY_DIR}/robust.svg 1000 650
  "robust gains, oracle|nominal gains, oracle|set samples|worst point|payload_kg" 20)
flextune_add_cli_failure_test(study_malformed unit "malformed.json: malformed JSON"
  tune --study ${studies}/malformed.json)
flextune_add_cli_failure_test(study_missing_file unit "cannot open .*no_such_study.json: no such file"
  tune --study ${studies}/no_such_study.json)
# The one-gain options are a shorthand: beside a study they are refused, naming the key.
flextune_add_cli_failure_test(study_with_kp unit
  "--kp: not with --study \\(the study file gives it, as 'gains.kp'\\)"
  tune --study ${studies}/oracle_small.json --kp 500)
flextune_add_cli_failure_test(study_with_strategy unit
  "--strategy: not with --study \\(the study file gives it, as 'strategy'\\)"
  tune --study ${studies}/oracle_small.json --strategy sweep)
flextune_add_cli_failure_test(study_model_with_oracle unit
  "--model: the study's oracle strategy uses the simulator only, no model"
  tune --study ${studies}/oracle_small.json --model ${test_model})
flextune_add_cli_failure_test(study_bad_plot unit "extension must be .png or .svg"
  tune --study ${studies}/oracle_small.json --plot out.jpg)
# A model without the study's requirement metric, one made for another plant.
flextune_add_cli_failure_test(study_model_lacks_metric unit
  "model.json has no output 'overshoot_percent' \\(it predicts criterion\\)"
  tune --study ${studies}/requirement_surrogate.json --model ${test_model})
flextune_add_cli_failure_test(study_model_other_plant unit
  "model.json was trained for plant EI = 6.3, this run uses EI = 5 \\(use --allow-model-mismatch"
  tune --study ${studies}/other_plant_surrogate.json --model ${test_model})
flextune_add_cli_test(study_model_mismatch_allowed unit
  "note: .*model.json was trained for plant EI = 6.3, this run uses EI = 5; used anyway"
  tune --study ${studies}/other_plant_surrogate.json --model ${test_model} --allow-model-mismatch)
list(APPEND study_tests study_unknown_key study_unknown_metric study_inverted_bounds
  study_zero_weight study_no_tuned_gain study_gain_beyond_cap study_zero_step study_wrong_type
  study_robust study_robust_oracle study_malformed study_missing_file study_with_kp study_with_strategy
  study_model_with_oracle study_bad_plot study_model_lacks_metric study_model_other_plant
  study_model_mismatch_allowed)

# --- The study command.
flextune_add_cli_failure_test(study_no_action unit "study: give --template, --keys or --check FILE"
  study)
flextune_add_cli_success_test(study_keys unit "requirements +\\{metric: upper bound >= 0\\}"
  study --keys)
flextune_add_cli_success_test(study_check unit
  "tuned: kvc \\[0, 1000000\\]\nfixed: kp 600 kd 400\n.*strategy: oracle, oracle budget 8 \\(polish 3\\)"
  study --check ${studies}/oracle_small.json)
flextune_add_cli_success_test(study_check_robust unit
  "robust: worst-case over payload_kg \\[0.25, 0.5\\]; 4 samples \\(grid\\); requirements and settling at every sample"
  study --check ${studies}/robust_oracle.json)
flextune_add_cli_failure_test(study_check_refused unit "unknown key 'gian'"
  study --check ${studies}/unknown_key.json)
# A key given twice in one object: nlohmann keeps the last; the reader refuses the file.
flextune_add_cli_failure_test(study_duplicate_key unit
  "duplicate_key.json: key 'kvc' appears twice in one object"
  study --check ${studies}/duplicate_key.json)
list(APPEND study_tests study_duplicate_key)
# A study the default surrogate cannot serve (Kvc beyond 1e7): --check says so without
# refusing the file (a model of one's own may cover it); tune refuses it before building
# any data set, the message starting with the file.
flextune_add_cli_success_test(study_check_beyond_default_surrogate unit
  "default surrogate \\(without --model\\): not available: kvc = 1000000000: the default surrogate covers Kvc <= 10000000"
  study --check ${studies}/beyond_default_surrogate.json)
flextune_add_cli_failure_test(study_beyond_default_surrogate unit
  "beyond_default_surrogate.json: kvc = 1000000000: the default surrogate covers Kvc <= 10000000"
  tune --study ${studies}/beyond_default_surrogate.json)
set_tests_properties(study_beyond_default_surrogate PROPERTIES
  ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_CURRENT_BINARY_DIR}/beyond-default-cache")
list(APPEND study_tests study_no_action study_keys study_check study_check_robust study_check_refused
  study_check_beyond_default_surrogate study_beyond_default_surrogate)

# --- Runs.
# The template, as printed, tunes and meets its requirements.
flextune_add_study_test(study_template_round_trip integration TEMPLATE 0
  "\"feasible\":true.*\"requirements\":\\{\"overshoot_percent\":\\{[^}]*\"holds\":true[^}]*\\},\"peak_abs_command_V\":\\{[^}]*\"holds\":true[^}]*\\},\"settling_time_s\":\\{[^}]*\"holds\":true[^}]*\\}\\}.*\"strategy\":\"oracle\""
  ARGS --json)
# No gain settles in 0.1 s: exit 3, the least-violating design printed, the requirement named.
flextune_add_cli_failure_test_code(study_infeasible integration 3
  "NOT FEASIBLE: VIOLATES settling_time_s\ngains:\n  kvc = .*not feasible: requirements violated: settling_time_s [0-9.]+ > 0.1"
  tune --study ${studies}/infeasible.json)
flextune_add_cli_failure_test_code(study_infeasible_json integration 3
  "\"feasible\":false.*\"settling_time_s\":\\{\"bound\":0.1,\"holds\":false"
  tune --study ${studies}/infeasible.json --json)
list(APPEND study_tests study_infeasible study_infeasible_json)

# The shipped examples (examples/studies), each through tune --study. The chapter's
# one-gain problem on the default surrogate, shared with the other tests that build it.
flextune_add_study_test(study_example_chapter_kvc integration ${example_studies}/chapter_kvc.json 0
  "FEASIBLE: stable and settled\ngains:\n  kvc = (1[5-9]|2[0-9])[0-9][0-9][0-9][0-9](\\.[0-9]+)?\nobjective: oracle 0\\.000249")
set_tests_properties(study_example_chapter_kvc PROPERTIES
  ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache" RESOURCE_LOCK default_surrogate)
# Three gains under settling-time, overshoot and peak-|u| bounds that the default gains
# violate (2.62 s, 251 V); the settling time is the active one at the answer.
flextune_add_study_test(study_example_three_gains integration ${example_studies}/three_gains.json 0
  "FEASIBLE: every requirement holds.*overshoot_percent +1 +[0-9.e-]+ +- +[0-9.e-]+ +holds\n  peak_abs_command_V +62 .* holds\n  settling_time_s +2 .* holds"
  SET "strategy=\"oracle\""
  ARGS --plot ${CMAKE_CURRENT_BINARY_DIR}/three_gains.png)
# Saturated at 100 V, as shipped: surrogate-then-oracle on the default surrogate the study
# asks for (its settling-time and overshoot outputs, trained with the 100 V limit; built
# once in the tests' cache, about 7 s). The plot (SVG, to read its labels) draws u_max and
# the bounds.
flextune_add_study_test(study_example_saturated integration ${example_studies}/saturated.json 0
  "FEASIBLE: every requirement holds.*settling_time_s +2 +[0-9.]+ +[0-9.]+ .*holds.*metrics at the answer.*peak_abs_command_V +100\n.*\\(surrogate-then-oracle\\)\nstages: surrogate direct-l 2000 \\(budget\\) > surrogate cobyla "
  ARGS --plot ${CMAKE_CURRENT_BINARY_DIR}/saturated.svg)
set_tests_properties(study_example_saturated PROPERTIES
  ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache" RESOURCE_LOCK default_surrogate)
# Robust over the payload, worst case: the end 0.5 kg holds it, so the robust Kvc is the
# nominal optimum at 0.5 kg (the oracle strategy's 2.66e5 there; J 1.7307e-4), and the
# reported worst case is J there; the nominal gains (tuned at 0.4 kg) are worse there.
flextune_add_study_test(study_example_robust_payload integration ${example_studies}/robust_payload.json 0
  "FEASIBLE: stable and settled\ngains:\n  kvc = 2[56][0-9][0-9][0-9][0-9].*robust objective \\(worst-case\\) over 10 points of the set: oracle 0\\.00017[23][0-9]*.*worst point found: payload_kg 0\\.5: J 0\\.00017[23]")
set_tests_properties(study_example_robust_payload PROPERTIES
  ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache" RESOURCE_LOCK default_surrogate)
list(APPEND study_tests study_example_robust_payload)
flextune_add_plot_check(study_example_three_gains ${CMAKE_CURRENT_BINARY_DIR}/three_gains.png
  1000 1400 "" 0)
flextune_add_plot_check(study_example_saturated ${CMAKE_CURRENT_BINARY_DIR}/saturated.svg
  1000 1400
  "tuned: Kp ...|untuned: Kp 600, Kd 400, Kvc 0|theta_ref|±2 % settling band|overshoot bound 2 %|settling-time bound 2 s|u_max 100 V|joint angle theta (deg)|joint angle near theta_ref (deg)|tip deflection delta (mm)|command u (V)|mpid tuned to requirements (surrogate-then-oracle): theta_ref 24 deg, Mt 0.5 kg"
  10001)

foreach(t IN LISTS study_tests)
  set_property(TEST ${t} APPEND PROPERTY LABELS study)
endforeach()
