"""Soak (``make soak``, not in the default run): many trials, memory and error floor stable."""

from __future__ import annotations

import os

import numpy as np
import pytest

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_bringup.stack import JointStack, StackClient, resident_sizes
from pneumatic_joint_msgs.srv import RunTrajectory

pytestmark = [pytest.mark.soak]
TRIALS = int(os.environ.get("SOAK_TRIALS", "200"))


def test_offline_200_trials_error_floor_holds():
    em = np.array([t["e_max_deg"] for t in run_offline(
        ExperimentConfig(law="feedback", trials=TRIALS))["joints"][0]["trials"]])
    assert em[-1] <= 1.5 * em.min(), em


@pytest.mark.integration
@pytest.mark.timeout(3600)  # 200 trials of 3 s at ~0.6x real time: ~11 min
def test_lockstep_soak_memory_and_floor(ros_context, tmp_path):
    stack = JointStack(ExperimentConfig(mode="lockstep", law="feedback"), tmp_path / "logs",
                       table_dir=tmp_path / "tables")
    client = StackClient(ros_context)
    try:
        client.wait_ready(check=stack.check_running)
        rss = resident_sizes(stack, client, RunTrajectory.Request(
            preset="rest_move", parameters=[0.6, 0.3, 0.0, 0.6, 0.6, 0.4, 0.0],
            repetitions=TRIALS, learning=True), (1, TRIALS), 60 * TRIALS)
    finally:
        client.destroy()
        codes = stack.stop()
    assert all(code == 0 for code in codes.values()), codes
    em = np.array([r.e_max for r in client.results])
    assert all(r.complete for r in client.results)
    assert em[-1] <= 1.5 * em.min()
    print(f"\nRSS KiB after trial 1 and {TRIALS}: {rss}; e_max first {em[0]:.3e} rad, "
          f"last {em[-1]:.3e}, min {em.min():.3e}")
    for name, (first, last) in rss.items():
        assert last <= 1.10 * first, f"{name} grew from {first} to {last} KiB"
