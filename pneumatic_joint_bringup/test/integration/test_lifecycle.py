"""The nodes as lifecycle (managed) nodes, driven through their lifecycle services.

A controller started with ``managed:=true`` waits unconfigured; configure gives it its
services, activate makes it answer the plant, deactivate mid-run ends the run ("stopped", the
cut trial's result) with zero flow, and it can be activated again; a lifecycle shutdown ends
its process with 0; cleaned up it offers nothing, configured anew it does again. A failed
configure is an answer, not a dead node.
"""

from __future__ import annotations

import time

import pytest
from action_msgs.msg import GoalStatus
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.action import ActionClient
from rclpy.qos import QoSProfile, ReliabilityPolicy

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.action import RunTrajectory as RunTrajectoryAction
from pneumatic_joint_msgs.msg import RunEvent, TrialSample, ValveCommand
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_runtime.topic_qos import STREAM_SUBSCRIPTION_QOS
from ros_harness import NodeProcess

pytestmark = pytest.mark.integration
LATEST = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
#: Three trials of one 1 Hz sine cycle of 0.3 rad (1 s each): long enough to be deactivated
#: in one.
RUN = RunTrajectory.Request(preset="sine", parameters=[0.3, 1.0, 1.0], repetitions=3,
                            learning=False)


class Lifecycle:
    """The lifecycle services of node ``name``, called from ``client``'s node."""

    def __init__(self, client: StackClient, name: str) -> None:
        self.client = client
        self._get = client.node.create_client(GetState, f"{name}/get_state")
        self._change = client.node.create_client(ChangeState, f"{name}/change_state")

    def _call(self, service, request, timeout: float = 30.0):
        assert service.wait_for_service(timeout_sec=timeout), service.srv_name
        future = service.call_async(request)
        self.client.spin_until(future.done, timeout, f"answer of {service.srv_name}")
        return future.result()

    def state(self) -> str:
        return self._call(self._get, GetState.Request()).current_state.label

    def change(self, transition: int) -> bool:
        request = ChangeState.Request()
        request.transition.id = transition
        return self._call(self._change, request).success


def spin_for(client: StackClient, seconds: float) -> None:
    end = time.monotonic() + seconds
    client.spin_until(lambda: time.monotonic() > end, seconds + 1, f"{seconds} s")


@pytest.fixture
def managed_controller(ros_context, tmp_path):
    """A lockstep plant (unmanaged) and a controller that waits for its lifecycle manager."""
    stack = JointStack(ExperimentConfig(mode="lockstep", rest_time=0.3), tmp_path / "logs",
                       ilc=False, controller_params={"managed": True})
    client = StackClient(ros_context)
    yield stack, client
    client.destroy()
    codes = stack.stop()
    assert all(code == 0 for code in codes.values()), codes


def test_a_managed_controller_follows_its_lifecycle(managed_controller):
    stack, client = managed_controller
    controller = Lifecycle(client, "/controller")
    commands: list[ValveCommand] = []
    samples: list[TrialSample] = []
    client.node.create_subscription(ValveCommand, "valve_command", commands.append,
                                    STREAM_SUBSCRIPTION_QOS)
    # Best effort, shallow: the newest samples, not a backlog this process works through late.
    client.node.create_subscription(TrialSample, "trial_sample", samples.append, LATEST)
    assert controller.state() == "unconfigured"
    client.spin_until(lambda: client.first_step is not None, 30, "a plant state")
    spin_for(client, 0.5)  # the controller's lifecycle services are discovered: so would be
    assert not client.client.service_is_ready()  # run_trajectory; nothing before configure
    assert client.node.count_publishers("valve_command") == 0

    assert controller.change(Transition.TRANSITION_CONFIGURE)
    assert controller.state() == "inactive"
    client.spin_until(lambda: client.client.service_is_ready(), 30, "run_trajectory")
    refused = client.start_run(RUN)
    assert not refused.accepted and "not active" in refused.message, refused.message
    spin_for(client, 0.3)
    assert not commands  # an inactive controller does not answer the plant

    assert controller.change(Transition.TRANSITION_ACTIVATE)
    assert controller.state() == "active"
    client.spin_until(lambda: len(commands) > 10, 30, "the controller answering")
    accepted = client.start_run(RUN)
    assert accepted.accepted, accepted.message
    client.spin_until(lambda: any(s.trial == 2 and s.k_first >= 200 for s in samples), 120,
                      "trial 2 under way")

    assert controller.change(Transition.TRANSITION_DEACTIVATE)
    assert controller.state() == "inactive"
    client.spin_until(lambda: any(e.event == RunEvent.STOPPED for e in client.events), 30,
                      "the stopped event")
    stopped = [e for e in client.events if e.event == RunEvent.STOPPED]
    assert "deactivated" in stopped[-1].message
    client.spin_until(lambda: len(client.results) >= 2, 30, "the cut trial's result")
    cut = client.results[-1]
    assert cut.trial == 2 and not cut.complete and "deactivated" in cut.abort_reason
    client.spin_until(lambda: list(commands[-1].mass_flow_1) == list(commands[-1].mass_flow_2)
                      == [0.0], 10, "zero flow")
    answered = len(commands)
    spin_for(client, 0.5)
    assert len(commands) == answered  # the plant's repeats go unanswered now

    # Activated again, it runs the whole request.
    assert controller.change(Transition.TRANSITION_ACTIVATE)
    client.results.clear()
    client.run(RUN, timeout=180)
    assert [r.trial for r in client.results] == [1, 2, 3]
    assert all(r.complete for r in client.results)

    # Cleaned up, it offers nothing again; configured anew, it does.
    assert controller.change(Transition.TRANSITION_DEACTIVATE)
    assert controller.change(Transition.TRANSITION_CLEANUP)
    assert controller.state() == "unconfigured"
    client.spin_until(lambda: not client.client.service_is_ready(), 30, "no run_trajectory")
    assert controller.change(Transition.TRANSITION_CONFIGURE)
    client.spin_until(lambda: client.client.service_is_ready(), 30, "run_trajectory again")

    process = next(p for p in stack.processes if p.name == "controller")
    assert controller.change(Transition.TRANSITION_INACTIVE_SHUTDOWN)
    client.spin_until(lambda: not process.running(), 30, "the controller's exit")
    assert process.proc.returncode == 0, process.output()[-2000:]


