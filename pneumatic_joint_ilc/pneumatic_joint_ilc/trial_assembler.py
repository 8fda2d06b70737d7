"""Assembly of one trial's streamed samples into the arrays the learning law needs.

The controller streams ``TrialSample`` (trial, k, trajectory id, reference, angle, error,
feedforward torque) at the control rate and ends a trial with a ``TrialResult``. Only a trial
received completely and in order may feed the learning: a gap, a duplicate
or an out-of-order sample, a change of trial or trajectory in the middle, an abort, a
non-finite value or a sample count other than expected makes it an ``IncompleteTrial``.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class AssembledTrial:
    """A complete trial.

    Attributes:
        trial: Trial number j.
        trajectory_id: Trajectory tracked.
        e: Error e_j[k] = φ_d[k] - φ[k], rad, shape (N,).
        u: Feedforward torque τ_ILC[k] actually applied, N m, shape (N,).
        reference: φ_d[k], rad, shape (N,).
        angle: Measured φ[k], rad, shape (N,).
        feedback: Feedback torque (PI and velocity terms), N m, shape (N,).
    """

    trial: int
    trajectory_id: str
    e: np.ndarray
    u: np.ndarray
    reference: np.ndarray
    angle: np.ndarray
    feedback: np.ndarray

    @property
    def samples(self) -> int:
        """N."""
        return self.e.size


@dataclass(frozen=True)
class IncompleteTrial:
    """A trial that must not feed the learning.

    Attributes:
        trial: Trial number (of the result or of the abandoned samples).
        trajectory_id: Trajectory id.
        reason: Why, for the log.
        samples: Samples received in order before the first defect.
    """

    trial: int
    trajectory_id: str
    reason: str
    samples: int


class TrialAssembler:
    """Collects the samples of one trial at a time.

    Args:
        expected_samples: N if known in advance (samples with k >= N are then a defect and
            ``finish`` checks the result against it), None to take N from ``finish``.
    """

    def __init__(self, expected_samples: int | None = None) -> None:
        if expected_samples is not None and (
                isinstance(expected_samples, bool) or not isinstance(expected_samples, int)
                or expected_samples < 1):
            raise ValueError(f"expected_samples must be an integer >= 1 or None, "
                             f"got {expected_samples!r}")
        self.expected_samples = expected_samples
        self._start(None, "")

    def _start(self, trial: int | None, trajectory_id: str) -> None:
        self.trial = trial
        self.trajectory_id = trajectory_id
        self._next_k = 0
        self._defect: str | None = None
        self._columns = tuple(array("d") for _ in range(5))  # reference, angle, error, u, fb

    @property
    def samples(self) -> int:
        """Samples of the current trial received in order so far."""
        return len(self._columns[0])

    def add(self, trial: int, k: int, trajectory_id: str, reference: float, angle: float,
            error: float, feedforward_torque: float,
            feedback_torque: float = 0.0) -> IncompleteTrial | None:
        """Take one streamed sample.

        A sample of another trial or trajectory than the current one starts a new trial; the
        current one, never finished, is abandoned and returned as an ``IncompleteTrial``.

        Args:
            trial: Trial number j.
            k: Sample index, 0..N-1.
            trajectory_id: Trajectory id.
            reference, angle, error: φ_d[k], φ[k], e[k], rad.
            feedforward_torque: τ_ILC[k] applied, N m.
            feedback_torque: τ_PI[k] (PI and velocity terms), N m.

        Returns:
            The abandoned trial, or None.
        """
        abandoned = None
        if trial != self.trial or trajectory_id != self.trajectory_id:
            if self.trial is not None:
                reason = self._defect or (f"no result received; samples of trial {trial} of "
                                          f"trajectory {trajectory_id} followed")
                abandoned = IncompleteTrial(self.trial, self.trajectory_id, reason, self.samples)
            self._start(trial, trajectory_id)
        if self._defect is not None:
            return abandoned
        if k != self._next_k:
            if k < self._next_k - 1:
                self._defect = f"sample k={k} out of order (after k={self._next_k - 1})"
            elif k == self._next_k - 1:
                self._defect = f"duplicate sample k={k}"
            else:
                self._defect = f"samples k={self._next_k}..{k - 1} missing"
            return abandoned
        if self.expected_samples is not None and k >= self.expected_samples:
            self._defect = f"sample k={k} beyond the expected {self.expected_samples} samples"
            return abandoned
        values = (reference, angle, error, feedforward_torque, feedback_torque)
        if not all(math.isfinite(v) for v in values):
            self._defect = f"non-finite value in sample k={k}"
            return abandoned
        for column, value in zip(self._columns, values, strict=True):
            column.append(value)
        self._next_k = k + 1
        return abandoned

    def finish(self, result_trial: int, trajectory_id: str, expected_samples: int,
               complete: bool, abort_reason: str = "") -> AssembledTrial | IncompleteTrial:
        """Close the current trial on its result and reset for the next one.

        Args:
            result_trial: Trial number of the ``TrialResult``.
            trajectory_id: Its trajectory id.
            expected_samples: N of the trajectory.
            complete: The controller ran all samples.
            abort_reason: The controller's reason if not complete.

        Returns:
            The assembled trial, or why it cannot be learned from.
        """
        received = self.samples
        reason = None
        if self.trial is None:
            reason = "no samples received"
        elif (self.trial, self.trajectory_id) != (result_trial, trajectory_id):
            reason = (f"result of trial {result_trial} of trajectory {trajectory_id}, but the "
                      f"samples are of trial {self.trial} of trajectory {self.trajectory_id}")
        elif not complete:
            reason = f"trial aborted: {abort_reason or 'no reason given'}"
        elif self._defect is not None:
            reason = self._defect
        elif self.expected_samples is not None and expected_samples != self.expected_samples:
            reason = (f"result expects {expected_samples} samples, the trajectory has "
                      f"{self.expected_samples}")
        elif received != expected_samples:
            reason = f"{received} of {expected_samples} samples received"
        if reason is not None:
            incomplete = IncompleteTrial(result_trial, trajectory_id, reason, received)
            self._start(None, "")
            return incomplete
        reference, angle, error, u, feedback = (np.array(c, dtype=float)
                                                for c in self._columns)
        assembled = AssembledTrial(result_trial, trajectory_id, error, u, reference, angle,
                                   feedback)
        self._start(None, "")
        return assembled
