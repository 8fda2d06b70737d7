"""The ``run_trajectory`` action of a controller process: feedback per trial, result, cancel."""

from __future__ import annotations

import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient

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
    assert [t.trial for t in result.trials] == [1, 2, 3]
    assert all(t.complete for t in result.trials)
    # The feedback and the result are the trials the controller published on trial_result.
    published = [r for r in client.results if r.trajectory_id == result.trajectory_id]
    assert [(r.trial, r.e_max, r.e_rms) for r in published] \
        == [(t.trial, t.e_max, t.e_rms) for t in result.trials]
    client.spin_until(lambda: len(feedback) == 3, 10, "three feedbacks")
    assert [(f.trials_done, f.trial.e_max) for f in feedback] \
        == [(t.trial, t.e_max) for t in result.trials]
    assert result.trials[2].table_source == "matched"  # learning: the ILC's table for trial 3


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


def test_a_goal_that_cannot_start_is_aborted_with_the_reason(action_stack):
    client, action = action_stack
    handle = send(client, action, goal(0), [])
    done = handle.get_result_async()
    client.spin_until(done.done, 30, "the goal's result")
    assert done.result().status == GoalStatus.STATUS_ABORTED
    assert "repetitions must be at least 1" in done.result().result.message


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
    handles = [f.result() for f in goals]
    results = [h.get_result_async() for h in handles if h.accepted]
    client.spin_until(lambda: all(r.done() for r in results), 60, "every goal's result")
    assert all(r.result().status == GoalStatus.STATUS_ABORTED
               and "in progress" in r.result().result.message for r in results)
    # The run in progress was not disturbed by any of it.
    assert running.status == GoalStatus.STATUS_EXECUTING
    canceled = running.cancel_goal_async()
    client.spin_until(canceled.done, 30, "the cancel's answer")
    flooder.destroy()
    client.node.destroy_client(service)
