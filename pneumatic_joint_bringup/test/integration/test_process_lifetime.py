"""No node process outlives its stop, or the tool that started it.

A whole stack (plant, controller, ILC, recorder; and the robot's nodes) is stopped with one
SIGINT to every process at once, while a run is in progress, cycle after cycle: the middleware
of every process then sees its peers leave while it leaves itself, the moment at which Fast DDS
can block a participant's deletion for good. Every process must be gone within
``STOP_BOUND`` of the signal, with exit code 0. And a node whose parent is killed is stopped.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.node import Node

from pneumatic_joint_bringup.domain import own_domain, participant_ports
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient, run_request

pytestmark = pytest.mark.integration

#: Longest time a node process may be left after its stop signal, s.
STOP_BOUND = 10.0
SHORT_RUN = dict(mode="lockstep", trajectory="sine", trials=3)


def gone(pid: int) -> bool:
    """Whether process ``pid`` has ended (a zombie nobody reaped has ended too)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def stop_all_at_once(stack: JointStack) -> dict[str, int | None]:
    """SIGINT to every process of ``stack`` at once; each one's exit code, None if still running
    ``STOP_BOUND`` seconds after the signal."""
    for process in stack.processes:
        process.proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + STOP_BOUND
    codes = {}
    for process in stack.processes:
        try:
            codes[process.name] = process.proc.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            codes[process.name] = None
    return codes


def stop_mid_run(ros_context, logs: Path, config: ExperimentConfig) -> dict[str, int | None]:
    """Start a stack, start a run, stop every process at once; the exit codes."""
    stack = JointStack(config, logs, table_dir=logs / "tables", bag=logs / "bag")
    client = StackClient(ros_context)
    try:
        client.wait_ready(check=stack.check_running)
        response = client.start_run(run_request(config), check=stack.check_running)
        assert response.accepted, response.message
        client.spin_until(lambda: bool(client.events), 30, "the run's start event",
                          check=stack.check_running)
        codes = stop_all_at_once(stack)
    finally:
        client.destroy()
        stack.stop()  # SIGKILLs what is left, so that a failure leaves no process behind
    left = {name: code for name, code in codes.items() if code != 0}
    assert not left, (f"exit codes other than 0 (None: still running {STOP_BOUND} s after "
                      f"the stop): {left}\n"
                      + "\n".join(p.output()[-1500:] for p in stack.processes))
    return codes


def stop_cycles(ros_context, tmp_path: Path, config: ExperimentConfig, cycles: int) -> None:
    for cycle in range(cycles):
        stop_mid_run(ros_context, tmp_path / f"cycle_{cycle}", config)


@pytest.mark.parametrize("robot", [None, "cobot6"], ids=["joint", "robot"])
def test_a_stack_stopped_all_at_once_mid_run_leaves_no_process(ros_context, tmp_path, robot):
    stop_cycles(ros_context, tmp_path, ExperimentConfig(robot=robot, **SHORT_RUN), cycles=2)


@pytest.mark.soak
@pytest.mark.parametrize("robot", [None, "cobot6"], ids=["joint", "robot"])
def test_twenty_stacks_stopped_all_at_once_leave_no_process(ros_context, tmp_path, robot):
    stop_cycles(ros_context, tmp_path, ExperimentConfig(robot=robot, **SHORT_RUN), cycles=20)


# A tool that starts a plant node and then blocks: the test kills it as a crash would.
PARENT = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from pneumatic_joint_bringup.processes import NodeProcess
    node = NodeProcess("pneumatic_joint_sim", "plant", Path(sys.argv[1]),
                       params={"mode": "lockstep"})
    print(node.pid, node.log_path, flush=True)
    time.sleep(600)
""")


def test_a_node_ends_when_the_tool_that_started_it_is_killed(ros_domain, tmp_path):
    parent = subprocess.Popen([sys.executable, "-c", PARENT, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True, env=os.environ.copy())
    try:
        pid_text, log_path = parent.stdout.readline().split()
        pid = int(pid_text)
        log = Path(log_path)
        deadline = time.monotonic() + 60
        while "mode at" not in log.read_text(errors="replace"):  # configured
            assert time.monotonic() < deadline, "the plant did not come up"
            assert not gone(pid), log.read_text(errors="replace")
            time.sleep(0.05)
        parent.kill()
        parent.wait()
        deadline = time.monotonic() + STOP_BOUND
        while not gone(pid):
            assert time.monotonic() < deadline, "the orphaned plant is still running"
            time.sleep(0.05)
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
    # It was stopped, not killed: its deactivate ran and logged what the driver counted.
    assert "done with the safe input" in log.read_text(errors="replace")


def test_a_domain_with_a_participant_on_it_is_not_taken(ros_domain):
    """A participant that reserved nothing (as a node left over from a killed run) keeps its
    domain from being handed out."""
    with own_domain() as free:
        pass  # the domain a tool would take now
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=free)
    squatter = Node("squatter", context=context)
    try:
        assert participant_ports(free), "the participant's discovery port is not seen"
        with own_domain() as taken:
            assert taken != free
    finally:
        squatter.destroy_node()
        rclpy.shutdown(context=context)
