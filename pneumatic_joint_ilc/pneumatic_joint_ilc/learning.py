"""Every joint's learning, and the one decision taken after each trial (``Learner.decide``).

Each joint has an :class:`IterativeLearner` and a :class:`TrialAssembler`.
Every joint learns from its own error with its own law (the model of its own loop); what the
joints share is the trajectory, whose id keys every joint's table (the ILC node keeps each
joint's tables in a directory of their own). ROS-free: the ILC node
and the offline path take the same decision with this code, so both give the same tables for
the same trials.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pneumatic_joint_ilc.laws import LearningLaw
from pneumatic_joint_ilc.learner import IterativeLearner
from pneumatic_joint_ilc.trial_record import TrialAssembler, TrialRecord


class Assembler:
    """Collects the samples of one trial, joint by joint (``TrialAssembler`` each)."""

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

    def add_chunk(self, trial: int, k_first: int, count: int, trajectory_id: str,
                  reference: Sequence[float], angle: Sequence[float], error: Sequence[float],
                  feedforward: Sequence[float], feedback: Sequence[float],
                  trial_samples: int) -> str | None:
        """Add samples k_first .. k_first + count - 1 of every joint (a ``TrialSample`` chunk).

        The arrays are sample-major: sample i of joint j at ``[i * joints + j]``. A malformed
        chunk is not taken and makes its trial incomplete: arrays other than count × joints
        long, samples beyond the trial's ``trial_samples``, a value that is not finite.

        Returns:
            Why the chunk was refused (its trial's defect), or None when it was taken.
        """
        n = len(self.joints)
        columns = (reference, angle, error, feedforward, feedback)
        last = k_first + count - 1
        if count < 1:
            problem = f"no samples (count {count})"
        elif any(len(column) != count * n for column in columns):
            problem = (f"arrays of {', '.join(str(len(column)) for column in columns)} values "
                       f"for {count} samples of {n} joint(s): not count × joints = {count * n}")
        elif last >= trial_samples:
            problem = f"samples k={k_first}..{last} beyond the trial's {trial_samples}"
        elif not all(all(map(math.isfinite, column)) for column in columns):
            problem = f"non-finite value in samples k={k_first}..{last}"
        else:
            for j, joint in enumerate(self.joints):
                joint.add_chunk(trial, k_first, trajectory_id,
                                *(column[j::n] for column in columns))
            return None
        for joint in self.joints:
            joint.refuse(trial, trajectory_id, f"a chunk refused: {problem}")
        return problem

    def finish(self, result_trial: int, trajectory_id: str, expected_samples: int,
               complete: bool, abort_reason: str = "") -> tuple[TrialRecord, ...]:
        """Every joint's record of the result's trial (``TrialAssembler.finish``)."""
        return tuple(joint.finish(result_trial, trajectory_id, expected_samples, complete,
                                  abort_reason) for joint in self.joints)


@dataclass(frozen=True)
class JointDecision:
    """What one joint's learning made of a trial.

    Attributes:
        table: The table the next trial runs on, N m.
        e_max, e_rms: The trial's figures from its samples, rad.
        reason: Why the trial was not learned from (the table is the one it ran on); None
            when it was.
        store_problem: Why the learned table could not be persisted (kept in memory); None.
        reported_differs: The result's figures are not those of the samples.
    """

    table: np.ndarray
    e_max: float
    e_rms: float
    reason: str | None
    store_problem: str | None
    reported_differs: bool


@dataclass(frozen=True)
class TrialDecision:
    """Every joint's decision for one trial (robot order)."""

    joints: tuple[JointDecision, ...]

    @property
    def tables(self) -> list[np.ndarray]:
        return [joint.table for joint in self.joints]

    @property
    def reason(self) -> str | None:
        """The first joint's reason not to learn, or None when every joint learned."""
        return next((joint.reason for joint in self.joints if joint.reason is not None), None)

    @property
    def e_max(self) -> float:
        """The largest joint's e_max, rad."""
        return max(joint.e_max for joint in self.joints)

    @property
    def learned(self) -> bool:
        """Whether some joint learned (and tried to persist) a table."""
        return any(joint.reason is None for joint in self.joints)

    @property
    def store_problem(self) -> str | None:
        return next((joint.store_problem for joint in self.joints
                     if joint.store_problem is not None), None)


class Learner:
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
        """Joint 0's tables, by trajectory id (every joint learns the same runs)."""
        return self.joints[0].tables

    @property
    def problems(self) -> list[str]:
        return [problem for learner in self.joints for problem in learner.problems]

    def first_table(self, trajectory_id: str, samples: int) -> np.ndarray:
        """Every joint's table for trial 1, shape ``(joints, samples)``."""
        return np.stack([learner.first_table(trajectory_id, samples)
                         for learner in self.joints])

    def set_laws(self, laws: Sequence[tuple[LearningLaw, float]]) -> None:
        """Learn with ``laws`` from now on: every joint's (law, bound), in joint order."""
        for learner, (law, bound) in zip(self.joints, laws, strict=True):
            learner.set_law(law, bound)

    def new_run(self, trajectory_id: str) -> None:
        for learner in self.joints:
            learner.new_run(trajectory_id)

    def forget(self, trajectory_id: str) -> bool:
        """Forget every joint's table of ``trajectory_id``; True if one had it."""
        return any([learner.forget(trajectory_id) for learner in self.joints])

    def decide(self, trajectory_id: str, trial: int, records: Sequence[TrialRecord],
               tracked: Sequence[int], samples: int,
               reported: Sequence[tuple[float, float]] | None = None) -> TrialDecision:
        """Screen, learn, keep and persist trial ``trial`` of every joint.

        A joint learns from a complete trial that no disturbance hit
        (``IterativeLearner.screen_trial``), with the figures of its samples (the first
        ``tracked[i]`` of them); its table is persisted. A joint not learned from runs the
        next trial on the table this one had (the learned one, or zeros).

        Args:
            trajectory_id: The trajectory's id: the key of every joint's table.
            trial: The trial's number j; what is learned is the table of trial j + 1.
            records: Every joint's record of the trial.
            tracked: Per joint, the samples of the trial that are the requested motion.
            samples: Samples of the trial cycle (the length of a table).
            reported: Per joint, the (e_max, e_rms) the trial's result says; compared only.
        """
        decisions = []
        for i, (learner, record) in enumerate(zip(self.joints, records, strict=True)):
            e_max, e_rms = record.tracking_figures(tracked[i])
            differs = (record.complete and reported is not None
                       and (e_max, e_rms) != tuple(reported[i]))
            reason = (learner.screen_trial(trajectory_id, e_rms) if record.complete
                      else record.incomplete_reason)
            problem = None
            if reason is None:
                try:
                    learned, problem = learner.learn(
                        trajectory_id, trial, record.feedforward_torque, record.error,
                        record.feedback_torque, e_max, e_rms)
                except ValueError as exc:  # a table never changes its length
                    reason = str(exc)
            table = (learner.first_table(trajectory_id, samples) if reason is not None
                     else learned.torque)
            decisions.append(JointDecision(table, e_max, e_rms, reason, problem, differs))
        return TrialDecision(tuple(decisions))
