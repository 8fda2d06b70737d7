"""Each node stopped (SIGINT) and killed (SIGKILL) in the middle of a trial, then started again.

Real node executables as separate processes on the session's ROS domain (launch-free, see
``ros_harness.py``). To keep the file cheap, one stack per node takes both faults, one after
the other (SIGINT first, then SIGKILL of the node started after it; in the learning cases
each on a trajectory of its own, so that both start from the same state of learning); short
trajectories, and lockstep where the question allows: only the plant case needs realtime (its
watchdog is a wall-clock matter).

- plant gone (realtime): the controller's watchdog closes the valves and aborts the trial; the
  ILC learns nothing from it (what it publishes and what it persisted do not change); a new
  plant works;
- ILC restarted (lockstep): it reloads its persisted tables and the error falls on from where
  it was;
- controller restarted (lockstep): the ILC keeps its tables; a new run starts on the learned
  table and learns on;
- recorder stopped with SIGINT: the bag is complete up to the signal; SIGKILLed: no summary and
  no metadata.yaml, and what a linear MCAP read recovers is a gap-free prefix of the stream;
- after every SIGKILL the node started again works. (The stack's Fast DDS profile uses no
  shared memory, so a killed node leaves no segment in /dev/shm behind: checked for every node
  stopped here.)
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import re
import signal
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from std_srvs.srv import Trigger

from pneumatic_joint_bringup.domain import own_domain
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_bringup.stack import (
    JointStack,
    StackClient,
    recorder_connected,
    subscribed_by,
)
from pneumatic_joint_control.trajectory_request import from_request
from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_ilc.table_store import TableRecord, TableStore
from pneumatic_joint_msgs.msg import FeedforwardTable, RunEvent, TrialSample, ValveCommand
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_recorder.bag_writer import DEFAULT_CHUNK_SIZE
from pneumatic_joint_runtime.topic_qos import STREAM_SUBSCRIPTION_QOS
from ros_harness import fastdds_shm_files, new_context

pytestmark = pytest.mark.integration

# rest_move: 0 -> 0.3 rad -> 0 in 0.8 s (0.25 s moves). The feedback-error law cuts its error
# by about half per trial over the first three trials, so four short trials show the trend.
SHORT = [0.25, 0.05, 0.0, 0.15, 0.3, 0.1, 0.0]
MIRRORED = [0.25, 0.05, 0.0, 0.15, -0.3, 0.1, 0.0]  # the same to -0.3 rad: another trajectory
REST = 0.1  # s of rest before each trial (the default 0.5 s only costs time here)
PHASES = ((signal.SIGINT, SHORT), (signal.SIGKILL, MIRRORED))
TABLES_SEEN = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def short_run(repetitions: int, learning: bool = True,
              parameters=SHORT) -> RunTrajectory.Request:
    return RunTrajectory.Request(preset="rest_move", parameters=parameters,
                                 repetitions=repetitions, learning=learning)


def expected_code(sig: int) -> int:
    return 0 if sig == signal.SIGINT else -sig


@dataclass
class Stopped:
    """A node stopped by a test: its exit code and the process."""

    code: int
    process: NodeProcess

    def check(self, sig: int) -> None:
        assert self.code == expected_code(sig), self.process.output()[-2000:]


def stop_process(stack: JointStack, process: NodeProcess, sig: int) -> Stopped:
    """Stop a node process of ``stack`` with ``sig`` and take it out. The node, alive until
    now, used no shared memory (``pneumatic_joint_bringup/config/fastdds_loopback.xml``): a
    SIGKILL leaves none behind."""
    shm = fastdds_shm_files(process.pid)
    assert not shm, f"{process.name} uses Fast DDS shared memory: {sorted(shm)}"
    code = process.stop(sig)
    stack.processes.remove(process)
    return Stopped(code, process)


def stop_node(stack: JointStack, name: str, sig: int) -> Stopped:
    """Stop node ``name`` of ``stack`` with ``sig`` and take it out."""
    return stop_process(stack, next(p for p in stack.processes if p.name == name), sig)


def replace(stack: JointStack, name: str, sig: int) -> tuple[Stopped, NodeProcess]:
    """Stop node ``name`` of ``stack`` with ``sig`` and start it again."""
    stopped = stop_node(stack, name, sig)
    new = stopped.process.respawn()
    stack.processes.append(new)
    return stopped, new


class History:
    """The learning history persisted for a trajectory, read again when tables came."""

    def __init__(self, tables: Path) -> None:
        self.tables = tables
        self._seen = -1
        self._trials: list[int] = []

    def trials(self, tid: str, tables_seen: int) -> list[int]:
        if tables_seen != self._seen and (self.tables / f"{tid}.json").exists():
            self._seen = tables_seen
            self._trials = [h["trial"] for h in stored(self.tables, tid)["history"]]
        return self._trials


class Progress:
    """The (trial, k) of the latest trial sample of a trajectory (the last of the latest
    TrialSample chunk); subscribed only while needed. A queue of one: a starved test sees the
    newest chunk, not a backlog of old ones (with a deep queue it once saw k = 160 while the
    controller was past k = 600)."""

    def __init__(self, client: StackClient, tid: str) -> None:
        self.client, self.tid = client, tid
        self.trial, self.k = 0, -1
        self._sub = client.node.create_subscription(TrialSample, "trial_sample", self._on, 1)

    def _on(self, msg: TrialSample) -> None:
        if msg.trajectory_id == self.tid:
            self.trial, self.k = msg.trial, msg.k_first + msg.count - 1

    def reached(self, trial: int, k: int) -> bool:
        return (self.trial, self.k) >= (trial, k)

    def close(self) -> None:
        self.client.node.destroy_subscription(self._sub)


class TablesSeen(list):
    """The FeedforwardTables the test process receives, in order."""

    def __init__(self, client: StackClient) -> None:
        super().__init__()
        self._sub = client.node.create_subscription(FeedforwardTable, "feedforward_table",
                                                    self.append, TABLES_SEEN)

    def connected(self) -> bool:
        """Connected to a table publisher (before that, all but its latest table are lost)."""
        return self._sub.get_publisher_count() > 0


def stored(tables: Path, tid: str) -> dict:
    return json.loads((tables / f"{tid}.json").read_text())


def results_of(client: StackClient, tid: str) -> list:
    return [r for r in client.results if r.trajectory_id == tid]


def spin_for(client: StackClient, seconds: float, what: str) -> None:
    t0 = time.monotonic()
    client.spin_until(lambda: time.monotonic() - t0 > seconds, seconds + 5, what)


def call_stop(client: StackClient) -> None:
    """The controller's stop service: ends the run (a running trial aborted)."""
    stop = client.node.create_client(Trigger, "controller/stop")
    assert stop.wait_for_service(timeout_sec=10)
    future = stop.call_async(Trigger.Request())
    client.spin_until(future.done, 10, "the stop service")
    assert future.result().success
    client.node.destroy_client(stop)


