# flextune schedule (issue 10): the round trip through --evaluate, the default surrogate's
# 5 x 6 schedule with its heat map, the grid in the study, and every refusal with its exit
# code and message. Labels: unit or integration, and schedule.
set(studies ${CMAKE_CURRENT_SOURCE_DIR}/data/studies)
set(schedule_dir ${CMAKE_CURRENT_BINARY_DIR})
set(schedule_tests "")

# Build (oracle strategy, a cheap budget: no network), then --evaluate at every grid point,
# outside, at an infeasible corner and on a damaged file (schedule_round_trip.cmake).
add_test(NAME cli_schedule_round_trip
  COMMAND ${CMAKE_COMMAND} -DCLI=${FLEXTUNE_CLI} -DSTUDY=${studies}/oracle_small.json
          -DWORKDIR=${schedule_dir} -P ${CMAKE_CURRENT_SOURCE_DIR}/schedule_round_trip.cmake)
set_tests_properties(cli_schedule_round_trip PROPERTIES LABELS integration TIMEOUT 300)
list(APPEND schedule_tests cli_schedule_round_trip)

# The issue's grid on the default surrogate (shared with the tune tests' cache): all 30 points
# feasible, and the heat map opened.
flextune_add_cli_test(cli_schedule_default integration
  "\"feasible_points\":30,.*\"points\":30,.*\"strategy\":\"surrogate-then-oracle\""
  schedule --study ${CMAKE_CURRENT_SOURCE_DIR}/data/schedule_default.json
  --grid theta_ref_deg=5:25:5 payload_kg=0.25:0.5:0.05
  --out ${schedule_dir}/schedule_default.json --plot ${schedule_dir}/schedule_map.svg --json)
