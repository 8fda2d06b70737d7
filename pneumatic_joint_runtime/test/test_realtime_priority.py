"""make_process_realtime: every thread of the process under SCHED_FIFO, or a clear reason."""

import os
import subprocess
import sys
import textwrap

import pytest

from pneumatic_joint_runtime import realtime_loop
from pneumatic_joint_runtime.realtime_loop import make_process_realtime

# In a process of its own (the test process must keep its scheduling): threads started before
# and after the call, and the policies the kernel reports for each.
CHILD = textwrap.dedent("""
    import os, threading, time
    from pneumatic_joint_runtime.realtime_loop import make_process_realtime
    stop = threading.Event()
    before = threading.Thread(target=stop.wait); before.start()
    report = make_process_realtime(7)
    after = threading.Thread(target=stop.wait); after.start()
    time.sleep(0.1)
    policies = sorted({(os.sched_getscheduler(int(t)), os.sched_getparam(int(t)).sched_priority)
                       for t in os.listdir("/proc/self/task")})
    stop.set()
    print(report); print(policies)
""")


def test_every_thread_runs_under_the_policy_the_report_names():
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                         timeout=60, env=os.environ.copy(), check=True).stdout.splitlines()
    report, policies = out[0], out[1]
    if report.startswith("SCHED_FIFO"):
        # main, `before` and whatever the imports started (e.g. a BLAS pool)
        assert report.startswith("SCHED_FIFO priority 7 (") and int(report.split("(")[1]
                                                                     .split()[0]) >= 2
        assert policies == str([(os.SCHED_FIFO, 7)])  # `after` inherited it
    else:  # a machine that refuses it: said so, and nothing changed
        assert "refused" in report and "CAP_SYS_NICE" in report
        assert policies == str([(os.SCHED_OTHER, 0)])


def test_a_refusal_is_reported_not_raised(monkeypatch):
    def refuse(*_args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(realtime_loop.os, "sched_setscheduler", refuse)
    report = make_process_realtime(50)
    assert report.startswith("normal scheduling: SCHED_FIFO priority 50 refused")
    assert "Operation not permitted" in report


def test_priority_zero_leaves_the_scheduling_alone(monkeypatch):
    monkeypatch.setattr(realtime_loop.os, "sched_setscheduler",
                        lambda *_: pytest.fail("must not be called"))
    assert make_process_realtime(0) == "normal scheduling (realtime priority 0)"


@pytest.mark.parametrize("bad", [-1, 100, 2.5, True])
def test_a_bad_priority_is_refused(bad):
    with pytest.raises(ValueError, match="priority"):
        make_process_realtime(bad)
