"""A stack across two hosts, on this machine: the round trip and the learning against one host.

The two hosts are two network namespaces joined by a veth pair. Each has its own loopback and
one end of the pair, with an address of the benchmark range 198.18.0.0/15 (never routed
anywhere): traffic between them crosses a real network interface, and no other host is reached.
Everything is removed afterwards. Made with ``ip`` (iproute2) as root. Each host's nodes run on
the Fast DDS profile ``dds_profile`` renders for its interface and share the stack's default key
file, as two machines given the same one. The controller runs next to the valves (the plant),
the ILC and the recorder on the other host. No delay is added: the kernel here has no netem.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from bench.benchmark import Benchmark, Goal
from pneumatic_joint_bringup.dds_profile import render
from pneumatic_joint_bringup.domain import own_domain
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.joint_config import learning_file
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_bringup.stack import recorder_connected, write_gains
from pneumatic_joint_bringup.stack_nodes import stack_nodes

ADDRESSES = ("198.18.0.1", "198.18.0.2")
#: Where each node runs: the controller next to the valves (the plant), the rest elsewhere.
PLACEMENT = {"plant": 0, "controller": 0, "ilc": 1, "recorder": 1}
RECORDED = ["/trial_result", "/trial_sample", "/run_event", "/feedforward_table"]
SHORT_MOVE = """\
name: short_move
preset: waypoints
start: {angle_deg: 0.0, hold: 0.3}
segments:
  - {angle_deg: 30.0, move_time: 0.4, hold: 0.3}
  - {angle_deg: 0.0, move_time: 0.4, hold: 0.3}
