"""A learning run under hostile traffic: random malformed and forged messages of every type.

A probe on the stack's domain (without the stack's key) publishes, while a lockstep learning
run goes on, a random message of a random type of the stack every few ms: plant states, valve
commands, trial samples, results, run events and tables, each with a random sender id or the
one it read (the plant's, the controller's), values from the plausible to the absurd (NaN,
inf, 1e30, 2³²−1 sizes, steps going back, the run's own trajectory id with the wrong sizes or
trial numbers), per-joint arrays of the right size or a wrong one, the stack's joint names or
others (reversed, too few, too many), tables of the run's exact id, trial, joints and length
within the drive's torque, and commands for the plant's current step with the controller's own
source. A second controller of the stack (a member, with the key) starts beside the first: the
plant does not follow it. The run's per-trial, per-joint errors must equal those of the same
run without any of them to the last digit (lockstep), the table store must hold the run's
tables only (one per joint), with the clean run's values, and every node must stay up and stop
with 0.

Two stacks: the one joint its parameters describe, and a robot of two joints of different
profiles, one with a load (a description file).

The probe starts once the ILC follows the run (it answered the run's start with a table), as
a forger heard first would have been followed before the stack had its key.
"""

from __future__ import annotations

import json
import random

import pytest

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.msg import (
    FeedforwardTable,
    PlantState,
    RunEvent,
    TrialResult,
    TrialSample,
    ValveCommand,
)
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_runtime.topic_qos import LATCHED_QOS, STREAM_PUBLISHER_QOS, TRIAL_QOS
from ros_harness import run_with_probe

pytestmark = pytest.mark.integration
#: A short rest-move (hold, to 0.4 rad, hold, back, hold).
REST_MOVE = [0.4, 0.3, 0.0, 0.4, 0.4]
#: The probe's period, s: six message types at 200 Hz.
PROBE_PERIOD = 0.005
#: A robot of two joints (its description file's text).
PAIR = "name: pair\njoints:\n  - {name: shoulder, profile: default_joint, load: {mass: 0.5, " \
       "length: 0.2}}\n  - {name: hand, profile: hand_axis}\n"


