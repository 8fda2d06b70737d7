"""Consecutive trial samples of every joint, gathered for one ``TrialSample`` message (ROS-free).

The controller publishes a trial's samples in chunks instead of one message per control step:
a message per step costs the loop more than its step (the message, its MAC, the middleware's
write). A chunk holds up to ``size`` consecutive samples of one trial in five preallocated
columns (reference, angle, error, feedforward and feedback torque), sample-major as the
message has them: sample i of joint j at ``[i * joints + j]``. Adding a step's samples writes
into the columns in place: nothing is allocated per step, only per chunk (its message's copy).
"""

from __future__ import annotations

from array import array
from collections.abc import Sequence

from pneumatic_joint_control.sequencer import TrialSampleData

#: The chunk's columns, as the message's fields are named.
COLUMNS = ("reference", "angle", "error", "feedforward_torque", "feedback_torque")


class SampleChunk:
    """Up to ``size`` consecutive samples of one trial of a robot of ``joints`` joints.

    Attributes:
        count: Samples in the chunk (0: empty).
        trial: Their trial.
        k_first: The first one's index within the trial.
    """

    def __init__(self, joints: int, size: int) -> None:
        if joints < 1 or size < 1:
            raise ValueError(f"a chunk has at least one joint and one sample, got {joints} "
                             f"joints and {size} samples")
        self.joints, self.size = joints, size
        self._columns = tuple(array("d", bytes(8 * joints * size)) for _ in COLUMNS)
        self.count = self.trial = self.k_first = 0

    def follows(self, sample: TrialSampleData) -> bool:
        """Whether ``sample`` can be added: the chunk is empty or it is the next of its trial."""
        return self.count == 0 or (sample.trial == self.trial
                                   and sample.k == self.k_first + self.count)

    def add(self, samples: Sequence[TrialSampleData]) -> bool:
        """Add one step's sample of every joint (robot order); True when the chunk is full.

        The samples must follow the chunk's (``follows``) and it must not be full.
        """
        if self.count == 0:
            self.trial, self.k_first = samples[0].trial, samples[0].k
        reference, angle, error, feedforward, feedback = self._columns
        i = self.count * self.joints
        for s in samples:
            reference[i], angle[i], error[i] = s.reference, s.angle, s.error
            feedforward[i], feedback[i] = s.feedforward_torque, s.feedback_torque
            i += 1
        self.count += 1
        return self.count == self.size

    def columns(self) -> tuple[array, ...]:
        """Copies of the five columns of the samples in the chunk (``COLUMNS`` order)."""
        filled = self.count * self.joints
        return tuple(column[:filled] for column in self._columns)

    def clear(self) -> None:
        self.count = 0