"""


class NamespacesUnavailableError(RuntimeError):
    """Two network namespaces cannot be made here (the reason is the message)."""


@dataclass(frozen=True)
class Host:
    """One namespace: its name (``ip netns``), its interface and its address."""

    netns: str
    interface: str
    address: str


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


def unavailable() -> str | None:
    """Why two namespaces cannot be made here, or None."""
    if shutil.which("ip") is None:
        return "no iproute2 (ip) on this machine"
    if os.geteuid() != 0:
        return "network namespaces need root"
    probe = f"pjprobe{os.getpid()}"
    try:
        _ip("netns", "add", probe)
    except subprocess.CalledProcessError as exc:
        return f"ip netns add failed: {exc.stderr.strip()}"
    _ip("netns", "del", probe)
    return None


def _remove_orphans() -> None:
    """Delete the namespaces of a run that was killed (its process is gone) before its end."""
    listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    for name in (line.split()[0] for line in listed.splitlines() if line.strip()):
        match = re.fullmatch(r"pj(\d+)[ab]", name)
        if match and not any(Path(f"/proc/{pid}").exists() for pid in _pids_with_tag(
                int(match.group(1)))):
            with contextlib.suppress(subprocess.CalledProcessError):
                _ip("netns", "del", name)


def _pids_with_tag(tag: int) -> list[int]:
    """The live processes whose pid gives ``tag`` (the pid modulo 100000)."""
    return [int(entry.name) for entry in Path("/proc").iterdir()
            if entry.name.isdigit() and int(entry.name) % 100000 == tag]


@contextlib.contextmanager
def two_hosts() -> Iterator[tuple[Host, Host]]:
    """Two namespaces joined by a veth pair, up, with multicast routed over the pair."""
    reason = unavailable()
    if reason is not None:
        raise NamespacesUnavailableError(reason)
    _remove_orphans()
    tag = f"pj{os.getpid() % 100000}"
    hosts = tuple(Host(f"{tag}{side}", f"{tag}{side}", address)
                  for side, address in zip("ab", ADDRESSES, strict=True))
    made = []
    try:
        for host in hosts:
            _ip("netns", "add", host.netns)
            made.append(host.netns)
        a, b = hosts
        _ip("link", "add", a.interface, "netns", a.netns, "type", "veth",
            "peer", "name", b.interface, "netns", b.netns)
        for host in hosts:
            run = ("-n", host.netns)
            _ip(*run, "addr", "add", f"{host.address}/30", "dev", host.interface)
            _ip(*run, "link", "set", host.interface, "up")
            _ip(*run, "link", "set", "lo", "up")
            # DDS discovery is multicast: send it over the pair.
            _ip(*run, "route", "add", "224.0.0.0/4", "dev", host.interface)
        yield hosts
    finally:
        for netns in made:  # deleting a namespace deletes its end of the pair, and so the pair
            with contextlib.suppress(subprocess.CalledProcessError):
                _ip("netns", "del", netns)


def host_env(host: Host | None, run_dir: Path) -> dict:
    """A host's environment: its profile (None: this machine's loopback one), the shared key."""
    env = {"ROS_HOME": str(run_dir / "ros_home")}
    if host is not None:
        profile = run_dir / f"fastdds_{host.netns}.xml"
        profile.write_text(render(host.address))
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env


@dataclass(frozen=True)
class PlacedRun:
    """What a run of :func:`run_placed` left: its trials and the learned table.

    Attributes:
        results: Each trial's (trial, complete, e_max, e_rms, table_source) of the one joint,
            from the bag.
        table: The learned table's file (JSON), as the ILC persisted it.
        steps_per_s: Closed-loop steps per second within the trials (from the trial samples'
            log times), median over the trials.
    """

    results: list[tuple]
    table: dict
    steps_per_s: float


def run_placed(run_dir: Path, hosts: tuple[Host, Host] | None, mode: str = "lockstep",
               trials: int = 2) -> PlacedRun:
    """Run ``trials`` learning trials of a short move with the nodes placed on ``hosts``.

    None: all on this host. ``run_client`` starts and follows the run on the ILC's host.
    """
    config = ExperimentConfig(mode=mode, trials=trials)
    run_dir.mkdir(parents=True)
    where = (lambda name: hosts[PLACEMENT[name]]) if hosts else (lambda name: None)
    nodes = stack_nodes(config, write_gains(config, run_dir), learning_file(),
                        run_dir / "tables", run_dir / "bag")
    processes = []
    try:
        for node in nodes:
            host = where(node.executable)
            processes.append(NodeProcess(node.package, node.executable, run_dir,
                                         node.parameters, env=host_env(host, run_dir),
                                         netns=None if host is None else host.netns))
        recorder = processes[0]
        deadline = time.monotonic() + 60
        while not recorder_connected(recorder, RECORDED):  # or it misses the run's start
            if time.monotonic() > deadline or not all(p.running() for p in processes):
                raise RuntimeError("the stack did not come up:\n"
                                   + "\n".join(p.output()[-1000:] for p in processes))
            time.sleep(0.1)
        trajectory = run_dir / "short_move.yaml"
        trajectory.write_text(SHORT_MOVE)
        client_host = where("ilc")
        prefix = [] if client_host is None else ["ip", "netns", "exec", client_host.netns]
        done = subprocess.run(
            [*prefix, sys.executable, "-m", "pneumatic_joint_bringup.run_client",
             "--file", str(trajectory), "--repetitions", str(trials), "--timeout", "600"],
            capture_output=True, text=True, timeout=660,
            env=os.environ | host_env(client_host, run_dir))
        if done.returncode != 0:
            raise RuntimeError(f"run_client: {done.stdout[-2000:]}{done.stderr[-2000:]}")
    finally:
        codes = {p.name: p.stop() for p in processes[1:] + processes[:1]}  # recorder last
    if any(code != 0 for code in codes.values()):
        raise RuntimeError(f"nodes did not exit cleanly: {codes} (logs in {run_dir})")
    return _read_run(run_dir)


def _read_run(run_dir: Path) -> PlacedRun:
    with AnyReader([run_dir / "bag"]) as reader:
        def messages(topic):
            return [(t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages(
                connections=[c for c in reader.connections if c.topic == topic])]
        results = [m for _, m in messages("/trial_result")]
        samples = messages("/trial_sample")
    rates = []
    for trial in sorted({m.trial for _, m in samples}):
        # A chunk is logged after its last sample: the first chunk's samples are before.
        chunks = [(t, m.count) for t, m in samples if m.trial == trial]
        played = sum(count for _, count in chunks) - chunks[0][1]
        rates.append(played / ((chunks[-1][0] - chunks[0][0]) * 1e-9))
    (table,) = (run_dir / "tables").glob("*.json")
    # The stack is a robot of one joint: each result's per-joint arrays have one element.
    return PlacedRun([(r.trial, r.complete, float(r.e_max[0]), float(r.e_rms[0]),
                       r.table_source[0]) for r in results],
                     json.loads(table.read_text()), float(np.median(rates)))


REALTIME_TRIALS = 10


def run(seconds: float) -> dict:
    del seconds  # the runs are whole trials, not timed loops
    with tempfile.TemporaryDirectory(prefix="bench_two_hosts_") as tmp, own_domain():
        root = Path(tmp)
        with two_hosts() as hosts:
            lock_two = run_placed(root / "lockstep_two", hosts, trials=3)
            real_two = run_placed(root / "realtime_two", hosts, "realtime", REALTIME_TRIALS)
        lock_one = run_placed(root / "lockstep_one", None, trials=3)
        real_one = run_placed(root / "realtime_one", None, "realtime", REALTIME_TRIALS)
    rtt_one, rtt_two = 1e6 / lock_one.steps_per_s, 1e6 / lock_two.steps_per_s
    last_one, last_two = (float(np.degrees(r.results[-1][2])) for r in (real_one, real_two))
    first_one = float(np.degrees(real_one.results[0][2]))
    ratio = last_two / last_one
    return {"lockstep_identical": lock_one.results == lock_two.results
            and lock_one.table["torque"] == lock_two.table["torque"],
            "lockstep_steps_per_s": {"one_host": round(lock_one.steps_per_s),
                                     "two_hosts": round(lock_two.steps_per_s)},
            "cycle_round_trip_us": {"one_host": round(rtt_one, 1),
                                    "two_hosts": round(rtt_two, 1)},
            "realtime_last_e_max_deg": {"one_host": round(last_one, 4),
                                        "two_hosts": round(last_two, 4)},
            "realtime_first_e_max_deg": round(first_one, 4),
            "realtime_two_over_one": round(ratio, 3),
            "tables": [[("", "one host", "two hosts", "two / one"),
                        ("lockstep cycle (state -> command -> step), us", round(rtt_one, 1),
                         round(rtt_two, 1), round(rtt_two / rtt_one, 2)),
                        (f"realtime e_max after {REALTIME_TRIALS} trials, deg",
                         round(last_one, 4), round(last_two, 4), round(ratio, 2)),
                        ("lockstep trials and table identical", "", "",
                         "yes" if lock_one.results == lock_two.results else "NO")]]}


BENCHMARK = Benchmark(
    run=run,
    measures="A stack across two hosts (two network namespaces joined by a veth pair, each "
    "on the Fast DDS profile of its interface): plant and controller on one, ILC, recorder and "
    "client on the other. The lockstep cycle (plant state to valve command to the next step) "
    "from the trial samples' log times over 3 trials of a short move, and the e_max after "
    f"{REALTIME_TRIALS} realtime learning trials of it.",
    baseline="The same runs with every node on one host (loopback), in the same run.",
    goals=(Goal("realtime e_max after the trials: two hosts ≤ 1.1 × one host",
                ("realtime_two_over_one",), 1.1),))