def only(values):
    """The one joint's value of a per-joint array field: the stacks here are of one joint, so
    each such array of theirs has exactly one value (anything else fails here)."""
    (value,) = values
    return value


def zero_flow(f1, f2) -> bool:
    """Whether a valve command's flows, one per joint, are the one joint's zero flows."""
    return list(f1) == [0.0] and list(f2) == [0.0]


def degrees(values) -> list[float]:
    return [round(math.degrees(v), 4) for v in values]


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def lockstep_stack(tmp_path: Path, **controller_params) -> tuple[JointStack, Path]:
    tables = tmp_path / "tables"
    return JointStack(ExperimentConfig(mode="lockstep", law="feedback", rest_time=REST),
                      tmp_path / "logs", table_dir=tables,
                      controller_params=controller_params), tables


# --- plant -----------------------------------------------------------------------------------
# The controller's watchdog_timeout: its default, 20 ms, and 100 ms in the default test run.
# On a loaded machine the states can pause for tens of ms with the plant alive (docs/design.md,
# known limits): with 20 ms, runs would abort before the plant is stopped, so the 20 ms case
# runs in `make soak`. A run aborted with the plant alive is started again (MAX_ATTEMPTS).
WATCHDOGS = [pytest.param(0.1, id="watchdog_100ms"),
             pytest.param(0.02, id="watchdog_20ms", marks=pytest.mark.soak)]
# The bound on the time from the arrival of the plant's last state (the controller's first
# command answering it) to its first zero-flow command, beyond the watchdog time: a cycle of
# the 1 kHz loop plus the scheduler's delay (late cycles of tens of ms on a loaded machine).
WATCHDOG_SLACK = 0.05
MAX_ATTEMPTS = 4


class ValveWatch:
    """The controller's valve commands around the plant's death. Each command carries the step
    of the newest plant state the controller has: after the plant's last state, all do. (A
    queue of 10 s of commands: under load this process takes them late, none may be lost.)"""

    def __init__(self, client: StackClient) -> None:
        self.client = client
        self.commands: list[tuple[float, int, list[float], list[float]]] = []
        self._sub = client.node.create_subscription(ValveCommand, "valve_command", self._on,
                                                    10000)

    def _on(self, msg: ValveCommand) -> None:
        self.commands.append((stamp_s(msg), msg.step, list(msg.mass_flow_1),
                              list(msg.mass_flow_2)))

    def closed_after(self) -> tuple[float, float, list]:
        """(seconds from the last state's arrival to the first zero-flow command, the longest
        pause of the controller's 1 kHz commands in between, the commands from that on)."""
        last_step = self.commands[-1][1]
        first = next(i for i, c in enumerate(self.commands) if c[1] == last_step)
        zero = next(i for i, c in enumerate(self.commands)
                    if i >= first and zero_flow(c[2], c[3]))
        stamps = [c[0] for c in self.commands[first:zero + 1]]
        pause = max((b - a for a, b in itertools.pairwise(stamps)), default=0.0)
        return self.commands[zero][0] - self.commands[first][0], pause, self.commands[zero:]

    def close(self) -> None:
        if self._sub is not None:
            self.client.node.destroy_subscription(self._sub)
            self._sub = None


def aborted_events(client: StackClient) -> int:
    return sum(e.event == "aborted" for e in client.events)


def seed_table(tables: Path) -> tuple[str, Path]:
    """A learned table of SHORT, persisted before the ILC starts (what it is does not matter:
    the test is that an aborted trial does not change it)."""
    traj = from_request("rest_move", SHORT, [], [], load_profile("default_joint"), 1e-3, 120.0)
    n = traj.samples
    record = TableRecord(trajectory_id=traj.trajectory_id, trial=2, sample_period=1e-3,
                         delay=8, law="feedback", torque=0.1 * np.sin(np.pi * np.arange(n) / n),
                         history=[{"trial": 1, "e_max": 0.05, "e_rms": 0.02,
                                   "convergence_bound": 0.5}])
    return traj.trajectory_id, TableStore(tables).save(record)


def into_trial(client: StackClient, stack: JointStack, seen: list, tid: str,
               spurious: list) -> ValveWatch | None:
    """Start a run and spin 0.3 s into trial 1 (it lasts 0.8 s); None if the watchdog tripped
    meanwhile with the plant alive (see WATCHDOGS: not the case under test)."""
    tables_seen, aborts = len(seen), aborted_events(client)
    # A 1 kHz subscription costs CPU: only for the run, but from its start (a new
    # subscription takes a while to match under load).
    watch = ValveWatch(client)
    response = client.start_run(short_run(2))
    assert response.accepted, response.message
    assert response.trajectory_id == tid
    # Trial 1 starts when the ILC's table for it (the seeded one) arrives.
    client.spin_until(lambda: len(seen) > tables_seen or aborted_events(client) > aborts, 30,
                      "the table of trial 1", stack.check_running)
    t0 = time.monotonic()
    client.spin_until(lambda: time.monotonic() - t0 > 0.3 or aborted_events(client) > aborts,
                      5, "0.3 s of trial 1")
    if aborted_events(client) == aborts:
        return watch
    watch.close()
    spurious.append(client.events[-1].message)
    spin_for(client, 0.3, "the aborted run's last messages")
    return None


