"""Faults and bad input across process boundaries: the nodes stay up, nothing learned is lost."""

from __future__ import annotations

import json
import signal
import time

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.msg import (
    FeedforwardTable,
    PlantState,
    RunEvent,
    TrialSample,
    ValveCommand,
)
from pneumatic_joint_msgs.srv import ForgetTable, RunTrajectory
from pneumatic_joint_runtime.topic_qos import (
    LATCHED_QOS,
    STREAM_PUBLISHER_QOS,
    STREAM_SUBSCRIPTION_QOS,
)

pytestmark = pytest.mark.integration
JOINT = "joint"  # the nodes' default joint_name: the one joint of a stack without a robot
SINE = RunTrajectory.Request(preset="sine", parameters=[0.3, 0.2, 2.0], repetitions=3,
                             learning=False)


@pytest.fixture
def realtime_stack(ros_context, tmp_path):
    # A loaded machine has scheduling spikes of tens of ms: with the default 20 ms watchdog
    # a trial can abort with the plant alive. The test is about a dead plant.
    stack = JointStack(ExperimentConfig(mode="realtime"), tmp_path / "logs", ilc=False,
                       controller_params={"watchdog_timeout": 0.2})
    client = StackClient(ros_context)
    yield stack, client
    client.destroy()
    stack.stop()


@pytest.mark.serial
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
    # After SIGKILL a new plant still works.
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
    client = StackClient(ros_context, key_file=stack.key_file)
    try:
        client.wait_ready(ilc=False, check=stack.check_running)
        request = RunTrajectory.Request(preset="sine", parameters=[0.2, 0.5, 1.0],
                                        repetitions=2, learning=True)
        response = client.start_run(request)
        tid, n = response.trajectory_id, response.samples
        # A member's tables (the MAC right), wrong in what the controller checks: another
        # trajectory; the one joint's table one sample short (as its sample count says, and
        # against it); non-finite; for another joint; for two joints.
        pub = client.membership.publisher(client.node, FeedforwardTable, "feedforward_table",
                                          LATCHED_QOS)

        def forged(torque, name=(JOINT,), samples=n, trajectory_id=tid) -> FeedforwardTable:
            return FeedforwardTable(trajectory_id=trajectory_id, trial=1, name=list(name),
                                    delay=[0] * len(name), convergence_bound=[0.5] * len(name),
                                    samples=samples, torque=list(torque))

        bad = [forged([0.0] * n, trajectory_id="0123456789abcdef"),
               forged([0.0] * (n - 1), samples=n - 1),
               forged([0.0] * (n - 1)),
               forged(np.where(np.arange(n) == 3, np.nan, 0.0)),
               forged([0.0] * n, name=("elbow",)),
               forged([0.0] * (2 * n), name=(JOINT, "wrist"))]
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
        assert [list(r.name) for r in client.results] == [[JOINT], [JOINT]]
        assert [list(r.table_source) for r in client.results] == [["none"], ["none"]]
        assert all(r.complete for r in client.results)
    finally:
        client.destroy()
        codes = stack.stop()
    log = next(p for p in stack.processes if p.name == "controller").output()
    ignored = "feedforward table for trial 1 ignored: "
    for refusal in ("tables are for trajectory '0123456789abcdef'",
                    f"joint {JOINT}: table has shape ({n - 1},), the trajectory has {n} samples",
                    f"it is for joints ['{JOINT}'] with {n - 1} values ({n} per joint, it "
                    f"says), this robot's joints are ['{JOINT}']",
                    f"joint {JOINT}: table has non-finite values (first at sample 3)",
                    f"it is for joints ['elbow'] with {n} values ({n} per joint, it says), this "
                    f"robot's joints are ['{JOINT}']",
                    f"it is for joints ['{JOINT}', 'wrist'] with {2 * n} values ({n} per joint, "
                    f"it says), this robot's joints are ['{JOINT}']"):
        assert ignored + refusal in log, (refusal, log[-5000:])
    assert codes["controller"] == 0


