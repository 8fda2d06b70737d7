"""What tests of the position loop measure: trial 1 of an offline run without learning."""

from __future__ import annotations

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_bringup.suite import plateau_error


def first_trial_plateau_error(**config) -> float:
    """The settled plateau error of trial 1 of ``rest_move`` without learning, rad.

    ``config``: further ExperimentConfig fields (``gains_file``, ``plant``, ...).
    """
    seen = []
    run_offline(ExperimentConfig(trajectory="rest_move", trials=1, learning=False, **config),
                on_record=lambda _joint, record, cycle: seen.append(
                    plateau_error(record.reference, record.error, cycle.tracked, cycle.dt)))
    return seen[0]