def plant_gone(client: StackClient, stack: JointStack, seen: list, sig: int,
               tid: str) -> dict:
    """Stop the plant with ``sig`` 0.3 s into trial 1, wait for the abort and the ILC's
    answer, start a new plant; what was observed."""
    spurious: list[str] = []
    for _ in range(MAX_ATTEMPTS):
        results, aborts = len(client.results), aborted_events(client)
        watch = into_trial(client, stack, seen, tid, spurious)
        if watch is None:
            continue
        known = len(seen)
        stopped = stop_node(stack, "plant", sig)
        stopped.check(sig)
        client.spin_until(lambda a=aborts: aborted_events(client) > a, 10,
                          f"the run aborted after the plant's {sig.name}")
        # The aborted trial's result follows the event; none if the watchdog had tripped in
        # the approach (with the plant alive, after into_trial looked: the case below).
        with contextlib.suppress(TimeoutError):
            client.spin_until(lambda r=results: len(client.results) > r, 2, "the result")
        if len(client.results) > results:
            after = client.results[-1].trial + 1
            client.spin_until(lambda k=known, j=after: any(t.trial == j for t in seen[k:]), 10,
                              "the ILC's answer to the aborted trial")
        # 0.2 s more of the controller's commands after the abort, by their stamps (the
        # controller's wall clock, as the event's): under load this process takes the 1 kHz
        # stream hundreds of ms late, the commands still queued in its subscription.
        more = stamp_s([e for e in client.events if e.event == "aborted"][-1]) + 0.2
        client.spin_until(lambda w=watch, t=more: bool(w.commands) and w.commands[-1][0] >= t,
                          30, "more zero-flow commands")
        watch.close()
        # A new plant (after the SIGKILL too): the controller takes its states once its
        # commands answer fresh steps again (until then the watchdog would abort a run at once).
        stack.processes.append(stopped.process.respawn())
        steps: set[int] = set()
        sub = client.node.create_subscription(ValveCommand, "valve_command",
                                              lambda msg, steps=steps: steps.add(msg.step), 1000)
        client.spin_until(lambda steps=steps: len(steps) > 20, 30,
                          "the controller on the new plant", stack.check_running)
        client.node.destroy_subscription(sub)
        latency, pause, closed = watch.closed_after()
        if len(client.results) == results:
            spurious.append(f"{client.events[-1].message} (in the approach)")
            continue  # not the case under test. Again, with the new plant.
        first = client.results[results]
        if first.trial != 1 or not first.abort_reason.startswith("watchdog"):
            # Trial 1 had ended before the signal took effect (a loaded machine delays this
            # test's steps): not the case under test. Again, with the new plant.
            spurious.append(f"trial 1 ended first ({first.abort_reason or 'complete'})")
            continue
        if latency > 0.0:
            return {"sig": sig, "aborted": client.results[results], "latency": latency,
                    "pause": pause, "closed": closed, "spurious": spurious}
        # The valves were closed when the plant's last state came: the watchdog had tripped
        # with the plant alive just before the signal. Again, with the new plant.
        spurious.append(f"{client.results[results].abort_reason} (before the {sig.name})")
    pytest.fail(f"{sig.name}: {MAX_ATTEMPTS} runs aborted with the plant alive: {spurious}")


@pytest.mark.serial
@pytest.mark.parametrize("watchdog", WATCHDOGS)
def test_plant_gone_mid_trial_closes_the_valves_and_nothing_is_learned(ros_context, tmp_path,
                                                                      watchdog):
    """Realtime. The plant stops (SIGINT) in the middle of trial 1, a new plant is started,
    it is killed (SIGKILL) in the middle of the next run's trial 1, another is started. Each
    time, within the watchdog time the controller commands zero flow and aborts the trial,
    and the ILC learns nothing from it (its persisted table and what it publishes stay the
    same); the last new plant runs a trial."""
    tables = tmp_path / "tables"
    tid, path = seed_table(tables)
    seeded = path.read_bytes()
    stack = JointStack(ExperimentConfig(mode="realtime", law="feedback", rest_time=REST),
                       tmp_path / "logs", table_dir=tables,
                       controller_params={"watchdog_timeout": watchdog})
    client = StackClient(ros_context)
    seen = TablesSeen(client)
    phases = []
    try:
        client.wait_ready(check=stack.check_running)
        # The ILC is to see each aborted trial (its samples, then its result): its samples'
        # subscription too (under load, once it had none of the first trial's samples yet).
        client.spin_until(lambda: subscribed_by(client.node, "/trial_sample", "ilc"), 30,
                          "the ILC's sample subscription", stack.check_running)
        for sig, _ in PHASES:
            phases.append(plant_gone(client, stack, seen, sig, tid))
        for _ in range(MAX_ATTEMPTS):
            count, aborts = len(client.results), aborted_events(client)
            again = client.start_run(short_run(1, learning=False))
            assert again.accepted, again.message
            client.spin_until(lambda c=count, a=aborts: len(client.results) > c
                              or aborted_events(client) > a, 30, "a trial on the new plant",
                              stack.check_running)
            if len(client.results) > count:
                break  # else: tripped with the plant alive before the trial began
        on_new_plant = client.results[-1]
    finally:
        client.destroy()
        codes = stack.stop()
    assert all(c == 0 for c in codes.values()), codes
    for phase in phases:
        sig, aborted, latency = phase["sig"], phase["aborted"], phase["latency"]
        print(f"\n{sig.name}, watchdog {watchdog * 1e3:.0f} ms: {aborted.abort_reason!r} "
              f"after {aborted.samples} of {aborted.expected_samples} samples; zero flow "
              f"{latency * 1e3:.1f} ms after the last plant state came (longest pause of "
              f"the commands meanwhile {phase['pause'] * 1e3:.1f} ms); spurious aborts: "
              f"{phase['spurious']}")
        assert not aborted.complete and "watchdog: no plant state for" in aborted.abort_reason
        assert 0 < aborted.samples < aborted.expected_samples, sig.name
        # The valves close (zero flow) once the newest state is older than the watchdog
        # time, and stay closed. (Measured from the controller's first command on the last
        # state, which may itself be a late cycle: no lower bound here; the controller's own
        # figure, in the abort reason, has one.)
        assert 0.0 < latency <= watchdog + WATCHDOG_SLACK, (sig.name, latency)
        assert all(zero_flow(c[2], c[3]) for c in phase["closed"]), sig.name
        ms = float(aborted.abort_reason.split("for ")[1].split(" ms")[0])  # rounded to ms
        assert watchdog * 1e3 <= ms + 0.5 <= (watchdog + WATCHDOG_SLACK) * 1e3, sig.name
    print(f"on the last new plant: {on_new_plant.samples} samples, "
          f"{on_new_plant.abort_reason or 'complete'}")
    assert on_new_plant.trial == 1 and on_new_plant.samples > 0
    # The ILC: not learned from, the same table published again for trial 2, nothing saved.
    ilc = next(p for p in stack.processes if p.name == "ilc").output()
    assert ilc.count("trial 1 not learned from: trial aborted: watchdog") >= len(PHASES)
    assert {t.trial for t in seen} == {1, 2} and seen[-1].trial == 2
    assert all(np.array_equal(np.array(t.torque), json.loads(seeded)["torque"]) for t in seen)
    assert path.read_bytes() == seeded


