"""Run membership: a process without the stack's key drives nothing, teaches nothing.

One lockstep stack (plant, controller, ILC; a key file of its own) serves the module; each
test forgets the learned table and resets the plant first, so that each run starts where a
fresh stack's first run does and a run with a forger can be set against a clean one to the
last bit. The forgers live in this process and publish without the key (a MAC of zeros); the
stack's client has the key and takes only the stack's own results and events.

- a forger with a random source teaches the ILC three trials once the controller is silent;
- a forger answers each trial with a table of the run's exact id, trial and length, inside
  the drive's torque;
- a forger copies the sources it reads: commands for the plant's every step with the
  controller's source, copies of the controller's samples with another error;
- a second controller of the stack (a member) refuses to run while the plant follows the
  first;
- ``plant/reset`` mid-trial aborts the run, the trial is not learned from.
"""

from __future__ import annotations

import contextlib
import json
import math
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import Trigger

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_ilc.ilc_node import CONTROLLER_SILENCE
from pneumatic_joint_msgs.msg import (
    FeedforwardTable,
    PlantState,
    RunEvent,
    TrialResult,
    TrialSample,
    ValveCommand,
)
from pneumatic_joint_msgs.srv import ForgetTable, RunTrajectory
from pneumatic_joint_runtime.topic_qos import LATCHED_QOS, STREAM_PUBLISHER_QOS, TRIAL_QOS
from ros_harness import run_ended

pytestmark = pytest.mark.integration
#: A short rest-move (hold, to 0.4 rad, hold, back, hold): trials of about 1.7 s.
REST_MOVE = [0.4, 0.3, 0.0, 0.4, 0.4]
TRIALS = 2
#: Samples per forged TrialSample chunk, as the controller's default sample_chunk.
FORGED_CHUNK = 50


def learning_request(trials: int = TRIALS) -> RunTrajectory.Request:
    return RunTrajectory.Request(preset=RunTrajectory.Request.PRESET_REST_MOVE,
                                 parameters=REST_MOVE, repetitions=trials, learning=True)


class Stack:
    """The module's stack, its client (with the key) and the calls between runs."""

    def __init__(self, ros_context, tmp_path) -> None:
        self.tables = tmp_path / "tables"
        self.stack = JointStack(ExperimentConfig(mode="lockstep"), tmp_path / "logs",
                                table_dir=self.tables)
        self.client = StackClient(ros_context, key_file=self.stack.key_file)
        node = self.client.node
        self.reset = node.create_client(Trigger, "plant/reset")
        self.forget = node.create_client(ForgetTable, "forget_table")
        self.diagnostics: dict[str, dict[str, str]] = {}
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        self.client.wait_ready(check=self.stack.check_running)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            self.diagnostics[status.name] = {v.key: v.value for v in status.values}

    def refused(self, node: str) -> int:
        """Messages ``node`` refused for their MAC, by its latest diagnostics (-1: none yet)."""
        values = self.diagnostics.get(f"{node}: membership", {})
        return int(values.get("refused_messages", -1))

    def wait_refused(self, node: str, count: int) -> None:
        self.client.spin_until(lambda: self.refused(node) >= count, 60,
                               f"{node} to refuse {count} messages", self.stack.check_running)

    def call(self, service, request):
        self.client.spin_until(service.service_is_ready, 30, f"{service.srv_name}")
        future = service.call_async(request)
        self.client.spin_until(future.done, 30, f"the answer of {service.srv_name}")
        return future.result()

    def fresh(self, trajectory_id: str | None) -> None:
        """The plant at its initial state; the run's table forgotten."""
        if trajectory_id is not None:
            assert self.call(self.forget, ForgetTable.Request(trajectory_id=trajectory_id)) \
                .success
        assert self.call(self.reset, Trigger.Request()).success

    def run(self, request: RunTrajectory.Request, on_result=None):
        """Run ``request`` to its end: (trajectory id, controller source, results, events)."""
        first_result, first_event = len(self.client.results), len(self.client.events)
        response = self.client.start_run(request, check=self.stack.check_running)
        assert response.accepted, response.message
        tid = response.trajectory_id
        seen = first_result

        def ended() -> bool:
            nonlocal seen
            for result in self.client.results[seen:]:
                seen += 1
                if on_result is not None and result.trajectory_id == tid:
                    on_result(result)
            return run_ended(self.client, tid, request.repetitions, first_event=first_event,
                             first_result=first_result)

        self.client.spin_until(ended, 120 + 20 * request.repetitions, "the run's end",
                               self.stack.check_running)
        events = [e for e in self.client.events[first_event:] if e.trajectory_id == tid]
        results = [r for r in self.client.results[first_result:] if r.trajectory_id == tid]
        return tid, events[0].source, results, events

    def table_text(self, trajectory_id: str, trials: int = TRIALS) -> str:
        """The stored table of ``trajectory_id`` once it is learned from ``trials`` trials.

        The ILC persists what it learned from a run's last trial after the run's end event.
        """
        path = self.tables / f"{trajectory_id}.json"

        def learned() -> bool:
            try:
                return json.loads(path.read_text())["trial"] == trials + 1
            except (OSError, ValueError):
                return False

        self.client.spin_until(learned, 30, f"the table learned from trial {trials}")
        return path.read_text()

    def output(self, name: str) -> str:
        return next(p for p in self.stack.processes if p.name == name).output()