class HostileProbe:
    """Publishes a random forged message of a random type every ``PROBE_PERIOD`` s.

    ``names``: the stack's joints, in its order (the size of a well-formed message's arrays).
    """

    def __init__(self, client: StackClient, seed: int, names: list[str]) -> None:
        self.rng = random.Random(seed)
        self.names = names
        self.sent = 0
        self.trajectory_id = "0" * 16
        self.samples = 1
        self.controller = 0  # the run's controller's source, copied
        self.state: PlantState | None = None  # the plant's latest state, copied
        node = client.node
        node.create_subscription(PlantState, "plant_state", self._on_state, 10)
        self.publishers = {
            PlantState: node.create_publisher(PlantState, "plant_state", STREAM_PUBLISHER_QOS),
            ValveCommand: node.create_publisher(ValveCommand, "valve_command",
                                                STREAM_PUBLISHER_QOS),
            TrialSample: node.create_publisher(TrialSample, "trial_sample", TRIAL_QOS),
            TrialResult: node.create_publisher(TrialResult, "trial_result", TRIAL_QOS),
            RunEvent: node.create_publisher(RunEvent, "run_event", LATCHED_QOS),
            FeedforwardTable: node.create_publisher(FeedforwardTable, "feedforward_table",
                                                    LATCHED_QOS),
        }
        self._timer = None
        self._node = node
        self.on_start = lambda: None  # what else starts with the probe

    def _on_state(self, msg: PlantState) -> None:
        self.state = msg

    def start(self, trajectory_id: str, samples: int, controller: int) -> None:
        self.trajectory_id, self.samples, self.controller = trajectory_id, samples, controller
        self.on_start()
        self._timer = self._node.create_timer(PROBE_PERIOD, self.publish_one)

    def stop(self) -> None:
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
            self._timer = None

    # --- random values ----------------------------------------------------------------------
    def _float(self) -> float:
        return self.rng.choice([float("nan"), float("inf"), -float("inf"), 1e30, -1e30, 0.0,
                                self.rng.uniform(-3.0, 3.0)])

    def _size(self) -> int:
        """A per-joint array's size: one value per joint half the time, else a wrong one."""
        n = len(self.names)
        return n if self.rng.random() < 0.5 else self.rng.choice([0, n - 1, n + 1, 7])

    def _floats(self) -> list[float]:
        return [self._float() for _ in range(self._size())]

    def _names(self) -> list[str]:
        """The stack's joint names half the time, else others."""
        if self.rng.random() < 0.5:
            return list(self.names)
        return self.rng.choice([self.names[::-1], self.names[:-1], [*self.names, "extra"],
                                ["a", "b", "c"]])

    def _count(self) -> int:
        return self.rng.choice([0, 1, self.samples - 1, self.samples, self.samples + 1,
                                2**32 - 1, self.rng.randrange(2**32)])

    def _id(self) -> str:
        return self.rng.choice([self.trajectory_id, f"{self.rng.getrandbits(64):016x}",
                                "../../etc/passwd", "", "Z" * 16])

    def _source(self) -> int:
        copied = [s for s in (self.controller, self.state and self.state.source) if s]
        return self.rng.choice([self.rng.getrandbits(64), *copied])

    # --- the messages -----------------------------------------------------------------------
    def publish_one(self) -> None:
        kind = self.rng.choice(list(self.publishers))
        forge = {PlantState: self._plant_state, ValveCommand: self._valve_command,
                 TrialSample: self._trial_sample, TrialResult: self._trial_result,
                 RunEvent: self._run_event, FeedforwardTable: self._feedforward_table}[kind]
        self.publishers[kind].publish(forge())
        self.sent += 1

    def _plant_state(self) -> PlantState:
        return PlantState(source=self._source(), step=self.rng.randrange(2**40),
                          name=self._names(), angle=self._floats(), velocity=self._floats(),
                          pressure_1=self._floats(), pressure_2=self._floats(),
                          command_age=self.rng.randrange(2**32),
                          timing_mode=self.rng.randrange(256))

    def _valve_command(self) -> ValveCommand:
        if self.state is not None and self.rng.random() < 0.5:  # the step due, as the controller
            n = len(self.names)
            return ValveCommand(source=self.controller, step=self.state.step,
                                mass_flow_1=[self.rng.uniform(-0.01, 0.01) for _ in range(n)],
                                mass_flow_2=[self.rng.uniform(-0.01, 0.01) for _ in range(n)])
        return ValveCommand(source=self._source(), step=self.rng.randrange(2**40),
                            mass_flow_1=self._floats(), mass_flow_2=self._floats())

    def _trial_sample(self) -> TrialSample:
        """A chunk: its count of samples of every joint half the time, else another size."""
        count = self.rng.choice([0, 1, 50, self.samples, 2**32 - 1])
        n = len(self.names) * min(count, 50)
        if self.rng.random() < 0.5:
            n = self.rng.choice([0, n - 1, n + 1, 7])
        return TrialSample(source=self._source(), trial=self.rng.randrange(1, 25),
                           k_first=self._count(), count=count, trajectory_id=self._id(),
                           **{name: [self._float() for _ in range(max(n, 0))]
                              for name in ("reference", "angle", "error", "feedforward_torque",
                                           "feedback_torque")})

    def _trial_result(self) -> TrialResult:
        n = self._size()
        return TrialResult(source=self._source(), trial=self.rng.randrange(0, 25),
                           trajectory_id=self._id(), name=self._names(),
                           joint_trajectory_id=[self._id() for _ in range(n)],
                           learning=self.rng.random() < 0.5, samples=self._count(),
                           expected_samples=self._count(), complete=self.rng.random() < 0.5,
                           e_max=self._floats(), e_rms=self._floats(),
                           table_trial=[self.rng.randrange(25) for _ in range(n)],
                           table_source=[self.rng.choice(["none", "matched", "x"])
                                         for _ in range(n)],
                           start_angle_error=self._floats(), start_velocity=self._floats())

    def _run_event(self) -> RunEvent:
        return RunEvent(source=self._source(),
                        event=self.rng.choice([RunEvent.STARTED, RunEvent.FINISHED,
                                               RunEvent.STOPPED, RunEvent.ABORTED, "?"]),
                        trajectory_id=self._id(), repetitions=self._count(),
                        samples=self._count(), tracked_samples=self._count(),
                        sample_period=self.rng.choice([1e-3, 0.0, float("nan"), 1.0]),
                        learning=self.rng.random() < 0.5)

    def _feedforward_table(self) -> FeedforwardTable:
        length = self.rng.choice([0, 1, self.samples - 1, self.samples, self.samples + 1])
        names = self._names()
        torque = [self.rng.uniform(-1.0, 1.0) for _ in range(length * len(names))]
        if length == self.samples and torque and self.rng.random() < 0.5:
            torque[self.rng.randrange(len(torque))] = self.rng.choice(
                [float("nan"), 1e6, -1e30])
        # Otherwise of the run's joints and length within the torque limit: only the MAC
        # tells it (or a claimed length that is not the table's).
        samples = length if self.rng.random() < 0.8 else self.rng.choice([0, 2**31])
        return FeedforwardTable(trajectory_id=self._id(), trial=self.rng.randrange(0, 25),
                                sample_period=1e-3, law="forged", name=names,
                                delay=[self.rng.randrange(100) for _ in names],
                                convergence_bound=[self._float() for _ in names],
                                samples=samples, torque=torque)


