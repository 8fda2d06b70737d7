"""Resident size of each node serving a robot over 200 lockstep trials of cobot6 with learning.

The memory benchmark (``memory``) on the robot's stack (plant, controller and ilc serving its six
joints): each node against its own size after trial 1.
"""

from __future__ import annotations

from bench.benchmark import Benchmark, Goal
from bench.memory import COUNTS, GROWTH_MAX, TRIALS, resident_growth
from pneumatic_joint_bringup.experiment_config import ExperimentConfig

NODES = ("plant", "controller", "ilc")


def run(_seconds: float) -> dict:
    return resident_growth(ExperimentConfig(mode="lockstep", law="feedback", rest_time=0.1,
                                            robot="cobot6"))


BENCHMARK = Benchmark(
    run=run,
    measures="The resident size (VmRSS) of each node process (plant, controller, ilc) of the "
    "cobot6 robot's lockstep stack (each serving all six joints) after "
    f"{', '.join(map(str, COUNTS))} trials with learning (feedback law) of the 0.3 s waypoint "
    "preset on every joint with a 0.1 s rest: what a long run of a robot leaks.",
    baseline="Each node's own size after trial 1; growth is the size after trial "
    f"{TRIALS} over it, less 1.",
    goals=tuple(Goal(f"{node} grows ≤ {100 * GROWTH_MAX:.0f} %", ("growth", node), GROWTH_MAX,
                     percent=True) for node in NODES))
