"""Offline path: simulated seconds per wall-clock second for full trials."""

from __future__ import annotations

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline


def run(_seconds: float) -> dict:
    report = run_offline(ExperimentConfig(law="feedback", trials=3))
    rate = report["simulated_time_s"] / report["wall_time_s"]
    return {"simulated_s": report["simulated_time_s"], "wall_s": report["wall_time_s"],
            "real_time_factor": round(rate, 1), "goals": {"real_time_factor_min": 10},
            "table": [("offline (3 trials, learning)", "sim s", "wall s", "x real time"),
                      ("", round(report["simulated_time_s"], 1),
                       round(report["wall_time_s"], 1), round(rate, 1))]}