def learning_run(ros_context, tmp_path, robot: str | None, trials: int, hostile: bool) -> dict:
    """A lockstep learning run of ``trials`` trials of ``robot`` (None: the one joint of the
    parameters; else a description's text), with the probe and a second controller or
    without."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    robot_file = None
    if robot is not None:
        robot_file = tmp_path / "robot.yaml"
        robot_file.write_text(robot)
    config = ExperimentConfig(mode="lockstep", robot=None if robot_file is None
                              else str(robot_file))
    names = [joint.name for joint in config.joint_robot().joints]
    stack = JointStack(config, tmp_path / "logs", table_dir=tmp_path / "tables")
    client = StackClient(ros_context, key_file=stack.key_file)
    probe = HostileProbe(client, seed=trials, names=names) if hostile else None
    if hostile:  # with the probe, a second controller: a member, as the stack's first
        controller = next(p for p in stack.processes if p.name == "controller")
        probe.on_start = lambda: stack.processes.append(controller.respawn())
    tables: list[FeedforwardTable] = []
    client.node.create_subscription(FeedforwardTable, "feedforward_table", tables.append,
                                    LATCHED_QOS)
    try:
        request = RunTrajectory.Request(preset=RunTrajectory.Request.PRESET_REST_MOVE,
                                        parameters=REST_MOVE, repetitions=trials,
                                        learning=True)
        tid, source = run_with_probe(client, stack, request, tables, probe)
    finally:
        client.destroy()
        codes = stack.stop()
    assert all(code == 0 for code in codes.values()), codes
    ours = [r for r in client.results if r.trajectory_id == tid and r.source == source]
    store = tmp_path / "tables"
    stored = sorted(str(p.relative_to(store)) for p in store.rglob("*") if p.is_file())
    logs: dict[str, str] = {}
    for process in stack.processes:  # the second controller's after the first's
        logs[process.name] = logs.get(process.name, "") + process.output()
    return {"names": names,
            "figures": [(r.trial, r.complete, list(r.name), list(r.e_max), list(r.e_rms),
                         list(r.table_source)) for r in ours],
            "tables": stored,
            "learned": {path: json.loads((store / path).read_text())["torque"]
                        for path in stored},
            "results": [r for r in client.results if r.trajectory_id == tid],
            "trajectory_id": tid,
            "sent": probe.sent if probe is not None else 0,
            "logs": logs}


def check_hostile_run(ros_context, tmp_path, robot: str | None, trials: int) -> None:
    clean = learning_run(ros_context, tmp_path / "clean", robot, trials, hostile=False)
    hostile = learning_run(ros_context, tmp_path / "hostile", robot, trials, hostile=True)
    names = clean["names"]
    assert len(names) == (1 if robot is None else 2)
    assert len(clean["figures"]) == trials and all(f[1] for f in clean["figures"])
    assert all(f[2] == names and len(f[3]) == len(f[4]) == len(f[5]) == len(names)
               for f in clean["figures"])  # every joint's figures, in the robot's order
    assert hostile["figures"] == clean["figures"]  # to the last bit
    assert hostile["sent"] > 100 * trials
    # One table per joint (the one joint's in the store itself, a robot's in one directory
    # per joint), of the run only.
    tid = clean["trajectory_id"]
    assert hostile["tables"] == clean["tables"] == sorted(
        [f"{tid}.json"] if robot is None else [f"{name}/{tid}.json" for name in names])
    assert hostile["learned"] == clean["learned"]  # nothing of the forgers is stored
    # Every result the stack's client took is the run's controller's: no forged one, no
    # second controller's.
    assert len(hostile["results"]) == trials
    logs = hostile["logs"]
    assert "ignored a command without a valid MAC" in logs["plant"]
    assert "ignored a plant state without a valid MAC" in logs["controller"]
    assert "ignored a feedforward table without a valid MAC" in logs["controller"]
    assert "ignored a trial sample without a valid MAC" in logs["ilc"]
    assert "ignored a command of source" in logs["plant"]  # the second controller's


@pytest.mark.parametrize("robot", [None, PAIR], ids=["one_joint", "robot_of_two"])
def test_a_short_learning_run_is_untouched_by_hostile_traffic(ros_context, tmp_path, robot):
    check_hostile_run(ros_context, tmp_path, robot, trials=3)


@pytest.mark.soak
@pytest.mark.timeout(1800)
def test_a_20_trial_learning_run_is_untouched_by_hostile_traffic(ros_context, tmp_path):
    check_hostile_run(ros_context, tmp_path, None, trials=20)
