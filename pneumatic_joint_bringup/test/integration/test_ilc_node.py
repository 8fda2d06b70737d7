"""The ILC node learning in lockstep with plant and controller, against the offline path."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_bringup.stack import run_stack, write_gains
from pneumatic_joint_ilc.table_store import TableRecord, TableStore
from pneumatic_joint_msgs.srv import ForgetTable

pytestmark = pytest.mark.integration

WAYPOINTS = """\
name: short_pick_and_place
preset: waypoints
start: {angle_deg: 0.0, hold: 0.3}
segments:
  - {angle_deg: 40.0, move_time: 0.5, hold: 0.5}
  - {angle_deg: 0.0, move_time: 0.5, hold: 0.4}
"""
SUITE = Path(__file__).resolve().parents[3] / "pneumatic_joint_bringup" / "trajectories"


@pytest.fixture
def waypoint_file(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(WAYPOINTS)
    return path


def test_lockstep_learning_equals_offline_and_persists(ros_domain, tmp_path, waypoint_file,
                                                       probe):
    # The paper's P-type under the PD loop it learns with (the paper-like gains file, ki = 0):
    # file and override reach the controller as a gains file (or the errors would differ) and
    # the ILC's model (or its convergence bound would: 0.78 with ki = 0, 1 with the PI).
    pd_loop = {"ki": 0.0}
    paper = "controller_paper.yaml"
    config = ExperimentConfig(mode="lockstep", law="p", gains=pd_loop, gains_file=paper,
                              trajectory=str(waypoint_file), trials=3)
    tables = tmp_path / "tables"
    tid, lockstep = run_stack(config, tmp_path / "logs", table_dir=tables, timeout=300)
    lockstep = [row for row, in lockstep]  # one joint: a row per trial
    offline, = run_offline(ExperimentConfig(mode="offline", law="p", gains=pd_loop,
                                            gains_file=paper, trajectory=str(waypoint_file),
                                            trials=3))["joints"]
    assert tid == offline["trajectory_id"]
    assert [t["trial"] for t in lockstep] == [1, 2, 3]
    for ros, off in zip(lockstep, offline["trials"], strict=True):
        assert ros["complete"] and off["complete"]
        # The same numbers through DDS and three processes as in one process (1e-9 rad).
        assert abs(math.radians(ros["e_max_deg"] - off["e_max_deg"])) < 1e-9
        assert abs(math.radians(ros["e_rms_deg"] - off["e_rms_deg"])) < 1e-9
    assert lockstep[-1]["e_max_deg"] < lockstep[0]["e_max_deg"], "learning must help"

    # The table of trial 4 and the history of the three trials persist in table_dir.
    stored = json.loads((tables / f"{tid}.json").read_text())
    assert stored["trial"] == 4 and len(stored["history"]) == 3
    bounds = [h["convergence_bound"] for h in stored["history"]]
    assert bounds == pytest.approx([offline["convergence_bound"]] * 3, abs=1e-12)
    assert offline["convergence_bound"] < 0.8

    # A new run continues from the persisted table (published for its trial 1) ...
    _, again = run_stack(ExperimentConfig(mode="lockstep", law="p", gains=pd_loop,
                                          gains_file=paper, trajectory=str(waypoint_file),
                                          trials=1),
                         tmp_path / "logs2", table_dir=tables, timeout=300)
    assert again[0][0]["table_source"] == "matched"
    assert again[0][0]["e_max_deg"] < lockstep[0]["e_max_deg"]
    stored = json.loads((tables / f"{tid}.json").read_text())
    assert len(stored["history"]) == 4


def test_the_ilc_learns_with_the_loop_the_controller_runs(ros_domain, tmp_path, waypoint_file):
    """The ILC is given the built-in gains, the controller another gains file (the paper-like
    PD loop): the run's start event carries the controller's gains, and the ILC models their
    loop (its convergence bound, 0.80 there against 0.68 on the built-in loop), saying so."""
    trajectory = str(waypoint_file)
    ilc_loop = ExperimentConfig(mode="lockstep", trajectory=trajectory, trials=2)
    controller_loop = ExperimentConfig(mode="lockstep", gains={"ki": 0.0},
                                       gains_file="controller_paper.yaml",
                                       trajectory=trajectory, trials=2)
    controller_gains = write_gains(controller_loop, tmp_path)
    tables = tmp_path / "tables"
    tid, lockstep = run_stack(ilc_loop, tmp_path / "logs", table_dir=tables, timeout=300,
                              controller_params={"gains_file": str(controller_gains)})
    lockstep = [row for row, in lockstep]
    offline, = run_offline(ExperimentConfig(gains={"ki": 0.0}, gains_file="controller_paper.yaml",
                                            trajectory=trajectory, trials=2))["joints"]
    declared, = run_offline(ExperimentConfig(trajectory=trajectory, trials=1))["joints"]
    assert abs(offline["convergence_bound"] - declared["convergence_bound"]) > 0.05
    for ros, off in zip(lockstep, offline["trials"], strict=True):
        assert abs(math.radians(ros["e_max_deg"] - off["e_max_deg"])) < 1e-9
    stored = json.loads((tables / f"{tid}.json").read_text())
    bounds = [h["convergence_bound"] for h in stored["history"]]
    assert bounds == pytest.approx([offline["convergence_bound"]] * 2, abs=1e-12)
    ilc_log = "".join(p.read_text() for p in (tmp_path / "logs").glob("*ilc*"))
    assert "the run's gains differ from the modelled ones in kd, pressure_gain, " \
        "integral_deadband: the loop model takes the controller's" in ilc_log, ilc_log[-3000:]


# small_moves (stiction at every plateau) in make soak: the default run keeps the suite's
# hardest case for the trial protocol, a trajectory that ends elsewhere than it starts.
@pytest.mark.parametrize("name", ["open_waypoints",
                                  pytest.param("small_moves", marks=pytest.mark.soak)])
def test_lockstep_equals_offline_on_suite_trajectories(ros_domain, tmp_path, name):
    """The shipped defaults (law, loop, trial protocol) on two suite trajectories, one that
    ends elsewhere than it starts (its trial cycle carries the learned return): the lockstep
    stack's per-trial errors and start-state errors are the offline path's to 1e-9 rad."""
    config = ExperimentConfig(mode="lockstep", trajectory=str(SUITE / f"{name}.yaml"),
                              trials=3)
    tid, lockstep = run_stack(config, tmp_path / "logs", table_dir=tmp_path / "tables",
                              timeout=300)
    lockstep = [row for row, in lockstep]
    offline, = run_offline(ExperimentConfig(trajectory=config.trajectory, trials=3))["joints"]
    assert tid == offline["trajectory_id"]
    for ros, off in zip(lockstep, offline["trials"], strict=True):
        assert ros["complete"] and off["complete"]
        for key in ("e_max_deg", "e_rms_deg", "start_error_deg"):
            assert abs(math.radians(ros[key] - off[key])) < 1e-9, (key, ros, off)
    assert lockstep[2]["e_max_deg"] < lockstep[0]["e_max_deg"]
    # The table the ILC learned from the last trial (for a next run) is no warning.
    controller_log = "".join(p.read_text() for p in (tmp_path / "logs").glob("*controller*"))
    assert "trial 3" in controller_log and "ignored" not in controller_log


def test_forget_table_service_and_reload(launch, probe, tmp_path, waypoint_file):
    """An ILC restarted on a table directory republishes the persisted table; forget drops it."""
    tables = tmp_path / "tables"
    tid, _ = run_stack(ExperimentConfig(mode="lockstep", trajectory=str(waypoint_file),
                                        trials=1), tmp_path / "logs", table_dir=tables,
                       timeout=300)
    torque = np.array(json.loads((tables / f"{tid}.json").read_text())["torque"])
    assert np.max(np.abs(torque)) > 0.0

    launch("pneumatic_joint_ilc", "ilc", params={"table_dir": str(tables)})
    client = probe.node.create_client(ForgetTable, "forget_table")
    bad = probe.call(client, ForgetTable.Request(trajectory_id="../../etc/passwd"))
    assert not bad.success and "trajectory id" in bad.message.lower()
    assert (tables / f"{tid}.json").exists(), "a refused request must not touch the tables"
    good = probe.call(client, ForgetTable.Request(trajectory_id=tid))
    assert good.success and "forgot" in good.message
    assert not (tables / f"{tid}.json").exists()
    again = probe.call(client, ForgetTable.Request(trajectory_id=tid))
    assert again.success and "no table" in again.message


def test_nonconvergent_gain_is_refused_at_start(ros_domain, tmp_path):
    ilc = NodeProcess("pneumatic_joint_ilc", "ilc", tmp_path,
                      params={"gain": 200.0, "table_dir": str(tmp_path)})
    assert ilc.proc.wait(30) == 2
    assert "convergence check" in ilc.output()


def test_a_fifo_and_a_device_link_in_table_dir_are_problems_and_the_ilc_serves(launch, probe,
                                                                               tmp_path):
    """A FIFO under a table's name hung the ILC at start (SIGINT ignored) and a link to
    /dev/zero was read until memory ran out; both are reported as table-store problems, the
    valid table loads, and SIGINT ends the node (the launch fixture's exit code 0)."""
    tables, tid = tmp_path / "tables", "0123456789abcdef"
    TableStore(tables).save(TableRecord(trajectory_id=tid, trial=2, sample_period=1e-3,
                                        delay=30, law="p", torque=[0.0, 0.1, 0.0]))
    os.mkfifo(tables / "00aa.json")
    (tables / "00bb.json").symlink_to("/dev/zero")
    ilc = launch("pneumatic_joint_ilc", "ilc", params={"table_dir": str(tables)})
    probe.spin_until(lambda: "00aa.json" in ilc.output() and "00bb.json" in ilc.output(), 60,
                     "the table store's problems in the ILC's log")
    log = ilc.output()
    assert "(a FIFO)" in log and "symbolic link" in log, log[-2000:]
    client = probe.node.create_client(ForgetTable, "forget_table")
    forgot = probe.call(client, ForgetTable.Request(trajectory_id=tid), timeout=30)
    assert forgot.success and "forgot" in forgot.message  # the valid table had loaded