def test_a_goal_of_a_deactivated_controller_ends_with_its_cut_trial(managed_controller):
    """As a cancel does: the result holds every trial, the one cut short included."""
    stack, client = managed_controller
    controller = Lifecycle(client, "/controller")
    assert controller.change(Transition.TRANSITION_CONFIGURE)
    assert controller.change(Transition.TRANSITION_ACTIVATE)
    client.wait_ready(ilc=False, check=stack.check_running)
    action = ActionClient(client.node, RunTrajectoryAction, "run_trajectory")
    assert action.wait_for_server(timeout_sec=30)
    samples: list[TrialSample] = []
    client.node.create_subscription(TrialSample, "trial_sample", samples.append, LATEST)
    goal = RunTrajectoryAction.Goal(preset="sine", parameters=[0.3, 1.0, 1.0], repetitions=3)
    sent = action.send_goal_async(goal)
    client.spin_until(sent.done, 30, "the goal's acceptance")
    assert sent.result().accepted
    client.spin_until(lambda: any(s.trial == 2 and s.k_first >= 200 for s in samples), 120,
                      "trial 2 under way")
    assert controller.change(Transition.TRANSITION_DEACTIVATE)
    done = sent.result().get_result_async()
    client.spin_until(done.done, 30, "the goal's result")
    result = done.result().result
    assert done.result().status == GoalStatus.STATUS_ABORTED
    assert result.error_code == RunTrajectoryAction.Result.RUN_ENDED_EARLY
    assert result.end == RunEvent.STOPPED and "deactivated" in result.message
    assert [t.trial for t in result.trials] == [1, 2]
    assert result.trials[0].complete and not result.trials[1].complete
    assert "deactivated" in result.trials[1].abort_reason
    action.destroy()


def test_a_failed_configure_is_answered_and_the_node_stays_up(ros_context, tmp_path):
    process = NodeProcess("pneumatic_joint_control", "controller", tmp_path,
                          {"managed": True, "profile": "no_such_joint"})
    client = StackClient(ros_context)
    try:
        controller = Lifecycle(client, "/controller")
        assert not controller.change(Transition.TRANSITION_CONFIGURE)
        assert controller.state() == "unconfigured"
        assert process.running()
        assert "configure failed" in process.output() and "no_such_joint" in process.output()
    finally:
        client.destroy()
        assert process.stop() == 0, process.output()[-2000:]


def test_a_transition_the_state_has_not_is_answered_at_once(ros_context, tmp_path):
    """By id, as a lifecycle manager asks: activate or clean up an unconfigured node, an id that
    is no transition, configure an active one. Each is refused; the node goes on."""
    process = NodeProcess("pneumatic_joint_ilc", "ilc", tmp_path, {"managed": True})
    client = StackClient(ros_context)
    try:
        ilc = Lifecycle(client, "/ilc")
        for transition in (Transition.TRANSITION_ACTIVATE, Transition.TRANSITION_CLEANUP, 99):
            assert not ilc.change(transition), transition
            assert ilc.state() == "unconfigured"
        assert ilc.change(Transition.TRANSITION_CONFIGURE)
        assert ilc.change(Transition.TRANSITION_ACTIVATE)
        for transition in (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_CLEANUP):
            assert not ilc.change(transition), transition
            assert ilc.state() == "active"
        assert process.running()
    finally:
        client.destroy()
        assert process.stop() == 0, process.output()[-2000:]


def test_an_unmanaged_node_that_cannot_configure_exits_with_2(tmp_path):
    process = NodeProcess("pneumatic_joint_ilc", "ilc", tmp_path, {"profile": "no_such_joint"})
    assert process.proc.wait(timeout=60) == 2
    assert "no_such_joint" in process.output()