@pytest.fixture(scope="module")
def stack(ros_context, tmp_path_factory):
    joint = Stack(ros_context, tmp_path_factory.mktemp("membership"))
    yield joint
    joint.client.destroy()
    codes = joint.stack.stop()
    assert all(code == 0 for code in codes.values()), codes


@pytest.fixture(scope="module")
def clean(stack):
    """A clean learning run of ``TRIALS`` trials from a fresh start: figures, table file."""
    stack.fresh(None)
    tid, _, results, _ = stack.run(learning_request())
    assert [r.trial for r in results] == list(range(1, TRIALS + 1))
    assert all(r.complete and r.foreign_messages == 0 for r in results)
    return {"trajectory_id": tid, "figures": figures(results), "table": stack.table_text(tid),
            "samples": results[0].expected_samples, "names": list(results[0].name),
            "joint_ids": list(results[0].joint_trajectory_id), "ended": time.monotonic()}


def figures(results: list) -> list[tuple]:
    """Each trial's figures, per joint (the one joint's arrays of length 1)."""
    return [(r.trial, r.complete, list(r.name), list(r.e_max), list(r.e_rms),
             list(r.table_source)) for r in results]


class Forger:
    """Publishes the stack's messages without its key (a MAC of zeros), any source it likes."""

    def __init__(self, client: StackClient) -> None:
        node = self.node = client.node
        self.command = node.create_publisher(ValveCommand, "valve_command",
                                             STREAM_PUBLISHER_QOS)
        self.sample = node.create_publisher(TrialSample, "trial_sample", TRIAL_QOS)
        self.result = node.create_publisher(TrialResult, "trial_result", TRIAL_QOS)
        self.event = node.create_publisher(RunEvent, "run_event", LATCHED_QOS)
        self.table = node.create_publisher(FeedforwardTable, "feedforward_table", LATCHED_QOS)
        self.sent = 0

    def publish(self, publisher, msg) -> None:
        publisher.publish(msg)
        self.sent += 1

    def trials(self, source: int, trajectory_id: str, samples: int, names: list[str],
               joint_ids: list[str], count: int) -> None:
        """A learning run of ``count`` complete trials with a large error, as a controller's
        for the joints ``names`` (well formed: only the MAC tells it from one)."""
        self.publish(self.event, RunEvent(
            source=source, event=RunEvent.STARTED, trajectory_id=trajectory_id,
            repetitions=count, samples=samples, tracked_samples=samples, sample_period=1e-3,
            learning=True))
        error, n = 0.1, len(names)  # rad: a table of a newton metre after a few trials
        for trial in range(1, count + 1):
            for k in range(0, samples, FORGED_CHUNK):
                size = n * min(FORGED_CHUNK, samples - k)
                self.publish(self.sample, TrialSample(
                    source=source, trial=trial, k_first=k, count=size // n,
                    trajectory_id=trajectory_id, reference=[0.0] * size,
                    angle=[-error] * size, error=[error] * size,
                    feedforward_torque=[0.0] * size, feedback_torque=[0.0] * size))
            self.publish(self.result, TrialResult(
                source=source, trial=trial, trajectory_id=trajectory_id, name=names,
                joint_trajectory_id=joint_ids, learning=True, samples=samples,
                expected_samples=samples, complete=True, e_max=[error] * n,
                e_rms=[error] * n, table_trial=[trial] * n,
                table_source=[TrialResult.TABLE_MATCHED] * n, start_angle_error=[0.0] * n,
                start_velocity=[0.0] * n))


