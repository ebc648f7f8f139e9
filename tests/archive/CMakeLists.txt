# The evaluation archive (lib/flextune/archive, docs/archive.md).
set(work ${CMAKE_CURRENT_BINARY_DIR})
set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)

flextune_add_test(test_archive unit test_archive.cpp)
set_property(TEST test_archive APPEND PROPERTY LABELS archive)

# Helpers of the scripts below (not tests themselves).
add_executable(archive_tool archive_tool.cpp)
add_executable(kill_when_archived kill_when_archived.cpp)
foreach(t archive_tool kill_when_archived)
  target_compile_options(${t} PRIVATE -Wall -Wextra)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${t} PRIVATE flextune::flextune)
endforeach()

# flextune_add_archive_script(<name> <script> [-Dvar=value...]): a CMake -P script here.
function(flextune_add_archive_script name script)
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:archive_tool>
            -DKILLER=$<TARGET_FILE:kill_when_archived> -DCLI=${FLEXTUNE_CLI} -DWORK=${work}
            ${ARGN} -P ${CMAKE_CURRENT_SOURCE_DIR}/${script})
  set_tests_properties(${name} PROPERTIES LABELS "integration;archive" TIMEOUT 300)
  flextune_schedule_folder_finish()
endfunction()
flextune_add_archive_script(archive_round_trip archive_round_trip.cmake)
flextune_add_archive_script(archive_concurrent archive_concurrent.cmake)
flextune_add_archive_script(archive_cli archive_cli.cmake)
flextune_add_archive_script(archive_kill_resume archive_kill_resume.cmake)
flextune_add_archive_script(archive_kill_resume_learn archive_kill_resume.cmake -DSTRATEGY=learn)

# Bad input to `flextune archive`: exit code 2, naming the option, the value and the rule.
flextune_add_cli_failure_test(archive_unknown_action unit
  "archive: unknown action 'purge' \\(actions: list, export, compact, clear\\)" archive purge)
flextune_add_cli_failure_test(archive_export_needs_out unit
  "archive export: --out file.csv is required" archive export --archive ${work}/none.ftarc)
flextune_add_cli_failure_test(archive_out_not_export unit
  "--out applies to 'archive export' only" archive list --out ${work}/x.csv)
flextune_add_cli_failure_test(archive_export_missing unit
  "--archive: no archive at .*missing.ftarc \\(nothing to export\\)"
  archive export --archive ${work}/missing.ftarc --out ${work}/never.csv)
flextune_add_cli_failure_test(archive_not_an_archive unit
  "--archive: .*not_an_archive.json is not a flextune archive"
  archive list --archive ${data}/not_an_archive.json)
flextune_add_cli_failure_test(archive_tune_not_an_archive unit
  "--archive: .*not_an_archive.json is not a flextune archive"
  tune --strategy oracle --archive ${data}/not_an_archive.json)
flextune_add_cli_failure_test(archive_both_options unit "--archive excludes --no-archive"
  tune --strategy oracle --archive ${work}/x.ftarc --no-archive)
flextune_add_cli_test(archive_list_missing unit
  "archive: .*nothing_here.ftarc \\(no such file yet\\)\nrecords: 0"
  archive list --archive ${work}/nothing_here.ftarc)
flextune_add_cli_test(archive_compact_missing unit
  "archive .*nothing_here.ftarc: nothing to compact \\(no such file\\)"
  archive compact --archive ${work}/nothing_here.ftarc)
# A mistyped folder is told apart from a file not made yet (a new user's review).
flextune_add_cli_test(archive_list_missing_folder unit
  "archive: .*no_such_folder/a.ftarc \\(no such file, and its folder does not exist: no command can create it there\\)\nrecords: 0"
  archive list --archive ${work}/no_such_folder/a.ftarc)
# A path from FLEXTUNE_ARCHIVE is named as that, not as an --archive the user never gave
# (ENVIRONMENT_MODIFICATION comes after the suite's FLEXTUNE_ARCHIVE=off).
flextune_add_cli_failure_test(archive_env_not_an_archive unit
  "error: FLEXTUNE_ARCHIVE: .*not_an_archive.json is not a flextune archive" archive list)
set_tests_properties(archive_env_not_an_archive PROPERTIES
  ENVIRONMENT_MODIFICATION "FLEXTUNE_ARCHIVE=set:${data}/not_an_archive.json")
foreach(t archive_unknown_action archive_export_needs_out archive_out_not_export
    archive_export_missing archive_not_an_archive archive_tune_not_an_archive
    archive_both_options archive_list_missing archive_list_missing_folder
    archive_compact_missing archive_env_not_an_archive)
  set_property(TEST ${t} APPEND PROPERTY LABELS archive)
endforeach()
# A folder is not an archive (bad input, 2); an archive in a folder that does not exist
# cannot be created (the machine's refusal, 1).
flextune_add_cli_failure_test(archive_is_a_folder unit
  "--archive: .*/data is not a flextune archive \\(not a regular file\\)"
  tune --strategy oracle --archive ${data})
flextune_add_cli_failure_test_code(archive_missing_folder unit 1
  "--archive: cannot create the archive /nonexistent-folder/a.ftarc: folder /nonexistent-folder does not exist"
  tune --strategy oracle --archive /nonexistent-folder/a.ftarc)
set_property(TEST archive_is_a_folder archive_missing_folder APPEND PROPERTY LABELS archive)
# An output is never written over the archive: refused before any work (exit 2), naming
# both options (the archive would otherwise lose every run it holds).
flextune_add_cli_failure_test(archive_not_an_output_schedule unit
  "--out .*same.ftarc is the same file as --archive .*same.ftarc: an output must not overwrite an input"
  schedule --study ${PROJECT_SOURCE_DIR}/tests/cli/data/studies/schedule_key.json
  --out ${work}/same.ftarc --archive ${work}/same.ftarc)
flextune_add_cli_failure_test(archive_not_an_output_tune unit
  "--plot .*same.svg is the same file as --archive .*same.svg: an output must not overwrite an input"
  tune --strategy oracle --plot ${work}/same.svg --archive ${work}/same.svg)
# Nor over its lock file: two writers would then lock different files.
flextune_add_cli_failure_test(archive_lock_not_an_output unit
  "--csv .*lk.ftarc.lock is the same file as --archive's lock file .*lk.ftarc.lock"
  schedule --study ${PROJECT_SOURCE_DIR}/tests/cli/data/studies/schedule_key.json
  --out ${work}/lk_schedule.json --csv ${work}/lk.ftarc.lock --archive ${work}/lk.ftarc)
# The export too (hostile review: `archive export --out a.ftarc.lock` replaced the lock).
flextune_add_cli_failure_test(archive_export_not_over_lock unit
  "--out .*lk_export.ftarc.lock is the same file as --archive's lock file .*lk_export.ftarc.lock"
  archive export --archive ${work}/lk_export.ftarc --out ${work}/lk_export.ftarc.lock)
