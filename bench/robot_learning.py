"""Learning of the six-joint robot at 1 kHz wall clock: 20 realtime trials of cobot6.

Every joint's e_max(1)/e_max(20) in a realtime learning run of the robot's whole stack
(plant, controller and ilc, each serving all six joints), next to the same run offline
(≡ lockstep).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from bench.benchmark import Benchmark, Goal
from pneumatic_joint_bringup.domain import own_domain
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_bringup.stack import run_stack

ROBOT = "cobot6"
TRIALS = 20
REDUCTION_MIN = 10.0


def run(_seconds: float) -> dict:
    config = ExperimentConfig(mode="realtime", robot=ROBOT, trials=TRIALS)
    robot = config.joint_robot()
    started = time.monotonic()
    with own_domain(), tempfile.TemporaryDirectory() as tmp:
        _, trials = run_stack(config, Path(tmp) / "logs", table_dir=Path(tmp) / "tables")
    wall = time.monotonic() - started
    offline = run_offline(config)
    rows = [("joint", "profile", "realtime e_max(1) °", f"e_max({TRIALS}) °", "reduction",
             "offline reduction", "realtime / offline")]
    reductions, worst = {}, float("inf")
    for i, (joint, off) in enumerate(zip(robot.joints, offline["joints"], strict=True)):
        first, last = trials[0][i]["e_max_deg"], trials[-1][i]["e_max_deg"]
        ours = first / last
        theirs = off["trials"][0]["e_max_deg"] / off["trials"][-1]["e_max_deg"]
        reductions[joint.name] = round(ours, 1)
        worst = min(worst, ours)
        rows.append((joint.name, joint.profile.name, round(first, 4), round(last, 4),
                     round(ours, 1), round(theirs, 1), round(ours / theirs, 3)))
    complete = sum(all(entry["complete"] for entry in trial) for trial in trials)
    return {"trials": TRIALS, "complete_trials": complete, "wall_s": round(wall, 1),
            "reduction": reductions, "worst_reduction": round(worst, 1), "tables": [rows]}


BENCHMARK = Benchmark(
    run=run,
    measures=f"A realtime (1 kHz wall clock) learning run of {TRIALS} trials of the default "
    f"trajectory (rest_move, every joint its own) on {ROBOT}'s whole stack: plant, "
    "controller and ilc as processes, each serving all its joints; per joint e_max of trial 1 "
    f"and trial {TRIALS} and their ratio.",
    baseline="The same run offline (what lockstep gives to 1e-9 rad): the ratio is the "
    "realtime reduction over the offline one.",
    goals=(Goal(f"every joint e_max(1)/e_max({TRIALS}) ≥ {REDUCTION_MIN:.0f}×",
                ("worst_reduction",), REDUCTION_MIN, at_most=False),
           Goal(f"complete trials = {TRIALS}", ("complete_trials",), TRIALS, at_most=False)))