# --- ILC -------------------------------------------------------------------------------------
MAX_TRIALS = 12  # a run long enough for a restarted ILC that misses some trials


def ilc_restarted(client: StackClient, stack: JointStack, tables: Path, seen: list, sig: int,
                  parameters: list) -> dict:
    """A run of the trajectory ``parameters``: trial 1 learned, the ILC stopped with ``sig``
    early in trial 2 and started again at once; the run is stopped once a trial has run on a
    table the new ILC learned. What was observed."""
    response = client.start_run(short_run(MAX_TRIALS, parameters=parameters))
    assert response.accepted, response.message
    tid = response.trajectory_id
    progress = Progress(client, tid)
    client.spin_until(lambda: progress.reached(2, 1), 120, "trial 2 under way",
                      stack.check_running)
    progress.close()
    before = stored(tables, tid)  # persisted after trial 1: the table of trial 2
    others = {path: path.read_bytes() for path in tables.glob("*.json")
              if path.stem != tid}  # of earlier runs: the restart must keep them
    known = len(seen)
    stopped, ilc = replace(stack, "ilc", sig)
    history = History(tables)

    def learned_and_applied() -> bool:  # a trial ran on the first table the new ILC learned
        trials = history.trials(tid, len(seen))
        return len(trials) >= 2 and len(results_of(client, tid)) >= trials[1] + 1

    client.spin_until(learned_and_applied, 150, "a trial on a table the new ILC learned",
                      stack.check_running)
    call_stop(client)
    return {"sig": sig, "tid": tid, "before": before, "after": stored(tables, tid),
            "served": [t for t in seen[known:] if t.trajectory_id == tid],
            "results": results_of(client, tid), "log": ilc.output(), "stopped": stopped,
            "others_kept": all(path.read_bytes() == data for path, data in others.items()),
            "others": len(others)}


def check_ilc_restarted(phase: dict) -> None:
    sig, tid, before, results = phase["sig"], phase["tid"], phase["before"], phase["results"]
    phase["stopped"].check(sig)
    learned = [h["trial"] for h in phase["after"]["history"]]
    first = learned[1]  # the first trial the new ILC learned from
    results = results[:first + 1]
    e = [only(r.e_max) for r in results]
    sources = [(only(r.table_trial), only(r.table_source)) for r in results]
    print(f"\n{sig.name}: e_max {degrees(e)} deg, tables {sources}, new ILC learned from "
          f"{learned[1:]} (missed {first - 3} trials), served "
          f"{[t.trial for t in phase['served']]}")
    what = f"ILC {sig.name}"
    assert [r.trial for r in results] == list(range(1, first + 2)), what
    assert all(r.complete for r in results), what
    assert [h["trial"] for h in before["history"]] == [1] and before["trial"] == 2, what
    # The restarted ILC loaded the persisted tables (of this and an earlier trajectory) and
    # left those of earlier runs as they were.
    assert f"{phase['others'] + 1} table(s) from" in phase["log"], what
    assert phase["others_kept"], what
    assert f"continuing the learned table of {tid} (1 trials learned)" in phase["log"], what
    persisted = np.array(before["torque"])
    assert np.max(np.abs(persisted)) > 0.0, what
    # Nothing is learned from trial 2, in which the ILC died; the new ILC learned from trial 3
    # or, if it missed some, a later one.
    assert learned[0] == 1 and 2 not in learned and first >= 3, (what, learned)
    # The new ILC answers the run's transient-local "started" event with the persisted table
    # (for trial 1: it cannot know which trial the run is in), and a trial it did not get
    # whole with that table again for the next trial: all it served until it learned is the
    # persisted table, not zeros.
    for table in phase["served"]:
        if table.trial <= first:
            assert np.array_equal(np.array(table.torque), persisted), (what, table.trial)
    # So trials 3 .. first ran on it: "previous" (the controller's last table, the same one,
    # after table_wait_timeout) or "matched" (published again by the new ILC).
    assert sources[:2] == [(1, "matched"), (2, "matched")], what
    assert all(source in ((2, "previous"), (j, "matched"))
               for j, source in enumerate(sources[2:first], start=3)), (what, sources)
    assert sources[first] == (first + 1, "matched"), what
    # The error goes on falling instead of starting over: every trial on the reloaded table
    # far below trial 1 (zeros give about trial 1's error), and the first trial on the new
    # ILC's table below trial 2, the last one the old ILC's learning drove. In RMS: a trial's
    # e_max can be its start error, the end error of the trial before.
    rms = [only(r.e_rms) for r in results]
    assert rms[1] < rms[0], what
    assert all(x < rms[0] for x in rms[2:]), what
    assert rms[first] < rms[1], what