def test_forged_trials_after_the_controller_fell_silent_teach_nothing(stack, clean):
    tid = clean["trajectory_id"]
    forger = Forger(stack.client)
    # The scenario: the controller silent for longer than the ILC waits before it follows
    # another controller's runs (a forger with a random source is a new controller to it).
    stack.client.spin_until(lambda: time.monotonic() - clean["ended"] > CONTROLLER_SILENCE + 1,
                            CONTROLLER_SILENCE + 30, "the controller's silence")
    before = stack.refused("ilc")
    forger.trials(0x5EED_F00D_0000_0001, tid, clean["samples"], clean["names"],
                  clean["joint_ids"], count=3)
    stack.wait_refused("ilc", before + forger.sent)
    assert stack.table_text(tid) == clean["table"]  # nothing learned, nothing stored
    assert "ignored a trial sample without a valid MAC" in stack.output("ilc")
    assert "ignored a run event without a valid MAC" in stack.output("ilc")


def test_an_exact_forged_table_is_not_applied(stack, clean):
    tid = clean["trajectory_id"]
    stack.fresh(tid)
    forger = Forger(stack.client)
    samples, names = clean["samples"], clean["names"]

    def forge(trial: int) -> None:  # the run's joints, of its length: only the MAC tells it
        forger.publish(forger.table, FeedforwardTable(
            trajectory_id=tid, trial=trial, sample_period=1e-3, law="forged", name=names,
            delay=[1] * len(names), convergence_bound=[0.5] * len(names), samples=samples,
            torque=[1.0] * (samples * len(names))))

    # Each trial's table forged twice: before the ILC's (when the trial before ends) and
    # right after it (when the stack's client sees the ILC's).
    ilc_tables = stack.client.membership.subscription(
        stack.client.node, FeedforwardTable, "feedforward_table",
        lambda table: forge(table.trial) if table.law != "forged" else None, LATCHED_QOS,
        "feedforward table")
    try:
        forge(1)
        tid, _, results, _ = stack.run(learning_request(),
                                       on_result=lambda result: forge(result.trial + 1))
    finally:
        stack.client.node.destroy_subscription(ilc_tables)
    assert figures(results) == clean["figures"]  # to the last bit
    assert stack.table_text(tid) == clean["table"]
    assert sum(r.foreign_messages for r in results) > 0  # the run says it saw them
    assert "ignored a feedforward table without a valid MAC" in stack.output("controller")


def test_a_forger_copying_the_sources_drives_nothing_and_teaches_nothing(stack, clean):
    tid = clean["trajectory_id"]
    stack.fresh(tid)
    forger = Forger(stack.client)
    node = stack.client.node
    controller: list[int] = []

    def on_state(msg: PlantState) -> None:  # the plant's step, with the controller's source
        if controller:
            forger.publish(forger.command, ValveCommand(
                source=controller[0], step=msg.step, mass_flow_1=[0.01] * len(msg.angle),
                mass_flow_2=[-0.01] * len(msg.angle)))

    def on_sample(msg: TrialSample) -> None:  # the controller's samples with another error
        msg.error = [e + 0.05 for e in msg.error]
        forger.publish(forger.sample, msg)

    def on_event(msg: RunEvent) -> None:
        if msg.event == RunEvent.STARTED and not controller:
            controller.append(msg.source)

    subscriptions = [node.create_subscription(PlantState, "plant_state", on_state, 100),
                     node.create_subscription(TrialSample, "trial_sample", on_sample, 1000),
                     stack.client.membership.subscription(node, RunEvent, "run_event", on_event,
                                                          LATCHED_QOS, "run event")]
    try:
        tid, source, results, _ = stack.run(learning_request())
    finally:
        for subscription in subscriptions:
            node.destroy_subscription(subscription)
    assert controller == [source] and forger.sent > 1000
    assert figures(results) == clean["figures"]  # the plant was driven by the controller only
    assert stack.table_text(tid) == clean["table"]  # and the ILC taught by it only
    assert "ignored a command without a valid MAC" in stack.output("plant")


