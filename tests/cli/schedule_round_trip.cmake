# flextune schedule, built then read back through --evaluate (issue 10):
#   1. build a 2 x 2 schedule of ${STUDY} (--out, --csv, --json); exit 0, 4 feasible points;
#   2. --evaluate at each grid point prints exactly that point's gains from the file;
#   3. --evaluate outside the grid: exit 2, the variable, value and range named;
#   4. a copy with point 0 marked infeasible: --evaluate there exits 3 naming it, at the
#      opposite corner (weight zero for point 0) it answers;
#   5. a copy with a damaged gain: refused, exit 2, key, value and rule named.
# Usage: cmake -DCLI=… -DSTUDY=… -DWORKDIR=… -P schedule_round_trip.cmake
set(file "${WORKDIR}/schedule_round_trip.json")
set(csv "${WORKDIR}/schedule_round_trip.csv")
file(REMOVE "${file}" "${csv}")

include(${CMAKE_CURRENT_LIST_DIR}/../timeout_scale.cmake)
flextune_scaled_timeout(timeout_s 200)

function(run expected_code)
  execute_process(COMMAND ${CLI} schedule ${ARGN} WORKING_DIRECTORY ${WORKDIR}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT ${timeout_s})
  message("schedule ${ARGN}\n  exit ${rc}\n  stdout: ${out}  stderr: ${err}")
  if(NOT rc EQUAL expected_code)
    message(FATAL_ERROR "expected exit code ${expected_code}, got ${rc}")
  endif()
  set(out "${out}" PARENT_SCOPE)
  set(err "${err}" PARENT_SCOPE)
endfunction()

run(0 --study "${STUDY}" --grid theta_ref_deg=10:20:10 payload_kg=0.3:0.4:0.1
    --out "${file}" --csv "${csv}" --json)
if(NOT out MATCHES "\"feasible_points\":4,.*\"points\":4,")
  message(FATAL_ERROR "the build's JSON does not report 4 feasible points of 4")
endif()
file(STRINGS "${csv}" csv_lines)
list(LENGTH csv_lines csv_count)
list(GET csv_lines 0 csv_header)
if(NOT csv_count EQUAL 5 OR NOT csv_header MATCHES "^theta_ref_deg,payload_kg,kp,kd,kvc,objective_oracle,")
  message(FATAL_ERROR "the CSV has ${csv_count} lines, header '${csv_header}'")
endif()

file(READ "${file}" schedule)
foreach(k RANGE 3)
  string(JSON theta GET "${schedule}" points ${k} theta_ref_deg)
  string(JSON payload GET "${schedule}" points ${k} payload_kg)
  run(0 --evaluate "${file}" --theta-ref-deg ${theta} --payload-kg ${payload} --json)
  foreach(gain kp kd kvc)
    string(JSON want GET "${schedule}" points ${k} gains ${gain})
    string(JSON got GET "${out}" gains ${gain})
    if(NOT got STREQUAL want)
      message(FATAL_ERROR "point ${k} (${theta}, ${payload}): ${gain} ${got}, the file has ${want}")
    endif()
  endforeach()
  string(JSON corners LENGTH "${out}" corners)
  if(NOT corners EQUAL 1)
    message(FATAL_ERROR "a grid point's gains come from ${corners} corners, not 1")
  endif()
endforeach()

run(2 --evaluate "${file}" --theta-ref-deg 21 --payload-kg 0.35)
if(NOT err MATCHES "schedule_round_trip.json: theta_ref_deg = 21 is outside the schedule's grid \\[10, 20\\]")
  message(FATAL_ERROR "outside the grid: not the expected refusal")
endif()

set(infeasible_file "${WORKDIR}/schedule_round_trip_infeasible.json")
string(JSON copy SET "${schedule}" points 0 feasible false)
string(JSON copy SET "${copy}" feasible_points 3)
file(WRITE "${infeasible_file}" "${copy}")
string(JSON theta GET "${schedule}" points 0 theta_ref_deg)
string(JSON payload GET "${schedule}" points 0 payload_kg)
run(3 --evaluate "${infeasible_file}" --theta-ref-deg 12 --payload-kg 0.32)
if(NOT err MATCHES "the grid point theta_ref_deg 10, payload_kg 0.3 .*was not feasible")
  message(FATAL_ERROR "an infeasible corner: not named")
endif()
run(0 --evaluate "${infeasible_file}" --theta-ref-deg 20 --payload-kg 0.4 --json)

set(damaged_file "${WORKDIR}/schedule_round_trip_damaged.json")
string(JSON copy SET "${schedule}" points 1 gains kvc "\"lots\"")
file(WRITE "${damaged_file}" "${copy}")
run(2 --evaluate "${damaged_file}" --theta-ref-deg 15 --payload-kg 0.35)
if(NOT err MATCHES "schedule_round_trip_damaged.json: points\\[1\\]\\.gains\\.kvc = \"lots\": must be a number")
  message(FATAL_ERROR "a damaged file: not the expected refusal")
endif()