# It used to fail now and then under load: the relayed samples of trial 2 lagged its result
# by more than the ILC's RESULT_GRACE, which was counted from the result, so the ILC gave
# up on a complete trial ("N of M samples received") and trial 3 ran on "previous". The
# grace now counts from the trial's latest sample.
# One in 10 and (in make soak) one in 100 of trial 1's sample chunks lost, from its second on.
@pytest.mark.parametrize("drop_every", [pytest.param(100, marks=pytest.mark.soak), 10])
def test_lost_trial_samples_are_detected_and_do_not_corrupt_learning(ros_context, tmp_path,
                                                                     drop_every):
    """A fault injector between controller and ILC drops sample chunks of trial 1 only: trial
    1 teaches nothing, trial 2 (complete) learns again, its table drives trial 3."""
    tables = tmp_path / "tables"
    stack = JointStack(ExperimentConfig(mode="lockstep", law="feedback"), tmp_path / "logs",
                       table_dir=tables, ilc=False)
    ilc = NodeProcess("pneumatic_joint_ilc", "ilc", tmp_path / "logs",
                      {"law": "feedback", "table_dir": str(tables),
                       "key_file": str(stack.key_file)},
                      remaps={"trial_sample": "trial_sample_lossy"})
    stack.processes.append(ilc)
    client = StackClient(ros_context, key_file=stack.key_file)
    # The injector is a member: what it passes on carries the stack's MAC.
    relay = client.membership.publisher(client.node, TrialSample, "trial_sample_lossy", 10000)
    passed, dropped = [0], [0]  # trial 1's chunks

    def inject(msg: TrialSample) -> None:
        if msg.trial == 1:
            passed[0] += 1
            if passed[0] % drop_every == 2 % drop_every:
                dropped[0] += 1
                return
        relay.publish(msg)

    client.node.create_subscription(TrialSample, "trial_sample", inject, 10000)
    try:
        client.wait_ready(check=stack.check_running)
        client.spin_until(lambda: relay.get_subscription_count() >= 1, 10, "the ILC's reader")
        tid, trials = client.run(RunTrajectory.Request(
            preset="rest_move", parameters=[0.6, 0.3, 0.0, 0.6, 0.6, 0.4, 0.0],
            repetitions=3, learning=True), timeout=300, check=stack.check_running)
    finally:
        client.destroy()
        codes = stack.stop()
    assert all(code == 0 for code in codes.values()), codes
    assert dropped[0] > 0
    assert [t["complete"] for t, in trials] == [True, True, True]  # the controller's view
    # Every trial got its table: trial 2 the unchanged table of trial 1 (zeros: nothing
    # learned from the lossy trial), trial 3 the one learned from trial 2.
    assert [t["table_source"] for t, in trials] == ["matched", "matched", "matched"]
    log = ilc.output()
    assert "trial 1 not learned from" in log and "missing" in log
    # Learned from trial 2 (and trial 3 if the ILC saved it before it was stopped), never 1.
    learned = [h["trial"] for h in json.loads((tables / f"{tid}.json").read_text())["history"]]
    assert learned[0] == 2 and 1 not in learned, learned


