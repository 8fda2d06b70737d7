#!/usr/bin/env bash
# The tests of the README's test command (make test), in three parts; arguments go to all:
# 1. the ROS-free tests (each package's cores, the repository checks) on two workers
#    (pytest-xdist), at nice 10 and beside part 2: they take the CPU the integration tests
#    leave while those wait for discovery, timers and answers, and take a tenth of it when
#    both want it (nice 10 against 0; not 19, which other low-priority work on the machine
#    would starve). Their output is printed when both parts are done;
# 2. the integration tests on two workers, a test file to a worker (its module fixtures,
#    such as a shared stack, stay in one process): each worker's session reserves a ROS
#    domain and a key file of its own, and these tests wait for events, so they only take
#    longer when other processes take CPU;
# 3. the integration tests marked serial, one after another, alone: their figures come from
#    realtime loops, which need the machine's cores.
# Exits non-zero if a part failed; a part that selects no test (exit 5) is no failure while
# another ran tests.
set -uo pipefail
workers="${PYTEST_WORKERS:-2}"
# Every pytest runs under setpriv --pdeathsig: it ends if this script dies, however it dies
# (its node processes end with it in turn).
pytest=(setpriv --pdeathsig TERM python -m pytest)
mkdir -p log
ros_free_log="log/ros_free_tests.txt"
nice -n 10 "${pytest[@]}" -m "not integration and not soak" -n "$workers" "$@" \
  >"$ros_free_log" 2>&1 &
ros_free=$!
# A background job of a script ignores SIGINT (Ctrl-C): it is stopped with SIGTERM. (No trap
# for SIGTERM itself: the script then ends at once, and --pdeathsig ends the runs.)
stop_ros_free() {
  kill -TERM "$ros_free" 2>/dev/null
  wait "$ros_free" 2>/dev/null
}
trap 'stop_ros_free; exit 130' INT
codes=()
"${pytest[@]}" -m "integration and not serial and not soak" -n "$workers" --dist loadfile "$@"
codes+=($?)
if [ "${codes[0]}" -eq 2 ]; then stop_ros_free; exit 2; fi  # interrupted, or a usage error
wait "$ros_free"
codes+=($?)
trap - INT
echo "---- the ROS-free tests (run beside the integration tests; $ros_free_log) ----"
cat "$ros_free_log"
if [ "${codes[1]}" -eq 2 ]; then exit 2; fi
"${pytest[@]}" -m "integration and serial and not soak" "$@"
codes+=($?)
ran=0
for code in "${codes[@]}"; do
  if [ "$code" -ne 0 ] && [ "$code" -ne 5 ]; then exit "$code"; fi
  if [ "$code" -eq 0 ]; then ran=1; fi
done
if [ "$ran" -eq 0 ]; then exit 5; fi
exit 0
