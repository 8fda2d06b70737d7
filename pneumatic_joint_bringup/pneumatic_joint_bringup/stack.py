"""A joint stack as separate node processes, and the client that drives it.

The stack is plant, controller, ilc and optionally recorder and live view; the client drives
it through the ``run_trajectory`` service.
"""

from __future__ import annotations

import hashlib
import re
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pneumatic_joint_bringup.experiment_config import ExperimentConfig, trial_entries
from pneumatic_joint_bringup.joint_config import learning_file
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_bringup.stack_nodes import stack_nodes
from pneumatic_joint_msgs.msg import PlantState, RunEvent, TrialResult
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_runtime.member_topics import StackMembership
from pneumatic_joint_runtime.membership import new_key_file, read_key_file
from pneumatic_joint_runtime.topic_qos import TRIAL_QOS

# What a run's record is made of (relative names): the recorder must be connected to their
# publishers before the run starts, or their first messages are missing from the bag (the
# ILC's table publisher connected 3 s after the others in a test).
RUN_RECORD_TOPICS = ("trial_sample", "trial_result", "run_event", "feedforward_table")


def recorder_connected(recorder: NodeProcess, topics) -> bool:
    """Whether the recorder process has logged a connected publisher for each of ``topics``.

    ``topics`` are absolute names, as the recorder logs them.
    """
    output = recorder.output()
    return all(re.search(rf"\]: {re.escape(topic)}: \d+ publisher\(s\) connected", output)
               for topic in topics)


def subscribed_by(node: Node, topic: str, name: str) -> bool:
    """Whether a node called ``name`` subscribes to ``topic``, in the graph as ``node`` sees it.

    By name, not by count: the recorder and the live view subscribe to the ILC's topics too.
    """
    return any(info.node_name == name for info in node.get_subscriptions_info_by_topic(topic))


class JointStack:
    """Start the nodes of one joint for ``config``; :meth:`stop` ends them with SIGINT.

    Its nodes are the members of its runs: they share one key file (``key_file``, by default
    a new one in ``log_dir``) and take no stream message without its MAC (``authenticate``
    false: none is sent or checked, for benchmarks).
    """

    def __init__(self, config: ExperimentConfig, log_dir: Path, namespace: str | None = None,
                 table_dir: Path | None = None, bag: Path | None = None,
                 ilc: bool = True, bag_topics: list[str] | None = None,
                 controller_params: dict | None = None, live_view: bool = False,
                 key_file: Path | None = None, authenticate: bool = True) -> None:
        # /clock is global by nature; a namespaced lockstep stack keeps its time to itself.
        remaps = {"/clock": f"{namespace.rstrip('/')}/clock"} if namespace else None
        self.processes: list[NodeProcess] = []
        self.recorder: NodeProcess | None = None
        self.record_topics: list[str] = []  # absolute: what the recorder must connect to
        if bag is not None:
            prefix = f"/{namespace.strip('/')}/" if namespace else "/"
            self.record_topics = [prefix + t for t in RUN_RECORD_TOPICS
                                  if bag_topics is None or t in bag_topics]
        self.key_file = Path(key_file) if key_file is not None else new_key_file(log_dir)
        nodes = stack_nodes(config, write_gains(config, log_dir), learning_file(), table_dir,
                            bag, bag_topics, ilc, controller_params, live_view, self.key_file,
                            authenticate)
        try:
            for node in nodes:
                self.processes.append(NodeProcess(node.package, node.executable, log_dir,
                                                  node.parameters, namespace, remaps,
                                                  node.niceness))
        except BaseException:  # no node outlives a stack that failed to start
            self.stop()
            raise
        self.recorder = next((p for p in self.processes if p.name == "recorder"), None)

    def check_running(self) -> None:
        for process in self.processes:
            if not process.running():
                raise RuntimeError(f"{process.name} exited with {process.proc.returncode}:\n"
                                   f"{process.output()[-2000:]}")

    def rss_kib(self) -> dict[str, int]:
        """Resident size of every node process now, KiB."""
        return {p.name: p.rss_kib() for p in self.processes}

    def cpu_seconds(self) -> float:
        """CPU time all node processes have used so far, s."""
        return sum(p.cpu_seconds() for p in self.processes)

    def stop(self) -> dict[str, int]:
        """SIGINT every node (recorder last, so it has everything) and return exit codes."""
        order = [p for p in self.processes if p.name != "recorder"] + \
                [p for p in self.processes if p.name == "recorder"]
        return {p.name: p.stop() for p in order}


