#!/usr/bin/env bash
# The tests of the README's test command (make test), in two parts; arguments go to both:
# 1. the ROS-free tests (each package's cores, the repository checks) on two workers
#    (pytest-xdist): they are independent processes' work and nothing else runs meanwhile;
# 2. the integration tests one after another: each starts real node processes, and the
#    realtime ones need the machine's cores for their loops.
# Exits non-zero if either part failed; a part that selects no test (exit 5) is no failure
# while the other ran tests.
set -uo pipefail
python -m pytest -m "not integration and not soak" -n "${PYTEST_WORKERS:-2}" "$@"
free=$?
if [ "$free" -eq 2 ]; then exit 2; fi  # interrupted (Ctrl-C) or a usage error
python -m pytest -m "integration and not soak" "$@"
integration=$?
for code in "$free" "$integration"; do
  if [ "$code" -ne 0 ] && [ "$code" -ne 5 ]; then exit "$code"; fi
done
if [ "$free" -eq 5 ] && [ "$integration" -eq 5 ]; then exit 5; fi
exit 0