def test_a_second_controller_refuses_to_run_while_the_plant_follows_the_first(stack, clean):
    tid = clean["trajectory_id"]
    stack.fresh(tid)
    first = next(p for p in stack.stack.processes if p.name == "controller")
    other_sources = stack.output("plant").count("ignored a command of source")
    second = first.respawn()  # a member: the same parameters, the same key file
    try:
        # The second controller answers the plant's states too; the plant follows the first.
        stack.client.spin_until(
            lambda: stack.output("plant").count("ignored a command of source") > other_sources,
            30, "the second controller's commands")
        followed: list[int] = []
        node = stack.client.node
        sub = node.create_subscription(PlantState, "plant_state",
                                       lambda msg: followed.append(msg.controller), 10)
        stack.client.spin_until(lambda: followed and followed[-1] != 0, 30, "a plant state")
        node.destroy_subscription(sub)
        # Both offer run_trajectory; a call reaches one of them or both (the middleware's
        # choice): the one the plant follows runs, the other refuses. Call until it runs.
        first_event, first_result = len(stack.client.events), len(stack.client.results)

        def started() -> bool:
            return any(e.trajectory_id == tid and e.event == RunEvent.STARTED
                       for e in stack.client.events[first_event:])

        for _ in range(20):
            future = stack.client.client.call_async(learning_request())
            stack.client.spin_until(future.done, 30, "the answer of run_trajectory")
            answer = future.result()
            if answer.accepted or started():
                break
            assert "the plant follows another controller" in answer.message, answer.message
            with contextlib.suppress(TimeoutError):  # the other may have taken the call too
                stack.client.spin_until(started, 5, "the run's start")
            if started():
                break
        assert started(), "no call reached the controller the plant follows"

        stack.client.spin_until(
            lambda: run_ended(stack.client, tid, TRIALS, first_event=first_event,
                              first_result=first_result),
            120, "the run's end", stack.stack.check_running)
    finally:
        assert second.stop() == 0, second.output()[-3000:]
    events = [e for e in stack.client.events[first_event:] if e.trajectory_id == tid]
    assert len({e.source for e in events}) == 1  # one controller ran
    assert events[0].source == followed[-1]  # the one the plant follows
    assert [e.event for e in events] == [RunEvent.STARTED, RunEvent.FINISHED]
    results = [r for r in stack.client.results if r.trajectory_id == tid][-TRIALS:]
    assert figures(results) == clean["figures"]
    assert stack.table_text(tid) == clean["table"]


def test_a_plant_reset_mid_trial_aborts_the_run_and_teaches_nothing(stack, clean):
    tid = clean["trajectory_id"]
    stack.fresh(tid)
    node = stack.client.node
    progress: list[int] = []
    not_learned = stack.output("ilc").count("trial 1 not learned from")
    sub = node.create_subscription(TrialSample, "trial_sample",
                                   lambda msg: progress.append(msg.k_first + msg.count - 1),
                                   1000)
    first_event, first_result = len(stack.client.events), len(stack.client.results)
    response = stack.client.start_run(learning_request(), check=stack.stack.check_running)
    assert response.accepted, response.message
    stack.client.spin_until(lambda: progress and progress[-1] >= 500, 60, "trial 1 under way")
    node.destroy_subscription(sub)
    assert stack.call(stack.reset, Trigger.Request()).success
    stack.client.spin_until(
        lambda: any(e.trajectory_id == tid and e.event != RunEvent.STARTED
                    for e in stack.client.events[first_event:]), 60, "the run's end")
    end = [e for e in stack.client.events[first_event:] if e.trajectory_id == tid][-1]
    assert end.event == RunEvent.ABORTED and "the plant was reset" in end.message
    stack.client.spin_until(lambda: len(stack.client.results) > first_result, 30,
                            "the cut trial's result")
    cut = stack.client.results[first_result]
    assert (cut.trial, cut.complete) == (1, False)
    assert "the plant was reset" in cut.abort_reason
    assert list(cut.name) == clean["names"] and len(cut.e_max) == len(clean["names"])
    assert all(map(math.isfinite, cut.e_max))
    stack.client.spin_until(
        lambda: stack.output("ilc").count("trial 1 not learned from") > not_learned, 30,
        "the ILC's word on the cut trial")
    assert not (stack.tables / f"{tid}.json").exists()  # forgotten, and nothing learned since
