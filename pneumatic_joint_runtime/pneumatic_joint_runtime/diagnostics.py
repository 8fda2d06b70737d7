"""``/diagnostics`` of a node: its tasks' states as ``diagnostic_msgs/DiagnosticArray``.

As ``diagnostic_updater`` does for C++ and rclpy nodes on a full install (it is not among the
PyPI wheels): each node registers a task per thing a robot monitor should show (the loop's
timing, the plant's watchdog, the table store), and every ``period`` seconds (steady time)
one array with a status per task is published on the global ``/diagnostics``, the topic
``diagnostic_aggregator`` and ``rqt_robot_monitor`` read. A status is named ``<node>: <task>``
(the node's fully qualified name, so two namespaced stacks stay apart) and carries the
joint's name as ``hardware_id``.

A task returns a :class:`Status`; a task that raises is reported as an ERROR status with
the exception, never a dead timer.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from pneumatic_joint_runtime.steady_timer import steady_timer

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
#: The report period, s (diagnostic_updater's default is 1 s too).
PERIOD = 1.0


@dataclass(frozen=True)
class Status:
    """One task's state: level (OK, WARN or ERROR), a one-line message and its values."""

    level: bytes
    message: str
    values: dict[str, object] = field(default_factory=dict)


class Diagnostics:
    """Publishes the statuses of ``node``'s tasks on ``/diagnostics``.

    Args:
        node: The node (its publisher and timer are created here).
        hardware_id: What the statuses are about (the joint's name).
    """

    def __init__(self, node, hardware_id: str) -> None:
        self._node, self._hardware_id = node, hardware_id
        self._tasks: list[tuple[str, Callable[[], Status]]] = []
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        steady_timer(node, PERIOD, self.publish)

    def add(self, task: str, check: Callable[[], Status]) -> None:
        """Report ``check()`` as the status of ``task``."""
        self._tasks.append((task, check))

    def publish(self) -> None:
        """Publish one array with the statuses of the tasks now."""
        prefix = self._node.get_fully_qualified_name().lstrip("/")
        msg = DiagnosticArray()
        for task, check in self._tasks:
            try:
                status = check()
            except Exception as exc:  # a broken check is a finding, not a dead timer
                status = Status(ERROR, f"the check failed: {exc!r}")
            msg.status.append(DiagnosticStatus(
                level=status.level, name=f"{prefix}: {task}", message=status.message,
                hardware_id=self._hardware_id,
                values=[KeyValue(key=k, value=_text(v)) for k, v in status.values.items()]))
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)


def _text(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)