def run_phases(ros_context, tmp_path, restart, **stack_parameters) -> list[dict]:
    """Run ``restart(client, stack, tables, seen, signal, parameters)`` for each of PHASES on
    one lockstep stack; the stack must end cleanly."""
    stack, tables = lockstep_stack(tmp_path, **stack_parameters)
    client = StackClient(ros_context)
    seen = TablesSeen(client)
    phases = []
    try:
        client.wait_ready(check=stack.check_running)
        # The first phase's trial 1 must teach the ILC: its samples' subscription too.
        client.spin_until(lambda: subscribed_by(client.node, "/trial_sample", "ilc"), 30,
                          "the ILC's sample subscription", stack.check_running)
        for sig, parameters in PHASES:
            phases.append(restart(client, stack, tables, seen, sig, parameters))
    finally:
        client.destroy()
        codes = stack.stop()
    assert all(c == 0 for c in codes.values()), codes
    return phases


def test_ilc_restarted_mid_trial_reloads_its_tables_and_learning_goes_on(ros_context,
                                                                         tmp_path):
    """Per fault (SIGINT, then SIGKILL of the ILC started after it; each on a trajectory of its
    own): trial 1 learned; the ILC dies early in trial 2 and is started again at once. The
    trials after that run on the table learned before (reloaded: never from zero) until the
    new ILC has learned from one; the table it learns lowers the error below trial 2's, the
    last one the old ILC's learning drove. Nothing is learned from trial 2.

    The new ILC may miss a trial or more: it needs seconds to start (and discovery) and, after
    a SIGKILL, it takes over the dead one's Fast DDS participant id (while the stack still used
    shared memory, also its ports: its 1 kHz TrialSample stream once stalled for 4 trials,
    about 8 s, before the backlog came in). The run goes on meanwhile, on the same table.
    """
    # table_wait_timeout: how long the controller holds a trial for a table the new ILC
    # does not send.
    phases = run_phases(ros_context, tmp_path, ilc_restarted, table_wait_timeout=2.0)
    assert [phase["others"] for phase in phases] == [0, 1]
    for phase in phases:
        check_ilc_restarted(phase)


@contextlib.contextmanager
def run_under_way(ros_context, tmp_path: Path, trials: int, until: tuple[int, int],
                  prepare=None, **controller_params):
    """A lockstep stack and its client with a run of ``trials`` short trials that has reached
    (trial, k) ``until``; ``prepare(client)`` runs before the stack is waited for. The stack
    must end cleanly."""
    stack, _ = lockstep_stack(tmp_path, **controller_params)
    client = StackClient(ros_context)
    if prepare is not None:
        prepare(client)
    try:
        client.wait_ready(check=stack.check_running)
        response = client.start_run(short_run(trials))
        assert response.accepted, response.message
        progress = Progress(client, response.trajectory_id)
        client.spin_until(lambda: progress.reached(*until), 120, f"trial {until[0]} under way",
                          stack.check_running)
        progress.close()
        yield stack, client
    finally:
        client.destroy()
        codes = stack.stop()
    assert all(code == 0 for code in codes.values()), codes


def run_event(client: StackClient, kind: str, timeout: float, check=None) -> RunEvent:
    """The newest run event of ``kind``, once there is one."""
    client.spin_until(lambda: any(e.event == kind for e in client.events), timeout,
                      f"a {kind!r} run event", check)
    return [e for e in client.events if e.event == kind][-1]


def test_lockstep_plant_restarted_mid_trial_is_served(ros_context, tmp_path):
    """A lockstep plant stopped (SIGINT) in trial 2 and started again: it counts its steps
    from 0 again. The controller recognises the plant going back, aborts the run with the
    reason and serves the new plant at once: its steps follow each other, and a new run is
    accepted and gives its results."""
    # A plant_timeout longer than the new plant's start-up: the step going back is what ends
    # the run here, not the silence.
    with run_under_way(ros_context, tmp_path, 3, (2, 1), plant_timeout=60.0) as (stack, client):
        stopped, _ = replace(stack, "plant", signal.SIGINT)
        stopped.check(signal.SIGINT)
        aborted = run_event(client, "aborted", 30, stack.check_running)
        assert "plant went back" in aborted.message, aborted.message
        # The new plant steps at the pace of the controller's answers, not once per its 10 s
        # command timeout: a few hundred steps within seconds.
        client.first_step = None
        client.watch_states()
        client.spin_until(lambda: client.first_step is not None
                          and client.last_step >= client.first_step + 300, 15,
                          "the new plant stepping", stack.check_running)
        client.wait_ready(check=stack.check_running)
        known = len(client.results)
        again = client.start_run(short_run(1))
        assert again.accepted, again.message
        client.spin_until(lambda: len(client.results) > known, 60, "the new run's result",
                          stack.check_running)
        assert client.results[-1].complete


