"""The ``run_trajectory`` action of a controller process: feedback per trial, result, cancel."""

from __future__ import annotations

import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from trajectory_msgs.msg import JointTrajectoryPoint

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.action import RunTrajectory
from pneumatic_joint_msgs.msg import RunEvent
from pneumatic_joint_msgs.srv import RunTrajectory as RunTrajectoryService
from pneumatic_joint_runtime.topic_qos import SERVICE_QOS

pytestmark = pytest.mark.integration


def goal(repetitions: int, learning: bool = True) -> RunTrajectory.Goal:
    """A short rest-move (hold, to 0.4 rad, hold, back, hold) ``repetitions`` times."""
    return RunTrajectory.Goal(preset=RunTrajectory.Goal.PRESET_REST_MOVE,
                              parameters=[0.4, 0.3, 0.0, 0.4, 0.4], repetitions=repetitions,
                              learning=learning)


@pytest.fixture
def action_stack(ros_context, tmp_path):
    """A lockstep plant, controller and ILC, and an action client of the controller."""
    stack = JointStack(ExperimentConfig(mode="lockstep", rest_time=0.3), tmp_path / "logs",
                       table_dir=tmp_path / "tables")
    client = StackClient(ros_context)
    client.wait_ready(check=stack.check_running)
    action = ActionClient(client.node, RunTrajectory, "run_trajectory")
    assert action.wait_for_server(timeout_sec=30)
    yield client, action
    action.destroy()
    client.destroy()
    codes = stack.stop()
    assert all(code == 0 for code in codes.values()), codes


def send(client: StackClient, action: ActionClient, request: RunTrajectory.Goal, feedback):
    sent = action.send_goal_async(request, feedback_callback=lambda f: feedback.append(
        f.feedback))
    client.spin_until(sent.done, 30, "the goal's acceptance")
    handle = sent.result()
    assert handle.accepted
    return handle


def test_a_goal_runs_its_trials_with_feedback_and_their_results(action_stack):
    client, action = action_stack
    feedback = []
    handle = send(client, action, goal(3), feedback)
    done = handle.get_result_async()
    client.spin_until(done.done, 240, "the goal's result")
    assert done.result().status == GoalStatus.STATUS_SUCCEEDED
    result = done.result().result
    assert result.end == RunEvent.FINISHED and result.samples > 0
    assert result.error_code == RunTrajectory.Result.SUCCESSFUL
    assert [t.trial for t in result.trials] == [1, 2, 3]
    assert all(t.complete for t in result.trials)
    # The feedback and the result are the trials the controller published on trial_result
    # (another topic than the action's: its last result may come after the goal's end).
    def published_results() -> list:
        return [r for r in client.results if r.trajectory_id == result.trajectory_id]

    client.spin_until(lambda: len(published_results()) >= 3, 30, "the three published results")
    published = published_results()
    # One joint: every trial has its name and one figure of each.
    assert all(t.name == ["joint"] and len(t.e_max) == len(t.e_rms) == 1
               for t in result.trials), result.trials
    assert [(r.trial, list(r.e_max), list(r.e_rms)) for r in published] \
        == [(t.trial, list(t.e_max), list(t.e_rms)) for t in result.trials]
    client.spin_until(lambda: len(feedback) == 3, 10, "three feedbacks")
    assert [(f.trials_done, list(f.trial.e_max)) for f in feedback] \
        == [(t.trial, list(t.e_max)) for t in result.trials]
    # learning: the ILC's table for trial 3
    assert result.trials[2].table_source == ["matched"]


def test_canceling_a_goal_stops_its_run(action_stack):
    client, action = action_stack
    feedback = []
    handle = send(client, action, goal(20, learning=False), feedback)
    client.spin_until(lambda: feedback, 120, "the first trial's feedback")
    canceled = handle.cancel_goal_async()
    client.spin_until(canceled.done, 30, "the cancel's answer")
    done = handle.get_result_async()
    client.spin_until(done.done, 30, "the goal's result")
    assert done.result().status == GoalStatus.STATUS_CANCELED
    result = done.result().result
    assert result.end == RunEvent.STOPPED and "canceled" in result.message
    assert 1 <= len(result.trials) < 20
    client.spin_until(lambda: any(e.event == RunEvent.STOPPED for e in client.events), 10,
                      "the stopped event")