def test_forged_runs_and_results_do_not_crash_or_teach_the_ilc(launch, probe, tmp_path):
    """Forged messages on the ILC's topics, as a user's script on the domain would send them:
    a "started" event of 2^32-1 samples (a 32 GiB table) or a non-hex id, results of another
    size, with infinite figures, for another joint or without figures. Each is ignored with a
    warning; the ILC stays up, learns nothing, and still answers a real run's start with its
    table (of its one joint)."""
    from pneumatic_joint_msgs.msg import TrialResult
    from pneumatic_joint_runtime.topic_qos import TRIAL_QOS

    tables = tmp_path / "tables"
    ilc = launch("pneumatic_joint_ilc", "ilc", params={"table_dir": str(tables)})
    # A member's messages (the MAC right), wrong in what the ILC checks.
    events = probe.member_publisher(RunEvent, "run_event", LATCHED_QOS)
    results = probe.member_publisher(TrialResult, "trial_result", TRIAL_QOS)
    seen: list[FeedforwardTable] = []
    probe.node.create_subscription(FeedforwardTable, "feedforward_table", seen.append,
                                   LATCHED_QOS)
    probe.spin_until(lambda: events.get_subscription_count() > 0
                     and results.get_subscription_count() > 0, 30, "the ILC's subscriptions")
    tid = "0123456789abcdef"
    for forged in (RunEvent(event="started", trajectory_id=tid, repetitions=3,
                            samples=2**32 - 1, sample_period=1e-3, learning=True),
                   RunEvent(event="started", trajectory_id="../../x", repetitions=3,
                            samples=100, sample_period=1e-3, learning=True)):
        events.publish(forged)
        deadline = time.monotonic() + 0.5
        probe.spin_until(lambda end=deadline: time.monotonic() > end, 5)
    real = RunEvent(event="started", trajectory_id=tid, repetitions=3, samples=100,
                    tracked_samples=100, sample_period=1e-3, learning=True)
    events.publish(real)
    probe.spin_until(lambda: any(t.trajectory_id == tid for t in seen), 10, "the table")
    (answer,) = [t for t in seen if t.trajectory_id == tid]
    assert (list(answer.name), answer.samples, len(answer.torque)) == ([JOINT], 100, 100)

    def forged_result(samples=100, name=(JOINT,), e_max=(0.01,), e_rms=(0.005,)):
        return TrialResult(trial=1, trajectory_id=tid, learning=True, samples=samples,
                           expected_samples=samples, complete=True, name=list(name),
                           joint_trajectory_id=[tid] * len(name), e_max=list(e_max),
                           e_rms=list(e_rms))

    for forged in (forged_result(samples=2**32 - 1),
                   forged_result(e_max=(float("inf"),), e_rms=(0.1,)),
                   forged_result(name=("elbow",)),
                   forged_result(e_max=(), e_rms=())):
        results.publish(forged)
    t0 = time.monotonic()
    probe.spin_until(lambda: time.monotonic() - t0 > 1.5, 5)  # past the result grace
    assert ilc.running(), ilc.output()[-3000:]
    output = ilc.output()
    assert "run event ignored" in output and "16 hex digits" in output
    assert output.count("trial result 1 ignored") == 4, output[-3000:]
    for refusal in (f"it is for trajectory '{tid}' of 4294967295 samples",
                    "non-finite figures (e_max",
                    f"it is for joints ['elbow'] with 1 figures, this robot's are ['{JOINT}']",
                    f"it is for joints ['{JOINT}'] with 0 figures"):
        assert f"trial result 1 ignored: {refusal}" in output, (refusal, output[-3000:])
    assert not (tables / f"{tid}.json").exists(), "nothing is learned from a forged trial"
    assert [t.trial for t in seen if t.trajectory_id == tid] == [1]
    # The table of the run in progress cannot be forgotten (the next trial would write it
    # back); once the run has ended it can.
    forget = probe.node.create_client(ForgetTable, "forget_table")
    busy = probe.call(forget, ForgetTable.Request(trajectory_id=tid))
    assert not busy.success and "in use by the run in progress" in busy.message
    events.publish(RunEvent(event="finished", trajectory_id=tid, repetitions=3, samples=100,
                            tracked_samples=100, sample_period=1e-3, learning=True))
    deadline = time.monotonic() + 0.5
    probe.spin_until(lambda: time.monotonic() > deadline, 5)
    assert probe.call(forget, ForgetTable.Request(trajectory_id=tid)).success


