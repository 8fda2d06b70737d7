"""A stack across two hosts: plant and controller on one, ILC and recorder on the other.

The hosts are two network namespaces joined by a veth pair (``two_hosts``); each host's nodes
run on the Fast DDS profile ``dds_profile`` renders for its interface, and they share the
stack's default key file, as two machines given the same one. A lockstep run across them
equals the same run on one host to the bit: every trial's figures, the learned table.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from pneumatic_joint_bringup.dds_profile import render
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.joint_config import learning_file
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_bringup.stack import recorder_connected, write_gains
from pneumatic_joint_bringup.stack_nodes import stack_nodes
from two_hosts import Host, two_hosts

pytestmark = pytest.mark.integration

TRIALS = 2
SHORT = """\
name: short_move
preset: waypoints
start: {angle_deg: 0.0, hold: 0.3}
segments:
  - {angle_deg: 30.0, move_time: 0.4, hold: 0.3}
  - {angle_deg: 0.0, move_time: 0.4, hold: 0.3}
"""
#: Where each node runs: the controller next to the valves (the plant), the rest elsewhere.
PLACEMENT = {"plant": 0, "controller": 0, "ilc": 1, "recorder": 1}
RECORDED = ["/trial_result", "/trial_sample", "/run_event", "/feedforward_table"]


def host_env(host: Host | None, run_dir: Path) -> dict:
    """A host's environment: its profile (None: this machine's loopback one), the shared key."""
    env = {"ROS_HOME": str(run_dir / "ros_home")}
    if host is not None:
        profile = run_dir / f"fastdds_{host.netns}.xml"
        profile.write_text(render(host.address))
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env


def run_placed(run_dir: Path, hosts: tuple[Host, Host] | None) -> tuple[list, dict]:
    """Run TRIALS lockstep trials of a short move with the nodes placed on ``hosts``
    (None: all on this host); the trial results in the bag and the learned table."""
    config = ExperimentConfig(mode="lockstep", trials=TRIALS)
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
            assert time.monotonic() < deadline, recorder.output()[-2000:]
            assert all(p.running() for p in processes), [p.output()[-1000:] for p in processes]
            time.sleep(0.1)
        trajectory = run_dir / "short_move.yaml"
        trajectory.write_text(SHORT)
        client_host = where("ilc")
        prefix = [] if client_host is None else ["ip", "netns", "exec", client_host.netns]
        done = subprocess.run(
            [*prefix, sys.executable, "-m", "pneumatic_joint_bringup.run_client",
             "--file", str(trajectory), "--repetitions", str(TRIALS), "--timeout", "600"],
            capture_output=True, text=True, timeout=660,
            env=os.environ | host_env(client_host, run_dir))
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    finally:
        codes = {p.name: p.stop() for p in processes[1:] + processes[:1]}  # recorder last
    assert all(code == 0 for code in codes.values()), codes
    with AnyReader([run_dir / "bag"]) as reader:
        results = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(
            connections=[c for c in reader.connections if c.topic == "/trial_result"])]
    (table,) = (run_dir / "tables").glob("*.json")
    return [(r.trial, r.complete, r.e_max, r.e_rms, r.table_source) for r in results], \
        json.loads(table.read_text())


def test_a_lockstep_run_across_two_hosts_equals_it_on_one(ros_domain, tmp_path):
    with two_hosts() as hosts:
        across, table_across = run_placed(tmp_path / "two_hosts", hosts)
    one, table_one = run_placed(tmp_path / "one_host", None)
    assert len(one) == TRIALS and all(complete for _, complete, *_ in one)
    assert across == one
    assert table_across["torque"] == table_one["torque"]