def test_lockstep_run_ends_when_the_plant_is_gone(ros_context, tmp_path):
    """A lockstep plant killed mid-trial: after ``plant_timeout`` of wall time without a
    state the controller aborts the run with the reason (it stayed "in progress" forever)."""
    with run_under_way(ros_context, tmp_path, 3, (1, 100), plant_timeout=1.0) as (stack, client):
        killed = time.monotonic()
        stop_node(stack, "plant", signal.SIGKILL).check(signal.SIGKILL)
        aborted = run_event(client, "aborted", 10)
        assert time.monotonic() - killed < 5.0
        assert "no plant state for" in aborted.message, aborted.message
        client.spin_until(lambda: any(r.trial == 1 and not r.complete for r in client.results),
                          10, "the cut trial's result")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP],
                         ids=lambda sig: sig.name)
def test_controller_stopped_mid_run_ends_it_with_zero_flow(ros_context, tmp_path, sig):
    """The controller stopped in trial 2 of 5 by SIGINT, SIGTERM or SIGHUP (a closed
    terminal) deactivates as a ros2_control controller does: exit 0, the run ended
    ("stopped", with the cut trial's result) and zero flow its last command."""
    latest: dict[str, ValveCommand] = {}

    def follow_commands(client: StackClient) -> None:
        client.node.create_subscription(ValveCommand, "valve_command",
                                        lambda msg: latest.update(command=msg),
                                        STREAM_SUBSCRIPTION_QOS)

    with run_under_way(ros_context, tmp_path, 5, (2, 100), follow_commands) as (stack, client):
        before = latest["command"]
        assert len(before.mass_flow_1) == len(before.mass_flow_2) == 1, "one joint's flows"
        assert not zero_flow(before.mass_flow_1, before.mass_flow_2), "flow before the stop"
        stopped = stop_node(stack, "controller", sig)
        assert stopped.code == 0, stopped.process.output()[-2000:]
        run_event(client, "stopped", 10)
        spin_for(client, 0.5, "the last commands")
        last = latest["command"]
        assert zero_flow(last.mass_flow_1, last.mass_flow_2), \
            (list(last.mass_flow_1), list(last.mass_flow_2))
        cut = [r for r in client.results if r.trial == 2]
        assert cut and not cut[-1].complete and "deactivated" in cut[-1].abort_reason


# --- controller ------------------------------------------------------------------------------
def endpoint_gids(client: StackClient, topic: str, node_name: str) -> set[bytes]:
    return {bytes(info.endpoint_gid) for info in client.node.get_publishers_info_by_topic(topic)
            if info.node_name == node_name}


def controller_restarted(client: StackClient, stack: JointStack, tables: Path, seen: list,
                         sig: int, parameters: list) -> dict:
    """A run of the trajectory ``parameters``: trial 1 learned, the controller stopped with
    ``sig`` early in trial 2 and started again at once, then a new run of two trials."""
    response = client.start_run(short_run(3, parameters=parameters))
    assert response.accepted, response.message
    tid = response.trajectory_id
    progress = Progress(client, tid)
    client.spin_until(lambda: progress.reached(2, 1), 120, "trial 2 under way",
                      stack.check_running)
    progress.close()
    before = stored(tables, tid)
    old_table = [t for t in seen if t.trajectory_id == tid and t.trial == 2][-1]
    old_gids = endpoint_gids(client, "/run_event", "controller")
    stopped, controller = replace(stack, "controller", sig)
    stopped.check(sig)
    # Ready once this process knows the new controller's endpoints (after a SIGKILL the dead
    # one's stay in the graph for a while) and the plant steps again (only a connected
    # controller's answers make a lockstep plant step).
    client.spin_until(lambda: endpoint_gids(client, "/run_event", "controller") - old_gids,
                      30, "the new controller", stack.check_running)
    client.first_step = None
    client.wait_ready(check=stack.check_running)
    old_results = len(results_of(client, tid))
    known = len(seen)
    again = client.start_run(short_run(2, parameters=parameters))
    assert again.accepted, again.message
    assert again.trajectory_id == tid
    client.spin_until(lambda: len(results_of(client, tid)) >= old_results + 2, 120,
                      "the new run's two trials", stack.check_running)
    client.spin_until(lambda: any(t.trajectory_id == tid and t.trial == 3
                                  for t in seen[known:]), 30,
                      "the table learned from the new run's trial 2", stack.check_running)
    return {"sig": sig, "tid": tid, "before": before, "after": stored(tables, tid),
            "old_table": old_table, "old_results": old_results,
            "served": [t for t in seen[known:] if t.trajectory_id == tid],
            "results": results_of(client, tid), "log": controller.output()}


def check_controller_restarted(phase: dict) -> None:
    sig, results = phase["sig"], phase["results"]
    e = [only(r.e_max) for r in results]
    sources = [(only(r.table_trial), only(r.table_source)) for r in results]
    print(f"\n{sig.name}: e_max {degrees(e)} deg, tables {sources}, served "
          f"{[t.trial for t in phase['served']]}")
    what = f"controller {sig.name}"
    # The old controller finished trial 1 only. Stopped by SIGINT it ended the run first and
    # reported trial 2 as cut short; killed, trial 2 died with it (no result).
    old = results[:phase["old_results"]]
    if sig == signal.SIGINT:
        assert [(r.trial, r.complete) for r in old] == [(1, True), (2, False)], what
        assert "deactivated" in old[1].abort_reason, what
    else:
        assert [(r.trial, r.complete) for r in old] == [(1, True)], what
    results = [old[0], *results[phase["old_results"]:]]
    assert [r.trial for r in results] == [1, 1, 2], what
    assert all(r.complete for r in results), what
    assert [h["trial"] for h in phase["before"]["history"]] == [1], what
    # The ILC served the learned table for the new run's trial 1: the one of before the kill
    # (learned from trial 1, what it had published for trial 2), not zeros.
    persisted = np.array(phase["before"]["torque"])
    assert np.max(np.abs(persisted)) > 0.0, what
    assert np.array_equal(np.array(phase["old_table"].torque), persisted), what
    first = next(t for t in phase["served"] if t.trial == 1)
    assert np.array_equal(np.array(first.torque), persisted), what
    assert [(only(r.table_trial), only(r.table_source)) for r in results[1:]] == \
        [(1, "matched"), (2, "matched")], what
    # Learning goes on: the new run's trial 2, learned from its trial 1, is lower than both
    # that trial and the old run's trial 1. (The new run's trial 1 itself starts after an
    # approach from wherever the stop left the joint, so it may start off the start angle by
    # a stiction offset: it is not compared.) In RMS: a trial's e_max can be its start error.
    rms = [only(r.e_rms) for r in results]
    assert rms[2] < rms[1], what
    assert rms[2] < rms[0], what
    assert [h["trial"] for h in phase["after"]["history"]] == [1, 1, 2], what
    assert "controller for" in phase["log"], what


