"""Where the report's figures put things: Fig. 7a's zoom covers no data, Fig. 7b shows the
first and the last trial of any run."""

from __future__ import annotations

import numpy as np
import pytest

from pneumatic_joint_bringup.report.figures import error_trials, figure_tracking
from pneumatic_joint_bringup.report.trials import Trial, TrialData
from pneumatic_joint_ilc.trial_record import TrialRecord

DT = 1e-3


def trial(number: int, reference: np.ndarray, error: np.ndarray) -> Trial:
    n = reference.size
    series = TrialRecord(trial=number, trajectory_id="t", k=np.arange(n), reference=reference,
                         angle=reference - error, error=error,
                         feedforward_torque=np.zeros(n), feedback_torque=np.zeros(n),
                         incomplete_reason=None)
    return Trial(trial=number, e_max=float(np.max(np.abs(error))),
                 e_rms=float(np.sqrt(np.mean(error ** 2))), complete=True, series=series)


def run(trials: int, reference: np.ndarray) -> TrialData:
    t = np.arange(reference.size) * DT
    return TrialData(trials=[trial(j, reference, 0.01 / j * np.sin(7 * t) ** 2)
                             for j in range(1, trials + 1)], sample_period=DT)


# A 3 s trajectory whose curves pass through every corner of the axes (the zoom used to go
# into the corner with the fewest points, over the data), one that leaves room, one flat start.
TIME = np.arange(3000) * DT
REFERENCES = {"sine through every corner": np.radians(60) * np.sin(2 * np.pi * TIME / 1.5),
              "one slow move": np.radians(60) * np.clip(TIME - 1.0, 0, 1),
              "plateau then move": np.radians(45) * (TIME > 0.75) * np.minimum(1, TIME - 0.75)}


@pytest.mark.parametrize("reference", REFERENCES.values(), ids=REFERENCES.keys())
def test_the_zoom_of_fig_7a_covers_no_data(reference):
    fig = figure_tracking(run(2, reference))
    ax = fig.axes[0]
    (inset,) = ax.child_axes
    fig.canvas.draw()
    box = inset.get_window_extent()
    for line in ax.lines:
        xy = ax.transData.transform(np.column_stack([line.get_xdata(), line.get_ydata()]))
        inside = ((xy[:, 0] > box.x0) & (xy[:, 0] < box.x1)
                  & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1))
        assert not inside.any(), f"the zoom covers {inside.sum()} points of {line.get_label()}"


@pytest.mark.parametrize(("trials", "shown"), [(1, [1]), (3, [1, 3]), (5, [1, 5]),
                                               (8, [1, 5, 8]), (20, [1, 5, 20]),
                                               (25, [1, 5, 20, 25])])
def test_fig_7b_shows_the_papers_trials_and_always_the_first_and_the_last(trials, shown):
    reference = REFERENCES["one slow move"]
    assert [t.trial for t in error_trials(run(trials, reference))] == shown
