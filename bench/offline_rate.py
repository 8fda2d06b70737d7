"""Offline path: simulated seconds per wall-clock second for full trials."""

from __future__ import annotations

from bench.benchmark import Benchmark, Goal
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline

TRIALS = 3


def run(_seconds: float) -> dict:
    report = run_offline(ExperimentConfig(law="feedback", trials=TRIALS))
    rate = report["simulated_time_s"] / report["wall_time_s"]
    return {"simulated_s": report["simulated_time_s"], "wall_s": report["wall_time_s"],
            "real_time_factor": round(rate, 1),
            "tables": [[(f"offline ({TRIALS} trials, learning)", "sim s", "wall s",
                         "x real time"),
                        ("", round(report["simulated_time_s"], 1),
                         round(report["wall_time_s"], 1), round(rate, 1))]]}


BENCHMARK = Benchmark(
    run=run,
    measures="The offline path (plant, controller and learning in one process, no ROS): "
    f"{TRIALS} trials of the default trajectory with the feedback law, simulated seconds per "
    "wall-clock second.",
    baseline="Real time (the figure is a ratio of simulated to wall-clock time); the cost of "
    "the steps it is made of is the compute benchmark's.",
    goals=(Goal("≥ 10× real time", ("real_time_factor",), 10, at_most=False),))
