# The oracle's command line, tested through ctest alone (GeographicLib style).
set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)

flextune_add_cli_test(cli_simulate_json integration
  "\"criterion\":0\\.0062430[0-9]*.*\"exact_frequencies_rad_s\":\\[9\\.9765"
  simulate --theta-ref-deg 24 --payload-kg 0.5 --kp 600 --kd 400 --kvc 0 --json)
flextune_add_cli_test(cli_simulate_list integration "Kvc = 800000 +criterion 0\\.00072316"
  simulate --kvc 0,2e5,8e5)
flextune_add_cli_test(cli_simulate_plant_file integration "\"modes\":3"
  simulate --plant ${data}/stiff_plant.json --json)
flextune_add_cli_test(cli_simulate_plot integration "criterion"
  simulate --kvc 0,2e5 --plot ${CMAKE_CURRENT_BINARY_DIR}/responses.svg
  --csv ${CMAKE_CURRENT_BINARY_DIR}/responses.csv)

# Bad input: a clear message and a non-zero exit.
flextune_add_cli_failure_test(cli_bad_nan_gain unit "--kvc: 'nan' is not a finite number"
  simulate --kvc nan)
flextune_add_cli_failure_test(cli_bad_negative_payload unit
  "--payload-kg: invalid arm parameter Mt \\(payload mass, kg\\) = -1: must be non-negative"
  simulate --payload-kg -1)
flextune_add_cli_failure_test(cli_bad_negative_rigidity unit
  "negative_plant.json: invalid arm parameter EI \\(flexural rigidity"
  simulate --plant ${data}/negative_plant.json)
flextune_add_cli_failure_test(cli_bad_modes_zero unit "--modes: invalid arm parameter N \\(retained modes\\) = 0"
  simulate --modes 0)
flextune_add_cli_failure_test(cli_bad_modes_nine unit "--modes: invalid arm parameter N \\(retained modes\\) = 9"
  simulate --modes 9)
flextune_add_cli_failure_test(cli_bad_law unit "--law: pid not in" simulate --law pid)
# The number of modes from the file and from --modes: refused, not the option's silently
# (stiff_plant.json says N 3; tune then tuned an N = 2 plant with exit 0).
flextune_add_cli_failure_test(cli_modes_and_plant_n unit
  "--modes 2 and .*stiff_plant.json's N both give the number of modes: give one"
  tune --strategy oracle --plant ${data}/stiff_plant.json --modes 2)
flextune_add_cli_failure_test(cli_bad_plant_json unit "malformed JSON"
  simulate --plant ${data}/malformed_plant.json)
flextune_add_cli_failure_test(cli_bad_plant_key unit "unknown plant parameter 'length'"
  simulate --plant ${data}/unknown_key_plant.json)
flextune_add_cli_failure_test(cli_missing_plant_file unit "cannot open"
  simulate --plant ${data}/does_not_exist.json)
flextune_add_cli_failure_test(cli_unknown_option unit "--frobnicate" simulate --frobnicate 3)
flextune_add_cli_failure_test(cli_bad_plot_extension unit "extension must be .png or .svg"
  simulate --plot out.jpg)
# An unstable gain is reported as such, with a non-zero exit.
flextune_add_cli_failure_test_code(cli_unstable_gain unit 3 "is unstable: diverged"
  simulate --kp -300 --kd 10)
# A file that cannot be written is exit code 1 (not the user's input, the machine's).
flextune_add_cli_failure_test_code(cli_unwritable_csv unit 1
  "--csv: cannot write /nonexistent-folder/out.csv: folder /nonexistent-folder does not exist"
  simulate --csv /nonexistent-folder/out.csv)
flextune_add_cli_failure_test(cli_bad_horizon unit "--t-final: '800' must be a finite number > 0 and <= 700 s"
  simulate --t-final 800)
include(trust_inputs.cmake)

# simulate's --integrator, --rtol, --u-max and --csv act as they say (a test program that
# runs the CLI and reads its JSON and CSV itself).
flextune_add_test(test_cli_outputs integration test_cli_outputs.cpp)
target_compile_definitions(test_cli_outputs PRIVATE FLEXTUNE_CLI="$<TARGET_FILE:flextune_cli>")
add_dependencies(test_cli_outputs flextune_cli)

# The plot cli_simulate_plot writes: both runs' labels, the reference line, the panels'
# axis labels and the title, and curves of the 10001 samples.
flextune_add_plot_check(cli_simulate_plot ${CMAKE_CURRENT_BINARY_DIR}/responses.svg 1000 1100
  "Kvc = 0|Kvc = 200000|theta_ref|joint angle theta (deg)|tip position L*theta + delta (m)|tip deflection delta (mm)|mpid: theta_ref 24 deg, Mt 0.5 kg, Kp 600, Kd 400"
  10001)
include(trust_io.cmake)
include(trust_probe.cmake)
include(study.cmake)
include(schedule.cmake)