def test_malformed_sample_chunks_are_refused_and_their_trials_teach_nothing(launch, probe,
                                                                           tmp_path):
    """A member's chunks of a run's trials that the ILC cannot take: arrays of another length
    than count × joints, samples beyond the trial, a non-finite value. Each is refused with a
    warning that names it; its trial, whole and complete otherwise, teaches nothing (the next
    trial gets the zero table again). The trial after them, of well-formed chunks only, is
    learned from."""
    from pneumatic_joint_control.gain_values import gain_values
    from pneumatic_joint_control.joint_controller import ControllerGains
    from pneumatic_joint_msgs.msg import TrialResult
    from pneumatic_joint_runtime.topic_qos import TRIAL_QOS

    tables = tmp_path / "tables"
    ilc = launch("pneumatic_joint_ilc", "ilc", params={"table_dir": str(tables)})
    events = probe.member_publisher(RunEvent, "run_event", LATCHED_QOS)
    samples = probe.member_publisher(TrialSample, "trial_sample", TRIAL_QOS)
    results = probe.member_publisher(TrialResult, "trial_result", TRIAL_QOS)
    seen: list[FeedforwardTable] = []
    probe.node.create_subscription(FeedforwardTable, "feedforward_table", seen.append,
                                   LATCHED_QOS)
    probe.spin_until(lambda: all(p.get_subscription_count() > 0
                                 for p in (events, samples, results)), 30,
                     "the ILC's subscriptions")
    tid, n, size, error = "0123456789abcdef", 100, 10, 0.01

    def chunk(trial: int, k_first: int, values: int = size, value: float = error):
        return TrialSample(trial=trial, k_first=k_first, count=size, trajectory_id=tid,
                           reference=[0.0] * values, angle=[-value] * values,
                           error=[value] * values, feedforward_torque=[0.0] * values,
                           feedback_torque=[0.05] * values)  # what the law learns from

    malformed = {1: (chunk(1, 20, values=size - 1), "arrays of 9, 9, 9, 9, 9 values for 10 "
                     "samples of 1 joint(s): not count × joints = 10"),
                 2: (chunk(2, 95), "samples k=95..104 beyond the trial's 100"),
                 3: (chunk(3, 50, value=float("nan")), "non-finite value in samples k=50..59")}
    gains = {name: [value] for name, value in gain_values(ControllerGains()).items()}
    events.publish(RunEvent(event="started", trajectory_id=tid, repetitions=4, samples=n,
                            tracked_samples=n, sample_period=1e-3, learning=True, **gains))
    for trial in range(1, 5):
        probe.spin_until(lambda j=trial: any(t.trial == j for t in seen), 30,
                         f"the table of trial {trial}")
        for k in range(0, n, size):
            if trial in malformed and k == 50:
                samples.publish(malformed[trial][0])
            samples.publish(chunk(trial, k))
        results.publish(TrialResult(
            trial=trial, trajectory_id=tid, name=[JOINT], joint_trajectory_id=[tid],
            learning=True, samples=n, expected_samples=n, complete=True, e_max=[error],
            e_rms=[error], table_trial=[trial], table_source=["matched"],
            start_angle_error=[0.0], start_velocity=[0.0]))
    probe.spin_until(lambda: any(t.trial == 5 for t in seen), 30, "the table of trial 5")
    assert ilc.running(), ilc.output()[-3000:]
    output = ilc.output()
    for trial, (msg, reason) in malformed.items():
        assert (f"trial sample chunk of trial {trial} (k from {msg.k_first}) refused: {reason}; "
                "nothing is learned from the trial") in output, (reason, output[-3000:])
        assert f"trial {trial} not learned from: a chunk refused: {reason}" in output
    torque = {t.trial: list(t.torque) for t in seen}
    assert torque[2] == torque[3] == torque[4] == [0.0] * n  # nothing learned from 1 to 3
    assert any(torque[5])  # learned from trial 4
    learned = json.loads((tables / f"{tid}.json").read_text())
    assert [h["trial"] for h in learned["history"]] == [4]


def lockstep_run_results(ros_context, tmp_path, spoof: bool) -> tuple[list, str]:
    """A lockstep plant and controller run a short rest-move twice; with ``spoof`` a probe
    answers every plant state too, with huge flows and a source of its own. Returns the
    trials' (e_max, e_rms) and the plant's log."""
    stack = JointStack(ExperimentConfig(mode="lockstep"), tmp_path / "logs", ilc=False)
    client = StackClient(ros_context, key_file=stack.key_file)
    try:
        client.wait_ready(ilc=False, check=stack.check_running)
        if spoof:  # a member (the stack's key) with a source of its own: a second controller
            publisher = client.membership.publisher(client.node, ValveCommand, "valve_command",
                                                    STREAM_PUBLISHER_QOS)

            def answer(state: PlantState) -> None:
                publisher.publish(ValveCommand(step=state.step, source=1,
                                               mass_flow_1=[1e30], mass_flow_2=[-1e30]))

            client.node.create_subscription(PlantState, "plant_state", answer,
                                            STREAM_SUBSCRIPTION_QOS)
            client.spin_until(lambda: publisher.get_subscription_count() > 0, 30,
                              "the plant hearing the spoofer")
        request = RunTrajectory.Request(preset="rest_move", parameters=[0.4, 0.3, 0.0, 0.4, 0.4],
                                        repetitions=2, learning=False)
        _, trials = client.run(request, timeout=180, check=stack.check_running)
    finally:
        client.destroy()
        codes = stack.stop()
    assert all(code == 0 for code in codes.values()), codes
    plant_log = next(p for p in stack.processes if p.name == "plant").output()
    return [(t["e_max_deg"], t["e_rms_deg"]) for t, in trials], plant_log


def test_spoofed_valve_commands_do_not_drive_the_lockstep_plant(ros_context, tmp_path):
    """A second publisher answering every state first (17.9) is ignored: the run's figures are
    those of a clean run to the last digit, and the plant says what it ignored."""
    clean, _ = lockstep_run_results(ros_context, tmp_path / "clean", spoof=False)
    spoofed, plant_log = lockstep_run_results(ros_context, tmp_path / "spoofed", spoof=True)
    assert len(clean) == 2 and spoofed == clean
    assert "ignored a command of source 0000000000000001" in plant_log
