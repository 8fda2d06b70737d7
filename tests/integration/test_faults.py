"""Faults and bad input across process boundaries: the nodes stay up, nothing learned is lost."""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.msg import FeedforwardTable, RunEvent, TrialSample
from pneumatic_joint_msgs.srv import RunTrajectory

pytestmark = pytest.mark.integration
TABLE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
SINE = RunTrajectory.Request(preset="sine", parameters=[0.3, 0.2, 2.0], repetitions=3,
                             learning=False)


@pytest.fixture
def realtime_stack(ros_context, tmp_path):
    # This shared VM has scheduling spikes of tens of ms (DESIGN section 2): with the default
    # 20 ms watchdog a trial can abort with the plant alive. The test is about a dead plant.
    stack = JointStack(ExperimentConfig(mode="realtime"), tmp_path / "logs", ilc=False,
                       controller_params={"watchdog_timeout": 0.2})
    client = StackClient(ros_context)
    yield stack, client
    client.destroy()
    stack.stop()


def test_plant_killed_mid_trial_aborts_it_and_a_new_plant_works(realtime_stack, ros_context,
                                                                 tmp_path):
    stack, client = realtime_stack
    events: list[RunEvent] = client.events
    client.wait_ready(ilc=False, check=stack.check_running)
    samples = []
    client.node.create_subscription(TrialSample, "trial_sample", samples.append, 1000)
    response = client.start_run(SINE)
    assert response.accepted, response.message
    client.spin_until(lambda: len(samples) > 500, 30, "the trial to run")
    plant = next(p for p in stack.processes if p.name == "plant")
    plant.stop(signal.SIGKILL)
    stack.processes.remove(plant)
    client.spin_until(lambda: any(not r.complete for r in client.results), 10,
                      "the aborted trial's result")
    aborted = next(r for r in client.results if not r.complete)
    assert "watchdog" in aborted.abort_reason
    assert aborted.samples < aborted.expected_samples
    client.spin_until(lambda: any(e.event == "aborted" for e in events), 10, "RunEvent aborted")
    # After SIGKILL (stale shared memory left behind) a new plant still works.
    fresh = NodeProcess("pneumatic_joint_sim", "plant", tmp_path / "logs",
                        {"mode": "realtime"})
    stack.processes.append(fresh)
    client.first_step = None
    client.watch_states()
    client.wait_ready(ilc=False, check=stack.check_running)
    again = client.start_run(RunTrajectory.Request(
        preset="sine", parameters=[0.2, 0.5, 1.0], repetitions=1, learning=False))
    assert again.accepted, again.message


def test_bad_tables_and_parameters_are_refused_and_the_controller_keeps_running(
        ros_context, tmp_path):
    stack = JointStack(ExperimentConfig(mode="lockstep"), tmp_path / "logs", ilc=False)
    client = StackClient(ros_context)
    try:
        client.wait_ready(ilc=False, check=stack.check_running)
        request = RunTrajectory.Request(preset="sine", parameters=[0.2, 0.5, 1.0],
                                        repetitions=2, learning=True)
        response = client.start_run(request)
        tid, n = response.trajectory_id, response.samples
        pub = client.node.create_publisher(FeedforwardTable, "feedforward_table", TABLE_QOS)
        bad = [FeedforwardTable(trajectory_id="0123456789abcdef", trial=1, torque=[0.0] * n),
               FeedforwardTable(trajectory_id=tid, trial=1, torque=[0.0] * (n - 1)),
               FeedforwardTable(trajectory_id=tid, trial=1,
                                torque=list(np.where(np.arange(n) == 3, np.nan, 0.0)))]
        client.spin_until(lambda: pub.get_subscription_count() >= 1, 10, "the table reader")
        for table in bad:
            pub.publish(table)
            t0 = time.monotonic()
            client.spin_until(lambda t0=t0: time.monotonic() - t0 > 0.3, 5, "delivery")
        # out of range and wrong type, at runtime: rejected with the reason
        set_params = client.node.create_client(SetParameters, "controller/set_parameters")
        assert set_params.wait_for_service(timeout_sec=10)
        call = set_params.call_async(SetParameters.Request(parameters=[
            Parameter(name="watchdog_timeout", value=ParameterValue(
                type=ParameterType.PARAMETER_DOUBLE, double_value=99.0)),
            Parameter(name="max_duration", value=ParameterValue(
                type=ParameterType.PARAMETER_STRING, string_value="long"))]))
        client.spin_until(call.done, 10, "set_parameters")
        results = call.result().results
        assert not results[0].successful and results[0].reason
        assert not results[1].successful and results[1].reason
        # no valid table arrives: both trials run (after the bounded wait) without one
        client.spin_until(lambda: len(client.results) >= 2, 120, "two trials")
        assert [r.table_source for r in client.results] == ["none", "none"]
        assert all(r.complete for r in client.results)
    finally:
        client.destroy()
        codes = stack.stop()
    log = next(p for p in stack.processes if p.name == "controller").output()
    assert "is for trajectory" in log and "samples" in log and "non-finite" in log
    assert codes["controller"] == 0
