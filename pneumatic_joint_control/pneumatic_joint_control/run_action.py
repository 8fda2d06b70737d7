"""The ``run_trajectory`` action: a run as a goal, each trial's result as feedback.

Beside the ``run_trajectory`` service (which answers at once), with control_msgs'
FollowJointTrajectory semantics where they fit a run of trials:

- A goal is checked in the goal callback: a request the service would refuse (no trajectory
  named, an invalid one, repetitions out of range, the controller inactive or without a plant),
  invalid tolerances, a ``joint_trajectory.header.stamp`` that is not zero (a run starts when it
  is accepted: OLD_HEADER_TIMESTAMP) or a run in progress (a second goal does not preempt: a
  learning run cut by another would teach nothing) is REJECTED, the reason in the log.
- An accepted goal's run starts as the service would start it; each trial's ``TrialResult`` is
  published as feedback; the run's end ends the goal with every trial's result, a trial cut
  short included: SUCCEEDED (``error_code`` SUCCESSFUL) when it finished within the goal
  tolerance, ABORTED with GOAL_TOLERANCE_VIOLATED when its last trial did not, with
  PATH_TOLERANCE_VIOLATED when a trial exceeded the path tolerance (the run stops after that
  trial), with RUN_ENDED_EARLY when it was stopped or aborted (the reason in ``message``),
  CANCELED when the client canceled it, which stops the run as ``controller/stop`` does.

A tolerance is one value for every joint or one per joint.

The execute callback is a coroutine that awaits the run's end, so the node's single-threaded
executor keeps serving tables, services and timers meanwhile; the run's end and its trials
come from the controller's driver thread (:meth:`RunAction.trial_ended`,
:meth:`RunAction.run_ended`).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future

from pneumatic_joint_msgs.action import RunTrajectory
from pneumatic_joint_msgs.msg import RunEvent
from pneumatic_joint_msgs.srv import RunTrajectory as RunTrajectoryService
from pneumatic_joint_runtime.topic_qos import SERVICE_QOS

#: The goal's fields that are the service's request fields.
REQUEST_FIELDS = tuple(RunTrajectoryService.Request.get_fields_and_field_types())
Result = RunTrajectory.Result


def request_of(goal) -> RunTrajectoryService.Request:
    """The service request a goal makes (its tolerances aside)."""
    return RunTrajectoryService.Request(**{name: getattr(goal, name) for name in REQUEST_FIELDS})


def tolerance_problem(goal, joints: int) -> str | None:
    """Why the goal's tolerances are invalid for ``joints`` joints, or None."""
    for name in ("path_tolerance", "goal_tolerance"):
        values = list(getattr(goal, name))
        if len(values) not in (0, 1, joints):
            return f"{name} has {len(values)} values: give none, one, or one per joint ({joints})"
        if not all(math.isfinite(v) and v >= 0.0 for v in values):
            return f"{name} must be finite and >= 0 rad, got {values}"
    return None


def over(e_max: Sequence[float], tolerance: Sequence[float]) -> str | None:
    """How a trial's ``e_max`` (every joint's) exceeds ``tolerance``, or None.

    ``tolerance``: none (empty), one value for every joint or one per joint, rad.
    """
    if len(tolerance) == 0:
        return None
    e_max = np.asarray(e_max, dtype=float).reshape(-1)
    bound = np.broadcast_to(np.asarray(tolerance, dtype=float), e_max.shape)
    worst = int(np.argmax(e_max - bound))
    if e_max[worst] <= bound[worst]:
        return None
    joint = f"joint {worst} " if e_max.size > 1 else ""
    return f"{joint}e_max {e_max[worst]:.6g} rad over {bound[worst]:.6g} rad"


class _Goal:
    """The run of one goal: its trials so far and its end."""

    def __init__(self, goal_handle, result, executor) -> None:
        self.handle = goal_handle
        self.result = result
        self.ended = Future(executor=executor)
        self.path_violation: str | None = None


