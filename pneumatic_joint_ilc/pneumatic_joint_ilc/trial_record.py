"""The record of one trial rebuilt from its sample stream, and the assembler that builds it.

The controller streams the samples of a trial (trial, k, trajectory id, reference, angle,
error, feedforward and feedback torque), in chunks of consecutive ones, and ends the trial with
a result. The ILC node (``TrialSample`` chunks and ``TrialResult`` messages), the offline path
(the sequencer's ``TrialSampleData`` and ``TrialResultData``, one sample at a time) and the
report (the messages of a bag) rebuild the trial with the same ``TrialAssembler``; their
adapters pass the messages' plain values.

Only a trial received completely and in order may feed the learning: a gap, a duplicate or an
out-of-order sample, a change of trial or trajectory in the middle, an abort, a non-finite
value or a sample count other than expected makes its record incomplete, with the reason.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class TrialRecord:
    """The samples of one trial as received, sorted by k, and whether the trial is complete.

    Attributes:
        trial: Trial number j, 1-based.
        trajectory_id: Trajectory tracked.
        k: Sample indices, ascending, each once, shape (M,); 0..N-1 when complete.
        reference: Reference φ_d[k], rad, shape (M,).
        angle: Measured angle φ[k], rad, shape (M,).
        error: Error e[k] = φ_d[k] - φ[k], rad, shape (M,).
        feedforward_torque: τ_ILC[k] actually applied, N m, shape (M,).
        feedback_torque: τ_PI[k] (PI and velocity terms), N m, shape (M,).
        incomplete_reason: Why the trial must not feed the learning, for the log; None when
            it is complete.
    """

    trial: int
    trajectory_id: str
    k: np.ndarray
    reference: np.ndarray
    angle: np.ndarray
    error: np.ndarray
    feedforward_torque: np.ndarray
    feedback_torque: np.ndarray
    incomplete_reason: str | None

    @property
    def complete(self) -> bool:
        """Received completely and in order with a result of a complete trial."""
        return self.incomplete_reason is None

    @property
    def samples(self) -> int:
        """M, the samples in the record."""
        return int(self.k.size)

    @property
    def e_max(self) -> float:
        """Largest |e| over the samples in the record, rad; NaN without samples.

        A ``TrialResult``'s e_max covers the requested trajectory only, the first
        ``tracked_samples`` of a trial cycle with a return; this one covers every sample.
        """
        return float(np.max(np.abs(self.error))) if self.error.size else math.nan

    @property
    def e_rms(self) -> float:
        """RMS of e over the samples in the record, rad; NaN without samples (see e_max)."""
        return float(np.sqrt(np.mean(self.error ** 2))) if self.error.size else math.nan

    def tracking_figures(self, tracked_samples: int) -> tuple[float, float]:
        """e_max and e_rms of the requested trajectory, rad: over the samples k < tracked.

        Summed sample by sample in k order, as the controller's sequencer sums them, so that a
        trial's figures equal those of its ``TrialResult`` to the last bit (0.0, 0.0 without
        such samples).
        """
        e_max = squares = 0.0
        count = 0
        for k, error in zip(self.k.tolist(), self.error.tolist(), strict=True):
            if k < tracked_samples:
                if abs(error) > e_max:
                    e_max = abs(error)
                squares += error * error
                count += 1
        return e_max, (math.sqrt(squares / count) if count else 0.0)

    def time(self, sample_period: float) -> np.ndarray:
        """Trial time t[k] = k·T_s of the samples, s, shape (M,).

        Args:
            sample_period: T_s, s.
        """
        return self.k * float(sample_period)


class TrialAssembler:
    """Collects the samples of one trial at a time into a ``TrialRecord``.

    Args:
        expected_samples: N if known in advance (samples with k >= N are then a defect and
            ``finish`` checks the result against it), None to take N from ``finish``.
        keep_defective: Keep the samples after a trial's first defect too (a k received twice
            keeps its last value), to show all that a recording holds; the record still says
            the defect. Off for the learning: nothing after a defect can be learned from, so
            nothing after it is stored.
    """

    def __init__(self, expected_samples: int | None = None, keep_defective: bool = False) -> None:
        if expected_samples is not None and (
                isinstance(expected_samples, bool) or not isinstance(expected_samples, int)
                or expected_samples < 1):
            raise ValueError(f"expected_samples must be an integer >= 1 or None, "
                             f"got {expected_samples!r}")
        self.expected_samples = expected_samples
        self.keep_defective = keep_defective
        self._start(None, "")

    def _start(self, trial: int | None, trajectory_id: str) -> None:
        self.trial = trial
        self.trajectory_id = trajectory_id
        self._next_k = 0
        self._defect: str | None = None
        # One row per sample: k, reference, angle, error, feedforward and feedback torque.
        self._rows = array("d")

    @property
    def samples(self) -> int:
        """Samples of the current trial received in order before its first defect."""
        return self._next_k  # those are k = 0.._next_k - 1

    def add(self, trial: int, k: int, trajectory_id: str, reference: float, angle: float,
            error: float, feedforward_torque: float,
            feedback_torque: float = 0.0) -> TrialRecord | None:
        """Take one streamed sample.

        A sample of another trial or trajectory than the current one starts a new trial; the
        current one, never finished, is abandoned and returned, incomplete.

        Args:
            trial: Trial number j.
            k: Sample index, 0..N-1.
            trajectory_id: Trajectory id.
            reference: φ_d[k], rad.
            angle: φ[k], rad.
            error: e[k], rad.
            feedforward_torque: τ_ILC[k] applied, N m.
            feedback_torque: τ_PI[k] (PI and velocity terms), N m.

        Returns:
            The record of the abandoned trial, or None.
        """
        abandoned = self._enter(trial, trajectory_id)
        values = (reference, angle, error, feedforward_torque, feedback_torque)
        if self._defect is None:
            self._defect = self._defect_of(k, values)
            if self._defect is None:
                self._next_k = k + 1
        if self._defect is None or self.keep_defective:
            self._rows.append(k)
            self._rows.extend(values)
        return abandoned

    def add_chunk(self, trial: int, k_first: int, trajectory_id: str, *columns) -> None:
        """Take consecutive samples k_first, k_first + 1, ... (``add``, one after the other).

        ``columns``: the five columns of ``add``'s values (reference .. feedback torque), one
        value per sample each.
        """
        for i, values in enumerate(zip(*columns, strict=True)):
            self.add(trial, k_first + i, trajectory_id, *values)

    def refuse(self, trial: int, trajectory_id: str, reason: str) -> None:
        """Mark trial ``trial`` defective with ``reason``: samples of it that cannot be taken.

        Like a sample of it, this starts the trial if it is another than the current one; a
        defect found before stays the trial's reason.
        """
        self._enter(trial, trajectory_id)
        if self._defect is None:
            self._defect = reason

    def _enter(self, trial: int, trajectory_id: str) -> TrialRecord | None:
        """Make ``trial`` of ``trajectory_id`` the current trial; the abandoned one's record.

        A trial other than the current one starts anew; the current one, never finished, is
        abandoned, incomplete.
        """
        if trial == self.trial and trajectory_id == self.trajectory_id:
            return None
        abandoned = self.abandon(f"no result received; samples of trial {trial} of "
                                 f"trajectory {trajectory_id} followed")
        self._start(trial, trajectory_id)
        return abandoned

    def _defect_of(self, k: int, values: tuple[float, ...]) -> str | None:
        """What is wrong with sample ``k`` of a trial received in order so far, or None."""
        if k != self._next_k:
            if k < self._next_k - 1:
                return f"sample k={k} out of order (after k={self._next_k - 1})"
            if k == self._next_k - 1:
                return f"duplicate sample k={k}"
            return f"samples k={self._next_k}..{k - 1} missing"
        if self.expected_samples is not None and k >= self.expected_samples:
            return f"sample k={k} beyond the expected {self.expected_samples} samples"
        if not all(map(math.isfinite, values)):
            return f"non-finite value in sample k={k}"
        return None

    def finish(self, result_trial: int, trajectory_id: str, expected_samples: int,
               complete: bool, abort_reason: str = "") -> TrialRecord:
        """Close the current trial on its result and reset for the next one.

        Args:
            result_trial: Trial number of the ``TrialResult``.
            trajectory_id: Its trajectory id.
            expected_samples: N of the trajectory.
            complete: The controller ran all samples.
            abort_reason: The controller's reason if not complete.

        Returns:
            The record of the result's trial: complete, or why it cannot be learned from
            (without samples when those received were of another trial).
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
        if (self.trial, self.trajectory_id) != (result_trial, trajectory_id):
            self._start(result_trial, trajectory_id)  # none of the samples are the result's
        record = self._record(reason)
        self._start(None, "")
        return record

    def abandon(self, reason: str = "no result received") -> TrialRecord | None:
        """Close the current trial without a result and reset for the next one.

        Args:
            reason: Why there is no result (a trial's first defect takes precedence).

        Returns:
            The record of the current trial, incomplete; None when no trial was under way.
        """
        if self.trial is None:
            return None
        record = self._record(self._defect or reason)
        self._start(None, "")
        return record

    def _record(self, incomplete_reason: str | None) -> TrialRecord:
        rows = np.array(self._rows, dtype=float).reshape(-1, 6)
        k = rows[:, 0].astype(np.int64)  # exact: k < 2**32
        order = np.argsort(k, kind="stable")
        sorted_k = k[order]
        # A k received twice keeps its last value (only when keep_defective stores it).
        last = np.r_[sorted_k[1:] != sorted_k[:-1], True] if k.size else np.zeros(0, bool)
        keep = order[last]
        return TrialRecord(self.trial, self.trajectory_id, k[keep],
                           *(rows[keep, column] for column in range(1, 6)), incomplete_reason)
