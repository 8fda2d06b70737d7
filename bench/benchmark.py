"""What a benchmark declares: how it runs, what it measures against which baseline, its goals.

The declaration is the one source of a benchmark's description: ``python -m bench.render``
writes it into docs/benchmarks.md next to the figures of the committed run, and judges the
goals from those figures.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Goal:
    """A bound on one figure of a benchmark's results.

    Attributes:
        text: The goal as the page states it, with the figure's unit (e.g. "controller step
            p99 ≤ 50 µs").
        figure: The keys that lead from the benchmark's results (its JSON object) to the
            figure.
        bound: The bound, in the figure's unit.
        at_most: Whether the figure must stay at or below ``bound`` (else at or above it).
        percent: Whether the figure is a fraction the page shows in per cent (as ``text``
            states the bound).
    """

    text: str
    figure: tuple[str, ...]
    bound: float
    at_most: bool = True
    percent: bool = False

    def value(self, results: dict) -> float:
        """The figure in ``results``.

        Args:
            results: A benchmark's results, as written to its JSON file.

        Returns:
            The figure, in the goal's unit.

        Raises:
            KeyError: If ``results`` has no such figure.
        """
        value = results
        for key in self.figure:
            value = value[key]
        return float(value)

    def met(self, results: dict) -> bool:
        """Whether the figure in ``results`` keeps the bound (a NaN figure keeps none).

        Args:
            results: A benchmark's results, as written to its JSON file.

        Returns:
            True if the goal is met.
        """
        value = self.value(results)
        if math.isnan(value):
            return False
        return value <= self.bound if self.at_most else value >= self.bound


@dataclass(frozen=True)
class Benchmark:
    """One benchmark of ``make bench``.

    Attributes:
        run: Runs the benchmark; takes the duration of its timed loops (s) and returns its
            figures, with ``tables``: a list of tables, each a list of rows (the first the
            header), each row a list of cells (numbers or strings).
        measures: What it measures and how (Markdown, one paragraph).
        baseline: The baseline it measures in the same run (Markdown, one paragraph).
        goals: Its goals, judged from the figures ``run`` returns (none for some).
    """

    run: Callable[[float], dict]
    measures: str
    baseline: str
    goals: tuple[Goal, ...] = ()