def write_gains(config: ExperimentConfig, log_dir: Path) -> Path:
    """The gains of ``config``'s joints, written as a gains file in ``log_dir``.

    Every joint profile of the run its ``ExperimentConfig.controller_gains``; the file is for
    the controller and the ILC.
    """
    data = {"profiles": {profile.name: asdict(config.controller_gains(profile.name))
                         for profile in config.profiles()}}
    text = yaml.safe_dump(data, sort_keys=False)
    # Named by its content: stacks sharing a log directory never overwrite each other's.
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = Path(log_dir) / f"controller_gains_{digest}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def run_request(config: ExperimentConfig) -> RunTrajectory.Request:
    """The RunTrajectory request of ``config``.

    A preset with defaults, or a trajectory file's text as the ``definition``.
    """
    request = RunTrajectory.Request(repetitions=config.trials, learning=config.learning)
    path = config.trajectory_file()
    if path is None:
        request.preset = config.trajectory
    else:
        request.definition = path.read_text()
    return request


class StackClient:
    """The experiment's own node: waits for a stack, runs a request, follows its trials.

    With the stack's ``key_file`` it takes only results and run events with the stack's MAC
    (``refused()`` counts the others); without it, every message. A run's trial entries are
    per joint rows (``trial_entries``).
    """

    def __init__(self, context, namespace: str = "", key_file: Path | None = None) -> None:
        prefix = f"{namespace.rstrip('/')}/" if namespace else ""
        self.prefix = prefix
        # One name per stack: rosout's logger is per node name.
        tag = namespace.strip("/").replace("/", "_")
        self.node = Node(f"experiment_{tag}" if tag else "experiment", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.results: list[TrialResult] = []
        self.events: list[RunEvent] = []
        self.first_step: int | None = None
        self.last_step = 0
        self.client = self.node.create_client(RunTrajectory, f"{prefix}run_trajectory")
        self.membership = StackMembership(
            None if key_file is None else read_key_file(key_file), self.node.get_logger(),
            str(key_file or ""))
        self._follow = [
            self.membership.subscription(self.node, TrialResult, f"{prefix}trial_result",
                                         self.results.append, TRIAL_QOS, "trial result"),
            self.membership.subscription(self.node, RunEvent, f"{prefix}run_event",
                                         self.events.append, TRIAL_QOS, "run event")]
        self._state_sub = None
        self.watch_states()

    def watch_states(self) -> None:
        """Follow the plant's steps (first_step, last_step) until wait_ready is done."""
        if self._state_sub is None:
            self._state_sub = self.node.create_subscription(
                PlantState, f"{self.prefix}plant_state", self._on_state, 10)

    def _on_state(self, msg: PlantState) -> None:
        if self.first_step is None:
            self.first_step = msg.step
        self.last_step = msg.step

    def spin_until(self, done: Callable[[], bool], timeout: float, what: str,
                   check: Callable[[], None] | None = None) -> None:
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")
            if check is not None:
                check()
            self.executor.spin_once(timeout_sec=0.05)

    def wait_ready(self, ilc: bool = True, timeout: float = 30.0, check=None) -> None:
        """Wait until the stack is ready for a run.

        Ready: the controller's service is up, the plant steps (in lockstep only a connected
        controller's answers make it step), this client's result and event subscriptions are
        connected to their publisher, and (with ``ilc``) the ILC listens to the runs.
        """
        node, prefix = self.node, self.prefix

        def ready() -> bool:
            stepping = self.first_step is not None and self.last_step >= self.first_step + 5
            # Our own subscriptions connected to the controller's publishers, not only in the
            # graph: a result sent before the connection is lost (discovery can take seconds).
            following = all(sub.get_publisher_count() > 0 for sub in self._follow)
            return (self.client.service_is_ready() and stepping and following
                    and (not ilc or all(subscribed_by(node, f"{prefix}{topic}", "ilc")
                                        for topic in ("run_event", "trial_result"))))

        self.watch_states()
        self.spin_until(ready, timeout, "the joint stack to come up", check)
        # 1 kHz of states to this process would cost the lockstep loop throughput.
        self.node.destroy_subscription(self._state_sub)
        self._state_sub = None

    def start_run(self, request: RunTrajectory.Request, timeout: float = 30.0,
                  check=None) -> RunTrajectory.Response:
        """Call run_trajectory, retried while the controller has no plant state yet.

        In realtime the plant steps before the controller has matched it; after a controller's
        restart the plant follows its former self until that has been silent a while.
        """
        deadline = time.monotonic() + timeout
        while True:
            future = self.client.call_async(request)
            self.spin_until(future.done, timeout, "the run_trajectory response", check)
            response = future.result()
            # Transient: the plant takes a new controller's commands once the old one (a
            # restarted controller's former self) has been silent a while.
            transient = ("no plant state" in response.message
                         or "the plant follows another controller" in response.message)
            if response.accepted or not transient or time.monotonic() > deadline:
                return response
            self.executor.spin_once(timeout_sec=0.1)

    def run(self, request: RunTrajectory.Request, timeout: float,
            on_trial: Callable[[list[dict]], None] | None = None,
            check=None) -> tuple[str, list[list[dict]]]:
        """Call run_trajectory and follow the run to its end; returns (id, trial entries).

        A trial's entry is its rows, one per joint (robot order); ``on_trial`` gets each.

        Only this run's results and events count (those that arrive after the call, of its
        trajectory id), so that one client can follow one run after the other.
        """
        first_result, first_event = len(self.results), len(self.events)
        response = self.start_run(request, check=check)
        if not response.accepted:
            raise ValueError(f"run_trajectory rejected: {response.message}")
        tid = response.trajectory_id
        entries: list[dict] = []
        taken = first_result
        started = time.monotonic()

        def progress() -> bool:
            nonlocal taken
            for result in self.results[taken:]:
                taken += 1
                if result.trajectory_id != tid:
                    continue
                entry = trial_entries(result, started)
                if entry is None:  # a malformed (forged) result: the controller's never are
                    continue
                entries.append(entry)
                if on_trial is not None:
                    on_trial(entry)
            ends = {e.event for e in self.events[first_event:] if e.trajectory_id == tid}
            return (bool(ends - {RunEvent.STARTED}) and len(entries) >= request.repetitions) \
                or bool(ends & {RunEvent.STOPPED, RunEvent.ABORTED})

        self.spin_until(progress, timeout, f"{request.repetitions} trials", check)
        return response.trajectory_id, entries

    def destroy(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def resident_sizes(stack: JointStack, client: StackClient, request: RunTrajectory.Request,
                   counts: tuple[int, ...], timeout: float) -> dict[str, list[int]]:
    """Start ``request`` on ``stack`` and read every node's resident size at each trial count.

    Each size is read when the ``counts[i]``-th trial result has arrived, within ``timeout``
    (s) for each count.

    Returns:
        ``{node: [KiB at each count]}``.
    """
    response = client.start_run(request, check=stack.check_running)
    if not response.accepted:
        raise ValueError(f"run_trajectory rejected: {response.message}")
    rss: dict[str, list[int]] = {p.name: [] for p in stack.processes}
    for count in counts:
        client.spin_until(lambda c=count: len(client.results) >= c, timeout, f"{count} trials",
                          stack.check_running)
        for name, kib in stack.rss_kib().items():
            rss[name].append(kib)
    return rss


def run_stack(config: ExperimentConfig, log_dir: Path, on_trial=None, namespace=None,
              table_dir: Path | None = None, bag: Path | None = None,
              bag_topics: list[str] | None = None, timeout: float = 3600.0,
              live_view: bool = False,
              controller_params: dict | None = None) -> tuple[str, list[dict]]:
    """Start a stack, run ``config`` through the service, stop the stack; (id, trials).

    With ``live_view`` the stack has the Foxglove bridge; ``controller_params`` are further
    controller parameters (they win).
    """
    context = rclpy.Context()
    rclpy.init(context=context)
    stack = JointStack(config, log_dir, namespace, table_dir, bag, bag_topics=bag_topics,
                       controller_params=controller_params, live_view=live_view)
    client = StackClient(context, namespace or "", key_file=stack.key_file)
    try:
        client.wait_ready(check=stack.check_running)
        if stack.recorder is not None:
            client.spin_until(lambda: recorder_connected(stack.recorder, stack.record_topics),
                              30, "the recorder to connect to the run's publishers",
                              stack.check_running)
        return client.run(run_request(config), timeout, on_trial, stack.check_running)
    finally:
        client.destroy()
        rclpy.shutdown(context=context)
        codes = stack.stop()
        bad = {name: code for name, code in codes.items() if code != 0}
        if bad:
            raise RuntimeError(f"nodes did not exit cleanly: {bad} (logs in {log_dir})")
