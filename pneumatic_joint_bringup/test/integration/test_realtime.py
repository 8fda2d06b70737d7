"""Realtime mode: with the synchronous exchange a realtime trial is the lockstep trial.

The plant's wall-clock loop sets the pace, the controller answers each state as it arrives
and the plant integrates each step with the answer due for it (``command_buffer``). Before,
two free-running loops each took the other's latest message, and a trial 1 that is 1.687° in
lockstep came out at 1.77-3.39° (the command reached the integration 0-2 steps after its
state, at random).
"""

from __future__ import annotations

import dataclasses
import math
import re

import pytest

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_bringup.stack import run_stack

pytestmark = [pytest.mark.integration, pytest.mark.serial]


def test_a_realtime_trial_tracks_as_the_lockstep_one(ros_domain, tmp_path):
    """Learning off, the default trajectory: realtime e_max within 2 % of offline (≡ lockstep;
    the remaining difference: the extra step of command_delay_steps 2 and the steps that
    missed their answer and held the one before)."""
    # A stall of the plant over the watchdog aborts the trial on a loaded machine: 100 ms, and
    # more tries if it happens anyway (the test is about the numbers, not about stalls; runs
    # aborted in the approach by a ~100 ms stall of the plant's loop: README, realtime).
    config = ExperimentConfig(mode="realtime", trials=1, learning=False, watchdog_timeout=0.1)
    expected = run_offline(dataclasses.replace(config, mode="offline"))["joints"][0]["trials"][0][
        "e_max_deg"]
    for attempt in range(4):
        log_dir = tmp_path / f"logs{attempt}"
        _, trials = run_stack(config, log_dir)
        trials = [row for row, in trials]  # one joint: a row per trial
        if trials and trials[0]["complete"]:
            break
    assert trials and trials[0]["complete"], trials
    plant_log = next(log_dir.glob("plant_*.log")).read_text()
    late = re.search(r"(\d+) steps: (\d+) with a late command", plant_log)
    assert late, plant_log[-2000:]  # the plant reports its late commands at exit
    got = trials[0]["e_max_deg"]
    share = int(late[2]) / int(late[1])
    assert math.isclose(got, expected, rel_tol=0.02), (
        f"realtime e_max {got:.5f}° against lockstep {expected:.5f}°, "
        f"{share:.1%} of the steps with a late command")
