"""A robot's learning run under hostile traffic: forged robot messages of every type.

As ``test_hostile_traffic`` for a robot's stack: a probe publishes a random robot message
(state, valve command, trial sample, result, table, run event) every few ms, with random
sender ids, arrays of the wrong sizes and absurd values; tables of the run's own id with the
wrong joints, sizes or values. None has the stack's MAC: every one is refused unread. The
run's per-joint figures must equal a clean run's to the last bit and every node must stop
with 0.
"""

from __future__ import annotations

import random

import pytest

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.msg import (
    RobotFeedforwardTable,
    RobotState,
    RobotTrialResult,
    RobotTrialSample,
    RobotValveCommand,
    RunEvent,
)
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_runtime.topic_qos import LATCHED_QOS, STREAM_PUBLISHER_QOS, TRIAL_QOS
from ros_harness import run_with_probe

pytestmark = pytest.mark.integration
ROBOT = "name: pair\njoints:\n  - {name: shoulder, profile: default_joint, load: {mass: 0.5, " \
        "length: 0.2}}\n  - {name: hand, profile: hand_axis}\n"
NAMES = ["shoulder", "hand"]
PROBE_PERIOD = 0.005


class RobotProbe:
    def __init__(self, client: StackClient) -> None:
        self.rng = random.Random(1)
        self.sent, self.trajectory_id, self.samples = 0, "0" * 16, 1
        node = client.node
        self.publishers = {
            "state": node.create_publisher(RobotState, "robot_state", STREAM_PUBLISHER_QOS),
            "command": node.create_publisher(RobotValveCommand, "robot_valve_command",
                                             STREAM_PUBLISHER_QOS),
            "sample": node.create_publisher(RobotTrialSample, "robot_trial_sample", TRIAL_QOS),
            "result": node.create_publisher(RobotTrialResult, "robot_trial_result", TRIAL_QOS),
            "event": node.create_publisher(RunEvent, "run_event", LATCHED_QOS),
            "table": node.create_publisher(RobotFeedforwardTable, "robot_feedforward_table",
                                           LATCHED_QOS)}
        self._node, self._timer = node, None

    def start(self, trajectory_id: str, samples: int, _controller: int) -> None:
        self.trajectory_id, self.samples = trajectory_id, samples
        self._timer = self._node.create_timer(PROBE_PERIOD, self.publish_one)

    def stop(self) -> None:
        self._node.destroy_timer(self._timer)

    def _floats(self) -> list[float]:
        return [self.rng.choice([float("nan"), float("inf"), 1e30, 0.0, self.rng.uniform(-3, 3)])
                for _ in range(self.rng.choice([0, 1, 2, 3, 7]))]

    def _names(self) -> list[str]:
        return self.rng.choice([NAMES, NAMES[::-1], ["shoulder"], [], ["a", "b", "c"]])

    def publish_one(self) -> None:
        kind = self.rng.choice(list(self.publishers))
        r, source = self.rng, self.rng.getrandbits(64)
        if kind == "state":
            msg = RobotState(source=source, step=r.randrange(2**40), name=self._names(),
                             angle=self._floats(), velocity=self._floats(),
                             pressure_1=self._floats(), pressure_2=self._floats())
        elif kind == "command":
            msg = RobotValveCommand(source=source, step=r.randrange(2**40),
                                    mass_flow_1=self._floats(), mass_flow_2=self._floats())
        elif kind == "sample":
            msg = RobotTrialSample(source=source, trial=r.randrange(1, 5),
                                   k=r.randrange(self.samples + 2),
                                   trajectory_id=self.trajectory_id, reference=self._floats(),
                                   angle=self._floats(), error=self._floats(),
                                   feedforward_torque=self._floats(),
                                   feedback_torque=self._floats())
        elif kind == "result":
            msg = RobotTrialResult(source=source, trial=r.randrange(5),
                                   trajectory_id=self.trajectory_id, name=self._names(),
                                   learning=True, samples=self.samples,
                                   expected_samples=self.samples, complete=True,
                                   e_max=self._floats(), e_rms=self._floats())
        elif kind == "event":
            msg = RunEvent(source=source, event=r.choice([RunEvent.STARTED, RunEvent.ABORTED]),
                           trajectory_id=self.trajectory_id, repetitions=r.randrange(5),
                           samples=self.samples, tracked_samples=self.samples,
                           sample_period=1e-3, learning=True)
        else:  # the run's id and next trials, with wrong joints, sizes or values
            samples = r.choice([self.samples, self.samples - 1, 0, 2**31])
            torque = [r.uniform(-0.1, 0.1) for _ in range(min(samples, self.samples) * 2)]
            if torque and samples == self.samples:
                torque[r.randrange(len(torque))] = r.choice([float("nan"), 1e6])
            msg = RobotFeedforwardTable(trajectory_id=self.trajectory_id,
                                        trial=r.randrange(1, 5), sample_period=1e-3,
                                        law="forged", name=self._names(), samples=samples,
                                        torque=torque)
        self.publishers[kind].publish(msg)
        self.sent += 1


def robot_run(ros_context, tmp_path, hostile: bool) -> dict:
    robot = tmp_path / "pair.yaml"
    robot.parent.mkdir(parents=True, exist_ok=True)
    robot.write_text(ROBOT)
    stack = JointStack(ExperimentConfig(mode="lockstep", robot=str(robot)), tmp_path / "logs",
                       table_dir=tmp_path / "tables")
    client = StackClient(ros_context, robot=True)
    probe = RobotProbe(client) if hostile else None
    tables: list[RobotFeedforwardTable] = []
    client.node.create_subscription(RobotFeedforwardTable, "robot_feedforward_table",
                                    tables.append, LATCHED_QOS)
    try:
        request = RunTrajectory.Request(preset=RunTrajectory.Request.PRESET_REST_MOVE,
                                        parameters=[0.3, 0.3, 0.0, 0.3, 0.3], repetitions=3,
                                        learning=True)
        tid, source = run_with_probe(client, stack, request, tables, probe)
    finally:
        client.destroy()
        codes = stack.stop()
    assert all(code == 0 for code in codes.values()), codes
    ours = [r for r in client.results if r.trajectory_id == tid and r.source == source]
    return {"figures": [(r.trial, r.complete, list(r.e_max), list(r.e_rms),
                         list(r.table_source)) for r in ours],
            "sent": probe.sent if probe is not None else 0,
            "logs": {p.name: p.output() for p in stack.processes}}


def test_a_robots_learning_run_is_untouched_by_hostile_traffic(ros_context, tmp_path):
    clean = robot_run(ros_context, tmp_path / "clean", hostile=False)
    hostile = robot_run(ros_context, tmp_path / "hostile", hostile=True)
    assert len(clean["figures"]) == 3 and all(f[1] for f in clean["figures"])
    assert hostile["figures"] == clean["figures"]  # to the last bit
    assert hostile["sent"] > 300
    logs = hostile["logs"]
    assert "ignored a command without a valid MAC" in logs["robot_plant"]
    assert "ignored a plant state without a valid MAC" in logs["robot_controller"]
    assert "ignored a feedforward table without a valid MAC" in logs["robot_controller"]
