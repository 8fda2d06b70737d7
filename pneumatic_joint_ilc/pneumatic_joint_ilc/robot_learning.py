"""A robot's learning: an :class:`IterativeLearner` and a :class:`TrialAssembler` per joint.

Every joint learns from its own error with its own law (the model of its own loop); what the
joints share is the robot trajectory, whose id keys every joint's table (each joint's tables
persist in a directory of their own, named by the joint: ``joint_table_dir``). For a robot of
one joint the id is the joint's trial cycle's id and the directory the table directory: the
tables are the single joint's.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pneumatic_joint_ilc.learner import IterativeLearner
from pneumatic_joint_ilc.trial_record import TrialAssembler, TrialRecord


def joint_table_dir(table_dir: Path, joint_names: Sequence[str], joint: str) -> Path:
    """Where joint ``joint``'s tables persist: ``table_dir/<joint>``.

    A robot of one joint's are the single joint's, in ``table_dir`` itself.
    """
    return Path(table_dir) if len(joint_names) == 1 else Path(table_dir) / joint


class RobotAssembler:
    """Collects the samples of one robot trial, joint by joint (``TrialAssembler`` each)."""

    def __init__(self, joints: int) -> None:
        self.joints = tuple(TrialAssembler() for _ in range(joints))

    @property
    def samples(self) -> int:
        """Samples of the current trial received in order, as every joint has them."""
        return min(joint.samples for joint in self.joints)

    def add(self, trial: int, k: int, trajectory_id: str, reference: Sequence[float],
            angle: Sequence[float], error: Sequence[float], feedforward: Sequence[float],
            feedback: Sequence[float]) -> None:
        """Add sample k of every joint (the arrays in joint order; a short array is a defect)."""
        n = len(self.joints)
        columns = (reference, angle, error, feedforward, feedback)
        if any(len(column) != n for column in columns):
            nan = float("nan")  # a sample of another robot: recorded as the defect it is
            columns = tuple([nan] * n for _ in columns)
        for joint, values in zip(self.joints, zip(*columns, strict=True), strict=True):
            joint.add(trial, k, trajectory_id, *values)

    def finish(self, result_trial: int, trajectory_id: str, expected_samples: int,
               complete: bool, abort_reason: str = "") -> tuple[TrialRecord, ...]:
        """Every joint's record of the result's trial (``TrialAssembler.finish``)."""
        return tuple(joint.finish(result_trial, trajectory_id, expected_samples, complete,
                                  abort_reason) for joint in self.joints)


class RobotLearner:
    """An ``IterativeLearner`` per joint, seen as one (what the ILC node asks of a learner)."""

    def __init__(self, learners: Sequence[IterativeLearner]) -> None:
        self.joints = tuple(learners)

    @property
    def law(self):
        """Joint 0's law: every joint runs the same law, each on its own model."""
        return self.joints[0].law

    @property
    def bound(self) -> float:
        """The largest of the joints' convergence bounds."""
        return max(learner.bound for learner in self.joints)

    @property
    def tables(self) -> dict:
        """Joint 0's tables, by robot trajectory id (every joint learns the same runs)."""
        return self.joints[0].tables

    @property
    def problems(self) -> list[str]:
        return [problem for learner in self.joints for problem in learner.problems]

    def first_table(self, trajectory_id: str, samples: int) -> np.ndarray:
        """Every joint's table for trial 1, shape ``(joints, samples)``."""
        return np.stack([learner.first_table(trajectory_id, samples)
                         for learner in self.joints])

    def new_run(self, trajectory_id: str) -> None:
        for learner in self.joints:
            learner.new_run(trajectory_id)

    def forget(self, trajectory_id: str) -> bool:
        """Forget every joint's table of ``trajectory_id``; True if one had it."""
        return any([learner.forget(trajectory_id) for learner in self.joints])
