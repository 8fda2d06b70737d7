"""Plant and controller as separate processes in lockstep, driven through run_trajectory."""

from __future__ import annotations

import math

import pytest

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.srv import RunTrajectory

pytestmark = pytest.mark.integration
NAN, INF = float("nan"), float("inf")


def request(preset="rest_move", parameters=(), times=(), angles=(), repetitions=1,
            learning=False) -> RunTrajectory.Request:
    return RunTrajectory.Request(preset=preset, parameters=list(parameters),
                                 waypoint_times=list(times), waypoint_angles=list(angles),
                                 repetitions=repetitions, learning=learning)


@pytest.fixture
def stack(ros_context, tmp_path):
    """Start a plant + controller stack (no ILC) for a config; stopped cleanly at the end."""
    started = []

    def start(namespace: str = "", **config) -> StackClient:
        joint = JointStack(ExperimentConfig(mode="lockstep", **config), tmp_path / "logs",
                           namespace=namespace or None, ilc=False)
        client = StackClient(ros_context, namespace)
        started.append((joint, client))
        client.wait_ready(ilc=False, check=joint.check_running)
        return client

    yield start
    for joint, client in started:
        client.destroy()
        codes = joint.stop()
        assert all(code == 0 for code in codes.values()), codes


def test_slow_sine_without_friction_is_tracked_to_005_deg(stack):
    client = stack(friction=False)
    _, trials = client.run(request("sine", [0.3, 0.2, 1.0]), timeout=120)
    assert len(trials) == 1 and trials[0]["complete"]
    assert trials[0]["e_max_deg"] < 0.05, trials


def test_two_lockstep_runs_of_the_same_request_give_identical_results(stack):
    results = []
    for _ in range(2):
        client = stack()
        client.run(request(repetitions=2), timeout=120)
        results.append([(r.trial, r.trajectory_id, r.samples, r.complete, r.e_max, r.e_rms)
                        for r in client.results])
    assert len(results[0]) == 2
    assert results[0] == results[1]
    # The default joint's friction leaves the paper's ~1.8° without learning.
    assert 1.0 < math.degrees(results[0][0][4]) < 3.0


BAD_REQUESTS = [
    (request("rest_move", [NAN, 0.5, 0.0, 1.0, 1.0]), "finite"),
    (request("sine", [INF, 0.5, 2.0]), "finite"),
    (request("waypoints", [], [0.0, 1.0], [0.0, math.radians(200.0)]), "range"),
    (request("rest_move", [0.05, 0.5, 0.0, 1.0, math.radians(90.0)]), "velocity"),
    (request(repetitions=0), "repetitions"),
    (request(repetitions=1_000_000), "repetitions"),
    (request("sine", [0.3, 0.2, 1000.0]), "duration"),
    (request("spiral"), "unknown preset"),
    (request("waypoints", [], [0.0, 1.0, 2.0], [0.0, 0.5]), "waypoint"),
    (request("waypoints", [], [0.0, 2.0, 1.0], [0.0, 0.5, 0.2]), "increasing"),
    (request("waypoints"), "empty"),
]


def test_bad_requests_are_rejected_and_the_node_keeps_serving(stack):
    client = stack()
    for bad, keyword in BAD_REQUESTS:
        future = client.client.call_async(bad)
        client.spin_until(future.done, 10.0, "response")
        response = future.result()
        assert not response.accepted, f"accepted {bad}"
        assert keyword in response.message.lower(), (keyword, response.message)
    _, trials = client.run(request("sine", [0.2, 0.5, 1.0]), timeout=120)
    assert trials and trials[0]["complete"]


def test_two_namespaced_stacks_run_side_by_side_without_crosstalk(stack):
    wrist = stack("/wrist", friction=False)
    elbow = stack("/elbow")
    calls = {}
    for name, client, req in (("wrist", wrist, request("sine", [0.2, 0.5, 1.0])),
                              ("elbow", elbow, request(repetitions=1))):
        future = client.client.call_async(req)
        client.spin_until(future.done, 10.0, f"{name} response")
        assert future.result().accepted, future.result().message
        calls[name] = future.result()
    for client in (wrist, elbow):
        client.spin_until(lambda c=client: len(c.results) >= 1, 120, "the trial result")
    # Each stack reports only its own trajectory, and the physics differ (friction or not).
    assert [r.trajectory_id for r in wrist.results] == [calls["wrist"].trajectory_id]
    assert [r.trajectory_id for r in elbow.results] == [calls["elbow"].trajectory_id]
    assert math.degrees(wrist.results[0].e_max) < 0.05
    assert math.degrees(elbow.results[0].e_max) > 1.0