class RunAction:
    """The action server of ``node``.

    Args:
        node: The controller node.
        check: ``check(request)`` is why a service request cannot run now, or None. The goal
            callback calls it: it builds the trajectory to judge it (bounded, see
            trajectory_request), and the run builds it again when it starts.
        start: ``start(request, started)`` starts a run of a service request and returns
            (None, what runs), or (the reason it cannot start, ""); once started, before any
            trial of it can end, it calls ``started(trajectory_id, samples)``. Called on the
            executor.
        stop: Stops the run in progress with a reason (the stop service's path).
        joints: How many joints the controller runs (a tolerance has none, one or as many).
    """

    def __init__(self, node, check: Callable, start: Callable, stop: Callable[[str], None],
                 joints: int) -> None:
        self._node, self._check, self._start, self._stop = node, check, start, stop
        self._joints = joints
        self._lock = threading.Lock()  # the driver thread ends trials and runs
        self._goal: _Goal | None = None
        self._server = ActionServer(node, RunTrajectory, "run_trajectory", self._execute,
                                    goal_callback=self._on_goal,
                                    cancel_callback=self._on_cancel,
                                    goal_service_qos_profile=SERVICE_QOS,
                                    result_service_qos_profile=SERVICE_QOS,
                                    cancel_service_qos_profile=SERVICE_QOS)

    def _on_goal(self, goal) -> GoalResponse:
        stamp = goal.joint_trajectory.header.stamp
        if stamp.sec or stamp.nanosec:
            reason = ("OLD_HEADER_TIMESTAMP: joint_trajectory.header.stamp must be zero (a run "
                      "starts when its goal is accepted)")
        else:
            reason = tolerance_problem(goal, self._joints) or self._check(request_of(goal))
        if reason is None:
            return GoalResponse.ACCEPT
        self._node.get_logger().warning(f"run_trajectory goal rejected: {reason}")
        return GoalResponse.REJECT

    def trial_ended(self, result) -> None:
        """A trial's result (any thread): feedback of the goal whose run it is."""
        with self._lock:
            goal = self._goal
            if goal is None or result.trajectory_id != goal.result.trajectory_id:
                return
            goal.result.trials.append(result)
            feedback = RunTrajectory.Feedback(trial=result,
                                             trials_done=len(goal.result.trials))
            # A trial cut short ends the run anyway: only a complete one is judged.
            excess = over(result.e_max, goal.handle.request.path_tolerance) \
                if result.complete else None
            violated = goal.path_violation is None and excess is not None
            if violated:
                goal.path_violation = f"trial {result.trial}: {excess} (the path tolerance)"
        goal.handle.publish_feedback(feedback)
        executor = self._node.executor
        if violated and executor is not None:  # None: the node is shutting down anyway
            # On the executor: the driver thread holds the driver's lock here.
            executor.create_task(self._stop_goal, goal,
                                 f"path tolerance violated: {goal.path_violation}")

    def _stop_goal(self, goal: _Goal, reason: str) -> None:
        """Stop ``goal``'s run with ``reason``, if it is still the one running."""
        with self._lock:
            current = self._goal is goal
        if current:
            self._stop(reason)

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
        if goal_handle.is_cancel_requested:  # canceled before it started: nothing runs
            goal_handle.canceled()
            return RunTrajectory.Result(error_code=Result.RUN_ENDED_EARLY,
                                       error_string="canceled before it started",
                                       message="canceled before it started")
        goals: list[_Goal] = []

        def started(trajectory_id: str, samples: int) -> None:
            result = RunTrajectory.Result(trajectory_id=trajectory_id, samples=samples)
            goals.append(_Goal(goal_handle, result, self._node.executor))
            with self._lock:
                self._goal = goals[0]

        reason, _ = self._start(request_of(goal_handle.request), started)
        if reason is not None:  # the state changed since the goal was accepted
            goal_handle.abort()
            return RunTrajectory.Result(error_code=Result.INVALID_GOAL, error_string=reason,
                                       message=reason)
        goal = goals[0]
        await goal.ended
        result = goal.result
        last = result.trials[-1] if result.trials else None
        if goal.path_violation is not None:
            result.error_code = Result.PATH_TOLERANCE_VIOLATED
            result.error_string = goal.path_violation
        elif result.end != RunEvent.FINISHED:
            result.error_code, result.error_string = Result.RUN_ENDED_EARLY, result.message
        elif last is not None and over(last.e_max, goal_handle.request.goal_tolerance):
            result.error_code = Result.GOAL_TOLERANCE_VIOLATED
            result.error_string = (f"the last trial: "
                                   f"{over(last.e_max, goal_handle.request.goal_tolerance)} "
                                   "(the goal tolerance)")
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif result.error_code == Result.SUCCESSFUL:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    def _on_cancel(self, goal_handle) -> CancelResponse:
        with self._lock:
            ours = self._goal is not None and self._goal.handle is goal_handle
        if ours:
            self._stop("canceled by the run_trajectory action's client")
        return CancelResponse.ACCEPT