def rejected(client: StackClient, action: ActionClient, request: RunTrajectory.Goal) -> bool:
    sent = action.send_goal_async(request)
    client.spin_until(sent.done, 30, "the goal's answer")
    return not sent.result().accepted


def invalid_goals() -> dict[str, RunTrajectory.Goal]:
    stamped = goal(1)
    stamped.preset, stamped.parameters = "", []
    stamped.joint_trajectory.points = [JointTrajectoryPoint(positions=[0.0]),
                                       JointTrajectoryPoint(positions=[0.2])]
    stamped.joint_trajectory.points[1].time_from_start.sec = 1
    stamped.joint_trajectory.header.stamp.sec = 1
    names_only = RunTrajectory.Goal(repetitions=1)
    names_only.joint_trajectory.joint_names = ["joint"]
    tolerances = goal(1)
    tolerances.goal_tolerance = [0.1, 0.2]
    negative = goal(1)
    negative.path_tolerance = [-1.0]
    return {"empty": RunTrajectory.Goal(repetitions=1), "names without points": names_only,
            "repetitions 0": goal(0), "stamped": stamped, "two tolerances": tolerances,
            "negative tolerance": negative}


def test_an_invalid_goal_is_rejected_and_nothing_runs(action_stack):
    client, action = action_stack
    for name, request in invalid_goals().items():
        assert rejected(client, action, request), name
    assert not client.events  # nothing ran: no run event, no default move


def final(client: StackClient, action: ActionClient, request: RunTrajectory.Goal):
    """The status and the result of ``request``, run to its end."""
    done = send(client, action, request, []).get_result_async()
    client.spin_until(done.done, 120, "the goal's result")
    return done.result().status, done.result().result


def test_tolerances_end_the_goal_as_followjointtrajectory_does(action_stack):
    client, action = action_stack
    codes = RunTrajectory.Result
    # The last trial over the goal tolerance: aborted, every trial in the result.
    strict = goal(2, learning=False)
    strict.goal_tolerance = [1e-6]
    status, result = final(client, action, strict)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == codes.GOAL_TOLERANCE_VIOLATED and len(result.trials) == 2
    assert result.end == RunEvent.FINISHED and "goal tolerance" in result.error_string
    # A trial over the path tolerance stops the run after it.
    path = goal(5, learning=False)
    path.path_tolerance = [1e-6]
    status, result = final(client, action, path)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == codes.PATH_TOLERANCE_VIOLATED
    assert result.trials[0].trial == 1 and len(result.trials) <= 2  # trial 2 cut at once
    assert result.end == RunEvent.STOPPED and "path tolerance" in result.message
    # Within generous tolerances: succeeded.
    loose = goal(1, learning=False)
    loose.path_tolerance = loose.goal_tolerance = [1.0]
    status, result = final(client, action, loose)
    assert status == GoalStatus.STATUS_SUCCEEDED and result.error_code == codes.SUCCESSFUL


def test_a_flood_of_calls_and_goals_during_a_run_gets_every_answer(action_stack):
    """1,000 service calls and 100 goals in a burst while a run is in progress: each is
    answered (refused: the run goes on), none is lost in a queue."""
    client, action = action_stack
    running = send(client, action, goal(100, learning=False), [])
    service = client.node.create_client(RunTrajectoryService, "run_trajectory",
                                        qos_profile=SERVICE_QOS)
    flooder = ActionClient(client.node, RunTrajectory, "run_trajectory",
                           goal_service_qos_profile=SERVICE_QOS,
                           result_service_qos_profile=SERVICE_QOS,
                           cancel_service_qos_profile=SERVICE_QOS)
    assert service.wait_for_service(timeout_sec=30) and flooder.wait_for_server(timeout_sec=30)
    request = RunTrajectoryService.Request(preset="rest_move", repetitions=1)
    calls = [service.call_async(request) for _ in range(1000)]
    goals = [flooder.send_goal_async(goal(1)) for _ in range(100)]
    client.spin_until(lambda: all(f.done() for f in calls + goals), 180,
                      "an answer to every call and goal")
    assert all(not f.result().accepted and "in progress" in f.result().message for f in calls)
    assert not any(f.result().accepted for f in goals)  # a goal does not preempt a run
    # The run in progress was not disturbed by any of it.
    assert running.status == GoalStatus.STATUS_EXECUTING
    canceled = running.cancel_goal_async()
    client.spin_until(canceled.done, 30, "the cancel's answer")
    flooder.destroy()
    client.node.destroy_client(service)
