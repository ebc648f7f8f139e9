# A record written by one process is read by the next, exactly (archive_tool check: every
# result bit for bit; a key one bit away in a gain or a plant parameter misses).
#   cmake -DTOOL=archive_tool -DWORK=dir -P archive_round_trip.cmake
set(STEP_TIMEOUT_S 240)
include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)
set(a ${WORK}/round_trip.ftarc)
file(REMOVE ${a})
run(${TOOL} write ${a} 300 1)
run(${TOOL} check ${a} 300 1)
run(${TOOL} count ${a} 300)