def test_controller_restarted_mid_trial_the_ilc_keeps_its_tables(ros_context, tmp_path):
    """Per fault (SIGINT, then SIGKILL of the controller started after it; each on a
    trajectory of its own): trial 1 learned; the controller dies early in trial 2 and is
    started again at once. The ILC, up all the time, serves the learned table for the new
    run's trial 1 (not zeros), and the new run learns on."""
    for phase in run_phases(ros_context, tmp_path, controller_restarted):
        check_controller_restarted(phase)


# --- recorder --------------------------------------------------------------------------------
RECORDED = ("/plant_state", "/valve_command", "/joint_states", "/clock", "/trial_sample",
            "/trial_result", "/feedforward_table", "/run_event")


def sample_ks(messages: dict[str, list], trial: int) -> list[int]:
    """The sample indices k of ``trial`` in the TrialSample chunks of ``messages``, in order."""
    return [k for _, m in messages["/trial_sample"] if m.trial == trial
            for k in range(m.k_first, m.k_first + m.count)]


def assert_gap_free(messages: dict[str, list]) -> None:
    """Plant steps and commands go up by one (a held lockstep state is sent again: +0); the
    samples of each trial are k = 0, 1, 2 ... from its first on."""
    for topic in ("/plant_state", "/valve_command"):
        steps = np.array([m.step for _, m in messages[topic]])
        assert steps.size and set(np.diff(steps)) <= {0, 1}, topic
    for trial in {m.trial for _, m in messages["/trial_sample"]}:
        ks = sample_ks(messages, trial)
        assert ks == list(range(len(ks))), trial


def read_bag(bag: Path) -> tuple[dict[str, list], int]:
    """Per topic (log time, message) read with rosbags (AnyReader, ROS2_JAZZY; our types
    from the bag's schemas), and the messages mcap (summary, indexes) + mcap_ros2 count."""
    messages: dict[str, list] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, log_time, raw in reader.messages():
            messages.setdefault(connection.topic, []).append(
                (log_time, reader.deserialize(raw, connection.msgtype)))
    (path,) = bag.glob("*.mcap")
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        stats = reader.get_summary().statistics
        count = sum(1 for _ in reader.iter_decoded_messages())
    assert count == stats.message_count
    return messages, count


def recover(path: Path) -> tuple[dict[str, list], type]:
    """What a linear read (no summary, no index) gets out of a bag file that never was closed:
    per topic (log time, decoded message), and the exception that ends the read."""
    messages: dict[str, list] = {}
    decoders = DecoderFactory()
    with path.open("rb") as f:
        try:
            for schema, channel, message in NonSeekingReader(f).iter_messages(
                    log_time_order=False):
                decode = decoders.decoder_for(channel.message_encoding, schema)
                messages.setdefault(channel.topic, []).append(
                    (message.log_time, decode(message.data)))
        except McapError as exc:
            return messages, type(exc)
    return messages, type(None)


@pytest.fixture
def own_domain_context(ros_domain):
    """A context on a ROS domain of the test's own (the nodes it starts inherit it): the
    endpoints of nodes an earlier test killed linger in discovery until their participant's
    lease ends (20 s), and a recorder "connected" to a dead controller's /trial_result missed
    the live one's first result (seen twice in full runs of the suite)."""
    with own_domain() as domain:
        context = new_context(domain)
        yield context
        rclpy.shutdown(context=context)


