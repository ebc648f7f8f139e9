# flextune_scaled_timeout(<var> <seconds>): <seconds> times the build's test-time scale
# (the environment's FLEXTUNE_TEST_TIMEOUT_SCALE, which tests/CMakeLists.txt gives every
# test; 1 when absent), for the inner execute_process timeouts of the -P test scripts, so
# that they stretch with ctest's own TIMEOUT in a sanitizer build.
function(flextune_scaled_timeout var seconds)
  set(scale "$ENV{FLEXTUNE_TEST_TIMEOUT_SCALE}")
  if(NOT scale MATCHES "^[1-9][0-9]*$")
    set(scale 1)
  endif()
  math(EXPR scaled "${seconds} * ${scale}")
  set(${var} ${scaled} PARENT_SCOPE)
endfunction()