set_tests_properties(cli_schedule_default PROPERTIES
  ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache" RESOURCE_LOCK default_surrogate)
flextune_add_plot_check(cli_schedule_default ${schedule_dir}/schedule_map.svg 1400 600
  "tuned Kvc (V s/m^2)|objective on the oracle (log scale)|theta_ref (deg)|payload Mt (kg)|gain schedule (surrogate-then-oracle): theta_ref_deg 5:25:5 x payload_kg 0.25:0.5:0.05, 30 of 30 points feasible"
  0)
list(APPEND schedule_tests cli_schedule_default)

# The grid in the study file: used as it is; with --grid beside it, refused.
flextune_add_cli_test(cli_schedule_study_key integration
  "\"feasible_points\":2,.*\"grid\":\\{\"payload_kg\":\"0.3:0.3:0.1\",\"theta_ref_deg\":\"10:20:10\"\\}"
  schedule --study ${studies}/schedule_key.json --out ${schedule_dir}/schedule_key.json --json)
flextune_add_cli_failure_test(cli_schedule_grid_beside_key unit
  "--grid: not with a study that gives its grid \\(.*schedule_key.json: 'schedule'\\)"
  schedule --study ${studies}/schedule_key.json --grid theta_ref_deg=5:25:5 payload_kg=0.3:0.4:0.1
  --out ${schedule_dir}/unused.json)
flextune_add_cli_failure_test(cli_schedule_key_incomplete unit
  "schedule_key_incomplete.json: schedule: missing 'payload_kg'"
  schedule --study ${studies}/schedule_key_incomplete.json --out ${schedule_dir}/unused.json)
# The study reader checks the key itself (study --check, tune --study refuse it too).
flextune_add_cli_failure_test(cli_schedule_key_check unit
  "schedule_key_incomplete.json: schedule: missing 'payload_kg' \\(a schedule's grid gives both axes"
  study --check ${studies}/schedule_key_incomplete.json)
# tune --study tunes the study's task and leaves the schedule key to `schedule`.
flextune_add_cli_test(cli_schedule_key_tune integration "\"feasible\":true"
  tune --study ${studies}/schedule_key.json --json)
list(APPEND schedule_tests cli_schedule_study_key cli_schedule_grid_beside_key
  cli_schedule_key_incomplete cli_schedule_key_check cli_schedule_key_tune)

# Grid points that cannot meet the requirement: the schedule is written, exit 3.
flextune_add_cli_failure_test_code(cli_schedule_infeasible_points integration 3
  "NOT FEASIBLE at theta_ref_deg 10, payload_kg 0.4: requirements violated settling_time_s.*2 of 2 grid points not feasible \\(kept, marked\\)"
  schedule --study ${studies}/infeasible.json --grid theta_ref_deg=10:20:10 payload_kg=0.4:0.4:0.1
  --out ${schedule_dir}/schedule_infeasible.json --plot ${schedule_dir}/schedule_infeasible.svg)
# Its heat map is drawn all the same, the points crossed out (said in the title).
flextune_add_plot_check(cli_schedule_infeasible_points ${schedule_dir}/schedule_infeasible.svg
  1400 600 "gain schedule (oracle): theta_ref_deg 10:20:10 x payload_kg 0.4:0.4:0.1, 0 of 2 points feasible (x: not feasible)"
  0)
list(APPEND schedule_tests cli_schedule_infeasible_points)

# Refused: exit 2 (1 for an output that cannot be written), before any work.
set(S ${studies}/oracle_small.json)
set(G theta_ref_deg=10:20:10 payload_kg=0.3:0.4:0.1)
set(O ${schedule_dir}/unused.json)
flextune_add_cli_failure_test(cli_schedule_no_grid unit
  "a schedule needs a grid: --grid theta_ref_deg=start:stop:step payload_kg=start:stop:step, or the study's 'schedule' key"
  schedule --study ${S} --out ${O})
flextune_add_cli_failure_test(cli_schedule_zero_step unit
  "--grid theta_ref_deg = 5:25:0: the step must be > 0"
  schedule --study ${S} --grid theta_ref_deg=5:25:0 payload_kg=0.3:0.4:0.1 --out ${O})
flextune_add_cli_failure_test(cli_schedule_not_whole_steps unit
  "--grid payload_kg = 0.3:0.45:0.1: the stop must be the start plus a whole number of steps"
  schedule --study ${S} --grid theta_ref_deg=5:25:5 payload_kg=0.3:0.45:0.1 --out ${O})
flextune_add_cli_failure_test(cli_schedule_one_axis unit "--grid: give both axes.*\\(missing payload_kg\\)"
  schedule --study ${S} --grid theta_ref_deg=5:25:5 --out ${O})
flextune_add_cli_failure_test(cli_schedule_missing_out unit
  "--out: the schedule file to write is required" schedule --study ${S} --grid ${G})
flextune_add_cli_failure_test(cli_schedule_model_with_oracle unit
  "--model: the study's oracle strategy uses the simulator only, no model"
  schedule --study ${S} --grid ${G} --out ${O}
  --model ${PROJECT_SOURCE_DIR}/tests/surrogate/data/model.json)
flextune_add_cli_failure_test(cli_schedule_grid_outside_model unit
  "the schedule's grid theta_ref_deg = 5:30:5 reaches outside the surrogate's domain \\[5, 25\\]"
  schedule --study ${CMAKE_CURRENT_SOURCE_DIR}/data/schedule_default.json --grid theta_ref_deg=5:30:5 payload_kg=0.3:0.4:0.1
  --out ${O} --model ${PROJECT_SOURCE_DIR}/tests/surrogate/data/model.json)
flextune_add_cli_failure_test(cli_schedule_theta_without_evaluate unit
  "--theta-ref-deg: only with --evaluate" schedule --study ${S} --grid ${G} --out ${O} --theta-ref-deg 17)
flextune_add_cli_failure_test(cli_schedule_evaluate_with_out unit
  "--out: not with --evaluate" schedule --evaluate ${O} --out ${O} --theta-ref-deg 17 --payload-kg 0.3)
flextune_add_cli_failure_test(cli_schedule_evaluate_without_payload unit
  "--evaluate needs --payload-kg" schedule --evaluate ${O} --theta-ref-deg 17)
flextune_add_cli_failure_test(cli_schedule_evaluate_a_study unit
  "oracle_small.json: format = missing: not a schedule file"
  schedule --evaluate ${S} --theta-ref-deg 17 --payload-kg 0.3)
flextune_add_cli_failure_test_code(cli_schedule_unwritable_out unit 1
  "--out: cannot write /nonexistent-folder/s.json: folder /nonexistent-folder does not exist"
  schedule --study ${S} --grid ${G} --out /nonexistent-folder/s.json)
flextune_add_cli_failure_test(cli_schedule_no_mode unit "schedule: give --study s.json --out"
  schedule --json)
list(APPEND schedule_tests cli_schedule_no_grid cli_schedule_zero_step
  cli_schedule_not_whole_steps cli_schedule_one_axis cli_schedule_missing_out
  cli_schedule_model_with_oracle cli_schedule_grid_outside_model
  cli_schedule_theta_without_evaluate cli_schedule_evaluate_with_out
  cli_schedule_evaluate_without_payload cli_schedule_evaluate_a_study
  cli_schedule_unwritable_out cli_schedule_no_mode)
foreach(t IN LISTS schedule_tests)
  set_property(TEST ${t} APPEND PROPERTY LABELS schedule)
endforeach()
