# benchmarks/learn_loop --references FILE (cmake -DLOOP=<learn_loop> -DWORK=<dir> -P this):
# the first run on a seed sweeps each task's dense reference and appends it to FILE, one
# line a task; a second run reads them and prints the same figures (all but the timing
# line); a reference changed in FILE changes the regret printed, so it is read, not swept.
include(${CMAKE_CURRENT_LIST_DIR}/script_steps.cmake)
set(file ${WORK}/learn_loop_references.txt)
file(REMOVE ${file})
set(args --tasks 2 --seed 11 --threads 1 --references ${file})

run(${LOOP} ${args})
string(REGEX REPLACE "\n[^\n]*ms per task[^\n]*" "" first "${last_out}")
file(STRINGS ${file} lines)
list(LENGTH lines count)
expect_equal("reference lines after the first run" ${count} 2)

run(${LOOP} ${args})
string(REGEX REPLACE "\n[^\n]*ms per task[^\n]*" "" second "${last_out}")
expect_equal("the second run's figures" "${second}" "${first}")
file(STRINGS ${file} lines)
list(LENGTH lines count)
expect_equal("reference lines after the second run" ${count} 2)

# Task 0's C* set to 1e300 (a line is: seed, task, θref, Mt, Kp, Kd, C*, Kvc*; CMake's
# regular expressions have no {n}): its regret
# is then −100 %, which no sweep gives.
list(GET lines 0 first_line)
list(GET lines 1 second_line)
string(REGEX REPLACE "^([^ ]+ [^ ]+ [^ ]+ [^ ]+ [^ ]+ [^ ]+ )[^ ]+" "\\11e300" changed_line "${first_line}")
file(WRITE ${file} "${changed_line}\n${second_line}\n")
run(${LOOP} ${args})
if(NOT last_out MATCHES "task  0[^\n]*regret -100\\.000 %")
  message(FATAL_ERROR "task 0's reference was not read from ${file}:\n${last_out}")
endif()

# The same line with task 0's Kp changed is another task's: swept again, not read.
string(REGEX REPLACE "^([^ ]+ [^ ]+ [^ ]+ [^ ]+ )[^ ]+" "\\1123.5" other_task_line "${changed_line}")
file(WRITE ${file} "${other_task_line}\n${second_line}\n")
run(${LOOP} ${args})
if(last_out MATCHES "regret -100\\.000 %")
  message(FATAL_ERROR "a reference made for another task was used:\n${last_out}")
endif()
file(STRINGS ${file} lines)
list(LENGTH lines count)
expect_equal("reference lines after a line for another task" ${count} 3)
file(REMOVE ${file})
