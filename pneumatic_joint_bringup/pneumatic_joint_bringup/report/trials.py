"""What a report shows: the trials of one run, their errors and, from a bag, their samples."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from pneumatic_joint_ilc.trial_record import TrialRecord

DEFAULT_SAMPLE_PERIOD = 1e-3  # s, the controller's 1 kHz rate


@dataclass
class Trial:
    """One trial: its TrialResult (errors in rad) and, from a bag, its samples."""

    trial: int
    e_max: float  # rad
    e_rms: float  # rad
    complete: bool
    trajectory_id: str = ""
    learning: bool | None = None
    samples: int | None = None
    expected_samples: int | None = None
    abort_reason: str = ""
    table_trial: int | None = None
    table_source: str = ""
    has_result: bool = True  # False: no trial_result recorded, figures computed from samples
    series: TrialRecord | None = None  # the recorded samples, sorted by k
    start_angle_error: float | None = None  # rad, phi_d[0] - phi[0]; None: not known

    @property
    def e_max_deg(self) -> float:
        return math.degrees(self.e_max)

    @property
    def e_rms_deg(self) -> float:
        return math.degrees(self.e_rms)

    @property
    def label(self) -> str:
        return f"trial {self.trial}" + ("" if self.complete else " (incomplete)")


@dataclass
class TrialData:
    """The trials of one run, in trial order, and where they come from."""

    trials: list[Trial]
    source: str = ""
    kind: str = ""  # "bag" or "json"
    trajectory_id: str = ""
    namespace: str = ""
    sample_period: float | None = None  # s; None: no time series
    sample_period_source: str = ""
    info: dict = field(default_factory=dict)  # law, profile, mode, convergence bound …
    notes: list[str] = field(default_factory=list)

    @property
    def has_series(self) -> bool:
        return any(t.series is not None and t.series.samples for t in self.trials)

    def trial(self, number: int) -> Trial | None:
        return next((t for t in self.trials if t.trial == number), None)

    def with_series(self) -> list[Trial]:
        return [t for t in self.trials if t.series is not None and t.series.samples]


def convergence_summary(data: TrialData) -> dict:
    """First and last (complete) trial's e_max and e_rms in degrees and the reduction factors."""
    pool = [t for t in data.trials if t.complete] or data.trials
    first, last = pool[0], pool[-1]
    return {"first": first.trial, "last": last.trial, "complete_only": pool is not data.trials,
            "e_max_first_deg": first.e_max_deg, "e_max_last_deg": last.e_max_deg,
            "e_max_reduction": first.e_max / last.e_max if last.e_max > 0 else math.inf,
            "e_rms_first_deg": first.e_rms_deg, "e_rms_last_deg": last.e_rms_deg,
            "e_rms_reduction": first.e_rms / last.e_rms if last.e_rms > 0 else math.inf}


def trial_ranges(numbers: Sequence[int]) -> str:
    """1, 2, 3, 5 -> '1–3, 5'."""
    parts, start, prev = [], None, None
    for n in [*numbers, None]:
        if start is not None and (n is None or n != prev + 1):
            parts.append(str(start) if start == prev else f"{start}–{prev}")
            start = None
        if n is not None and start is None:
            start = n
        prev = n
    return ", ".join(parts)