def test_recorders_stopped_and_killed_mid_run(own_domain_context, tmp_path):
    """Three recorders on one lockstep run: "stopped" (default storage preset) gets SIGINT in
    the middle of trial 2; "killed" (default preset: MCAP chunks of 768 KiB, held in memory
    until full) and "fastwrite" (storage_preset fastwrite: no chunks) get SIGKILL later, a
    second after the first chunk is on disk. The rest of the stack runs on.

    - SIGINT: the bag is closed (summary, metadata.yaml), both readers agree on it, and it
      holds the run without a gap from its start up to the recorder's cut at the signal,
      nothing after it.
    - SIGKILL: no metadata.yaml, no MCAP summary (rosbags and the indexed mcap reader refuse
      the bag). A linear read of the MCAP file recovers a gap-free prefix of the stream, up
      to its truncated end: with chunks only the complete chunks (the open one is lost),
      with fastwrite nearly all.
    """
    bags = {name: tmp_path / name for name in ("stopped", "killed", "fastwrite")}
    stack = JointStack(ExperimentConfig(mode="lockstep", law="feedback", rest_time=REST),
                       tmp_path / "logs", table_dir=tmp_path / "tables", bag=bags["stopped"])
    stopped_recorder = stack.processes[0]
    client = StackClient(own_domain_context)
    seen = TablesSeen(client)
    progress = None
    try:
        for name, preset in (("killed", "none"), ("fastwrite", "fastwrite")):
            stack.processes.append(NodeProcess(
                "pneumatic_joint_recorder", "recorder", tmp_path / "logs",
                {"output": str(bags[name]), "storage_preset": preset,
                 "key_file": str(stack.key_file)},
                remaps={"__node": f"recorder_{name}"}, niceness=5))
        client.wait_ready(check=stack.check_running)
        recorders = [p for p in stack.processes if p.name == "recorder"]
        # Subscribed (in the graph) is not yet connected to every publisher (discovery under
        # load): wait until each recorder says so for every topic, so that the stopped
        # recorder's bag holds the run from its first message on; and the test's own table
        # watch (once it alone had missed trial 1's table, the ILC's publisher connected late).
        client.spin_until(lambda: seen.connected() and all(
            recorder_connected(r, RECORDED) for r in recorders), 30,
            "the recorders and the test to connect to the publishers", stack.check_running)
        response = client.start_run(short_run(50))  # ended by the stack's stop
        assert response.accepted, response.message
        n = response.samples
        progress = Progress(client, response.trajectory_id)
        client.spin_until(lambda: progress.reached(2, n // 2), 120, "trial 2 half way",
                          stack.check_running)
        k_at_signal = progress.k
        progress.close()
        progress = None
        signalled = time.time_ns()
        interrupted = stop_process(stack, stopped_recorder, signal.SIGINT)
        closed = time.time_ns()
        chunked = bags["killed"] / "killed_0.mcap"
        client.spin_until(lambda: chunked.stat().st_size > DEFAULT_CHUNK_SIZE, 120,
                          "the first chunk on disk", stack.check_running)
        spin_for(client, 1.0, "a second of recording")
        killed = [stop_process(stack, p, signal.SIGKILL) for p in list(stack.processes)
                  if p.name == "recorder"]
        dead = time.time_ns()
    finally:
        if progress is not None:
            progress.close()
        client.destroy()
        codes = stack.stop()
    assert all(c == 0 for c in codes.values()), codes
    assert all(r.complete for r in client.results)  # the run did not notice
    interrupted.check(signal.SIGINT)
    for one in killed:
        one.check(signal.SIGKILL)

    # --- SIGINT ------------------------------------------------------------------------------
    bag = bags["stopped"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    messages, count = read_bag(bag)
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    times = [t for rows in messages.values() for t, _ in rows]
    print(f"\nSIGINT at trial 2, k = {k_at_signal}: {count} messages, last trial_sample k = "
          f"{sample_ks(messages, messages['/trial_sample'][-1][1].trial)[-1]}, last message "
          f"{(max(times) - signalled) / 1e6:.1f} ms after the signal, closed "
          f"{(closed - signalled) / 1e6:.0f} ms after it")
    # Counts agree: the recorder's own, metadata.yaml, the MCAP summary, both readers.
    assert f"[recorder]: bag {bag} ({count} messages)" in interrupted.process.output()
    assert meta["message_count"] == count == sum(counts.values())
    assert {t: len(m) for t, m in messages.items()} == {t: c for t, c in counts.items() if c}
    assert set(counts) == set(RECORDED)
    # Nothing received after the recorder's cut (when its signal handler ran: after the
    # signal, before it closed; under load that can be much later than the signal), no gap
    # before it.
    (cut,) = [int(x) for x in re.findall(r"stop signal at (\d+) ns", interrupted.process.output())]
    assert signalled <= cut <= closed
    assert max(times) <= cut
    assert meta["duration"]["nanoseconds"] == max(times) - min(times)
    assert_gap_free(messages)
    # Trial 1 whole (its samples, result and tables as the test received them), trial 2 from
    # k = 0 on; results and tables a prefix of what the test received (how far into the run
    # depends on how far the niced recorder had got, which the load decides).
    # (A starved recorder may not have got through trial 1 by its cut: then the bag ends
    # earlier, still gap-free from k = 0, and holds no trial result yet.)
    ks1, ks = sample_ks(messages, 1), sample_ks(messages, 2)
    assert ks1 == list(range(len(ks1))) and ks == list(range(len(ks)))
    assert not ks or len(ks1) == n  # trial 2 in the bag: trial 1 whole
    results = [(m.trial, list(m.e_max), m.complete)
               for _, m in messages.get("/trial_result", [])]
    assert results == [(r.trial, list(r.e_max), r.complete)
                       for r in client.results[:len(results)]]
    assert not ks or results[:1] == [(1, [only(client.results[0].e_max)], True)]
    tables = [(m.trial, list(m.torque)) for _, m in messages["/feedforward_table"]]
    assert tables and tables == [(t.trial, list(t.torque)) for t in seen[:len(tables)]]
    assert [m.event for _, m in messages["/run_event"]] == ["started"]

    # --- SIGKILL -----------------------------------------------------------------------------
    recovered = {}
    for name in ("killed", "fastwrite"):
        directory = bags[name]
        assert not (directory / "metadata.yaml").exists()
        with pytest.raises(FileNotFoundError, match="metadata"):
            AnyReader([directory]).open()
        path = directory / f"{name}_0.mcap"
        with path.open("rb") as f, pytest.raises(McapError):
            make_reader(f).get_summary()  # no footer at the end of the file
        rows, ended_by = recover(path)
        assert ended_by is EndOfFile, name  # the read runs into the file's truncated end
        assert rows and all(t <= dead for r in rows.values() for t, _ in r), name
        assert_gap_free(rows)
        recovered[name] = rows
    total = {name: sum(map(len, m.values())) for name, m in recovered.items()}
    last = {name: max(t for rows in m.values() for t, _ in rows)
            for name, m in recovered.items()}
    ago = {name: f"{(dead - t) / 1e9:.2f} s" for name, t in last.items()}
    sizes = {name: (bags[name] / f"{name}_0.mcap").stat().st_size for name in recovered}
    print(f"SIGKILL: recovered {total} messages, the last one received {ago} before the "
          f"kill; files {sizes} bytes")
    # The chunked file holds only complete chunks (what came after the last one is lost),
    # fastwrite (nearly) all: its last message is the later one. (Not the totals: how far each
    # niced recorder had got through the stream is the load's doing.)
    assert last["fastwrite"] > last["killed"]
