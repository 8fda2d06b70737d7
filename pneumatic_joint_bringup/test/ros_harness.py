"""Launch-free integration testing: real node executables as separate processes.

The node executables are started from the colcon install space exactly where ``ros2 run``
looks (``install/<pkg>/lib/<pkg>/<exe>``), on the ROS domain reserved for this test session,
with discovery and data on the loopback interface only (the Fast DDS profile
``pneumatic_joint_bringup/config/fastdds_loopback.xml``). They are stopped with SIGINT and must
exit cleanly.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pneumatic_joint_bringup.processes import NodeProcess, executable  # noqa: F401 (re-export)
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.msg import RunEvent
from pneumatic_joint_runtime.member_topics import StackMembership
from pneumatic_joint_runtime.membership import read_key_file

ROOT = Path(__file__).resolve().parents[2]
INSTALL = ROOT / "install"


class TestNode:
    """An rclpy node living in the test process, spun on demand by :meth:`spin_until`.

    With ``key_file`` (that of the nodes the test starts) it can publish as a member of
    their stack (:meth:`member_publisher`).
    """

    def __init__(self, context, name: str = "test_probe", key_file: Path | None = None) -> None:
        self.node = Node(name, context=context)
        self.membership = StackMembership(
            None if key_file is None else read_key_file(key_file), self.node.get_logger())
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate: Callable[[], bool], timeout: float,
                   what: str = "condition") -> None:
        """Spin until ``predicate()`` holds; AssertionError naming ``what`` after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out after {timeout} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.01)

    def member_publisher(self, msg_type, topic: str, qos):
        """A publisher whose messages carry the stack's MAC: the probe plays a member."""
        return self.membership.publisher(self.node, msg_type, topic, qos)

    def call(self, client, request, timeout: float = 10.0):
        """Call a service once it is discovered and return the response."""
        if not client.wait_for_service(timeout_sec=timeout):
            raise AssertionError(f"service {client.srv_name} not available after {timeout} s")
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f"response of {client.srv_name}")
        return future.result()

    def destroy(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def open_files(pid: int) -> set[str]:
    """What the file descriptors of process ``pid`` point to (paths, ``socket:[inode]``)."""
    files = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        with contextlib.suppress(OSError):  # closed meanwhile
            files.add(os.readlink(fd))
    return files


def fastdds_shm_files(pid: int) -> set[str]:
    """The Fast DDS shared-memory files (transport segments, ports, their locks, data-sharing
    segments) process ``pid`` has open or mapped."""
    mapped = set()
    with contextlib.suppress(OSError):
        mapped = {line.split(maxsplit=5)[-1] for line in
                  Path(f"/proc/{pid}/maps").read_text().splitlines() if "/dev/shm/" in line}
    return {f for f in open_files(pid) | mapped if f.startswith("/dev/shm/")
            and ("fastrtps" in f or "fast_datasharing" in f)}


def new_context(domain_id: int):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    return context


def signal_name(code: int) -> str:
    return signal.Signals(-code).name if code < 0 else str(code)


def run_ended(client: StackClient, tid: str, repetitions: int, source: int | None = None,
              first_event: int = 0, first_result: int = 0) -> bool:
    """Whether run ``tid`` (of controller ``source``, any if None) has ended for ``client``.

    A finished run has ended once its end event and all its ``repetitions`` results are in:
    the two travel on different topics and arrive in either order. A stopped or aborted run
    has ended with its end event. Only events and results from ``first_event`` and
    ``first_result`` on count.
    """
    def ours(message) -> bool:
        return message.trajectory_id == tid and (source is None or message.source == source)

    ends = {e.event for e in client.events[first_event:] if ours(e)}
    results = sum(ours(r) for r in client.results[first_result:])
    return (RunEvent.FINISHED in ends and results >= repetitions) \
        or bool(ends & {RunEvent.STOPPED, RunEvent.ABORTED})


def run_with_probe(client: StackClient, stack: JointStack, request, tables: list,
                   probe) -> tuple[str, int]:
    """Run ``request`` to its end, ``probe`` (or None) started once the ILC follows the run.

    ``tables``: the ILC's tables as they arrive. Returns the run's id and its controller's id.
    """
    client.wait_ready(check=stack.check_running)
    response = client.start_run(request, check=stack.check_running)
    assert response.accepted, response.message
    tid = response.trajectory_id
    # The controller's id, from its start event; the probe's messages are others'.
    client.spin_until(lambda: any(e.trajectory_id == tid for e in client.events), 30,
                      "the run's start event")
    source = next(e.source for e in client.events if e.trajectory_id == tid)
    # The probe begins once the ILC follows the run: it answered the start with a table.
    client.spin_until(lambda: any(t.trajectory_id == tid and t.trial == 1 for t in tables),
                      30, "the ILC's table for trial 1")
    if probe is not None:
        probe.start(tid, response.samples, source)

    client.spin_until(lambda: run_ended(client, tid, request.repetitions, source),
                      120 + 20 * request.repetitions,
                      f"the end of {request.repetitions} trials", check=stack.check_running)
    if probe is not None:
        probe.stop()
    return tid, source
