"""The ``run_trajectory`` action: a run as a goal, each trial's result as feedback.

Beside the ``run_trajectory`` service (which answers at once): the goal is the service's
request; the goal is accepted, then the run starts as the service would start it (a refused
start aborts the goal with the reason); each trial's ``TrialResult`` is published as feedback
while it ends; the run's end ends the goal with every trial's result: succeeded when it
finished, aborted when it was stopped or aborted (the reason in ``message``), canceled when
the client canceled it, which stops the run as ``controller/stop`` does.

The execute callback is a coroutine that awaits the run's end, so the node's single-threaded
executor keeps serving tables, services and timers meanwhile; the run's end and its trials
come from the controller's driver thread (:meth:`RunAction.trial_ended`,
:meth:`RunAction.run_ended`).
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future

from pneumatic_joint_msgs.action import RunTrajectory
from pneumatic_joint_msgs.msg import RunEvent, TrialResult
from pneumatic_joint_msgs.srv import RunTrajectory as RunTrajectoryService
from pneumatic_joint_runtime.topic_qos import SERVICE_QOS

#: The goal's fields that are the service's request fields.
REQUEST_FIELDS = tuple(RunTrajectoryService.Request.get_fields_and_field_types())


class _Goal:
    """The run of one goal: its trials so far and its end."""

    def __init__(self, goal_handle, trajectory_id: str, samples: int, executor) -> None:
        self.handle = goal_handle
        self.result = RunTrajectory.Result(trajectory_id=trajectory_id, samples=samples)
        self.ended = Future(executor=executor)


class RunAction:
    """The action server of ``node``.

    Args:
        node: The controller node.
        start: ``start(request, started)`` starts a run of a service request and returns
            (None, what runs), or (the reason it cannot start, ""); once started, before any
            trial of it can end, it calls ``started(trajectory_id, samples)``. Called on the
            executor.
        stop: Stops the run in progress with a reason (the stop service's path).
    """

    def __init__(self, node, start: Callable, stop: Callable[[str], None]) -> None:
        self._node, self._start, self._stop = node, start, stop
        self._lock = threading.Lock()  # the driver thread ends trials and runs
        self._goal: _Goal | None = None
        self._server = ActionServer(node, RunTrajectory, "run_trajectory", self._execute,
                                    goal_callback=lambda _goal: GoalResponse.ACCEPT,
                                    cancel_callback=self._on_cancel,
                                    goal_service_qos_profile=SERVICE_QOS,
                                    result_service_qos_profile=SERVICE_QOS,
                                    cancel_service_qos_profile=SERVICE_QOS)

    def trial_ended(self, result: TrialResult) -> None:
        """A trial's result (any thread): feedback of the goal whose run it is."""
        with self._lock:
            goal = self._goal
            if goal is None or result.trajectory_id != goal.result.trajectory_id:
                return
            goal.result.trials.append(result)
            feedback = RunTrajectory.Feedback(trial=result,
                                              trials_done=len(goal.result.trials))
        goal.handle.publish_feedback(feedback)

    def run_ended(self, event: RunEvent) -> None:
        """The run's end event (any thread): the goal's end."""
        with self._lock:
            goal = self._goal
            if goal is None or event.trajectory_id != goal.result.trajectory_id:
                return
            self._goal = None
            goal.result.end, goal.result.message = event.event, event.message
        goal.ended.set_result(event.event)

    async def _execute(self, goal_handle):
        request = RunTrajectoryService.Request(
            **{name: getattr(goal_handle.request, name) for name in REQUEST_FIELDS})
        goals: list[_Goal] = []

        def started(trajectory_id: str, samples: int) -> None:
            goals.append(_Goal(goal_handle, trajectory_id, samples, self._node.executor))
            with self._lock:
                self._goal = goals[0]

        reason, _ = self._start(request, started)
        if reason is not None:
            goal_handle.abort()
            return RunTrajectory.Result(message=reason)
        goal = goals[0]
        await goal.ended
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif goal.result.end == RunEvent.FINISHED:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return goal.result

    def _on_cancel(self, goal_handle) -> CancelResponse:
        with self._lock:
            ours = self._goal is not None and self._goal.handle is goal_handle
        if ours:
            self._stop("canceled by the run_trajectory action's client")
        return CancelResponse.ACCEPT
