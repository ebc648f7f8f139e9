# Every test runs with the evaluation archive off (FLEXTUNE_ARCHIVE=off, docs/archive.md):
# without it, the commands would share one archive in the cache folder, and a test's
# figures (oracle runs, archive hits) would depend on which tests ran before it. A test
# of the archive names its own file with --archive, which the variable does not override.
#
# Sanitizers slow the code 4-5 times (study_example_saturated: 23 s in Release, 106 s
# under ASan/UBSan alone on the 2-core VM, over 250 s beside other tests in CI), so a
# sanitizer build stretches every test's timeout by FLEXTUNE_TEST_TIMEOUT_SCALE, and the
# test scripts' inner timeouts with it (timeout_scale.cmake reads the factor from the
# environment): the timeouts are there to catch hangs, not slowness.
#
# Both are applied at the end of each test folder's processing (deferred), so that a
# test's own ENVIRONMENT and TIMEOUT, set after it was added, are seen and kept.
if(FLEXTUNE_SANITIZE)
  set(default_timeout_scale 4)
else()
  set(default_timeout_scale 1)
endif()
set(FLEXTUNE_TEST_TIMEOUT_SCALE ${default_timeout_scale} CACHE STRING
  "factor on every test's timeout (default 4 with FLEXTUNE_SANITIZE, else 1)")
if(NOT FLEXTUNE_TEST_TIMEOUT_SCALE MATCHES "^[1-9][0-9]*$")
  message(FATAL_ERROR "FLEXTUNE_TEST_TIMEOUT_SCALE=${FLEXTUNE_TEST_TIMEOUT_SCALE}: "
    "a positive whole number is required")
endif()
function(flextune_finish_test_folder)
  get_property(tests DIRECTORY PROPERTY TESTS)
  foreach(t IN LISTS tests)
    set_property(TEST ${t} APPEND PROPERTY ENVIRONMENT "FLEXTUNE_ARCHIVE=off"
      "FLEXTUNE_TEST_TIMEOUT_SCALE=${FLEXTUNE_TEST_TIMEOUT_SCALE}")
    get_property(timeout_s TEST ${t} PROPERTY TIMEOUT)
    if(timeout_s)
      math(EXPR timeout_s "${timeout_s} * ${FLEXTUNE_TEST_TIMEOUT_SCALE}")
      set_property(TEST ${t} PROPERTY TIMEOUT ${timeout_s})
    endif()
  endforeach()
endfunction()
macro(flextune_schedule_folder_finish)
  get_property(scheduled DIRECTORY PROPERTY flextune_test_folder_finish_scheduled)
  if(NOT scheduled)
    set_property(DIRECTORY PROPERTY flextune_test_folder_finish_scheduled TRUE)
    cmake_language(DEFER CALL flextune_finish_test_folder)
  endif()
endmacro()

# Plain test executables (no framework): each returns non-zero when a CHECK fails.
# flextune_add_test(<name> <label> <source>...) builds tests/<module>/<source> and
# registers it with ctest under that label (unit or integration).
function(flextune_add_test name label)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE flextune::flextune)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS ${label} TIMEOUT 300)
  flextune_schedule_folder_finish()
endfunction()

# flextune_add_cli_test(<name> <label> <regex> <args>...): runs the CLI; passes when
# its output matches <regex> (also for failing commands: the message is what counts).
set(FLEXTUNE_CLI $<TARGET_FILE:flextune_cli>)
function(flextune_add_cli_test name label regex)
  add_test(NAME ${name} COMMAND ${FLEXTUNE_CLI} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS ${label} TIMEOUT 300
    PASS_REGULAR_EXPRESSION "${regex}")
  flextune_schedule_folder_finish()
endfunction()
# Same, and additionally requires a non-zero exit (ctest cannot combine WILL_FAIL with a
# regex, so a small wrapper checks both).
function(flextune_add_cli_failure_test_code name label code regex)
  # The arguments travel as one '|'-joined string (a ';' list would be split by add_test).
  string(JOIN "|" joined_args ${ARGN})
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -DCLI=${FLEXTUNE_CLI} "-DARGS=${joined_args}" "-DREGEX=${regex}"
            -DEXIT_CODE=${code} -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}
            -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake)
  set_tests_properties(${name} PROPERTIES LABELS ${label} TIMEOUT 120)
  flextune_schedule_folder_finish()
endfunction()
# Bad input: exit code 2.
function(flextune_add_cli_failure_test name label regex)
  flextune_add_cli_failure_test_code(${name} ${label} 2 "${regex}" ${ARGN})
endfunction()

# flextune_add_plot_check(<writer test> <file> <width> <height> <texts> <min curve points>):
# opens the plot <writer test> writes and checks it is a plot of the data (see
# check_plot.cmake; <texts> '|'-separated, SVG only; <min curve points> 0 for none). The
# file is deleted first, so a plot left by an earlier run cannot pass for a new one.
function(flextune_add_plot_check writer file width height texts min_points)
  if(NOT IS_ABSOLUTE "${file}")
    set(file "${CMAKE_CURRENT_BINARY_DIR}/${file}")
  endif()
  add_test(NAME ${writer}_plot_clean COMMAND ${CMAKE_COMMAND} -E rm -f "${file}")
  set_tests_properties(${writer}_plot_clean PROPERTIES LABELS integration
    FIXTURES_SETUP ${writer}_plot_clean)
  set_property(TEST ${writer} APPEND PROPERTY FIXTURES_REQUIRED ${writer}_plot_clean)
  set_property(TEST ${writer} APPEND PROPERTY FIXTURES_SETUP ${writer}_plot)
  add_test(NAME ${writer}_plot_file
    COMMAND ${CMAKE_COMMAND} "-DFILE=${file}" -DWIDTH=${width} -DHEIGHT=${height}
            "-DTEXTS=${texts}" -DMIN_CURVE_POINTS=${min_points}
            -P ${PROJECT_SOURCE_DIR}/tests/check_plot.cmake)
  set_tests_properties(${writer}_plot_file PROPERTIES LABELS integration TIMEOUT 60
    FIXTURES_REQUIRED ${writer}_plot)
endfunction()

# Every tests/<module>/ with a CMakeLists.txt; FLEXTUNE_SKIP_TEST_DIRS (a list of folder
# names) leaves some out, for working on one module while another is mid-change.
set(FLEXTUNE_SKIP_TEST_DIRS "" CACHE STRING "test folders to leave out")
file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir IN LISTS test_dirs)
  get_filename_component(dir_name ${dir} NAME)
  if(dir_name IN_LIST FLEXTUNE_SKIP_TEST_DIRS)
    continue()
  endif()
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
