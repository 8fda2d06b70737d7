"""The exit deadline ends a process with its code even while the interpreter is blocked in C."""

import subprocess
import sys
import textwrap

import pytest

from pneumatic_joint_runtime.exit_deadline import ExitDeadline

# A child that arms a deadline and then blocks inside a C call that holds the interpreter's
# lock (ctypes.PyDLL keeps it), as the middleware's teardown does: no Python code, thread or
# signal handler can run until the call returns, 60 s later.
BLOCKED_CHILD = textwrap.dedent("""
    import ctypes
    from pneumatic_joint_runtime.exit_deadline import ExitDeadline
    ExitDeadline(7).start(0.2)
    ctypes.PyDLL(None).sleep(60)
    print("the deadline did not fire")
""")

CANCELLED_CHILD = textwrap.dedent("""
    import ctypes
    from pneumatic_joint_runtime.exit_deadline import ExitDeadline
    deadline = ExitDeadline(7)
    deadline.start(2.0)
    deadline.cancel()
    ctypes.PyDLL(None).sleep(3)
    print("alive")
""")


def run_child(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=30)


def test_the_deadline_ends_a_process_blocked_in_c_with_its_exit_code():
    done = run_child(BLOCKED_CHILD)
    assert done.returncode == 7, done.stderr
    assert "did not fire" not in done.stdout


def test_a_cancelled_deadline_leaves_the_process_running():
    done = run_child(CANCELLED_CHILD)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "alive"


@pytest.mark.parametrize("code", [-1, 256])
def test_an_exit_code_out_of_range_is_refused(code):
    with pytest.raises(ValueError, match="0-255"):
        ExitDeadline(code)


def test_a_deadline_is_positive():
    with pytest.raises(ValueError, match="> 0"):
        ExitDeadline(0).start(0.0)
