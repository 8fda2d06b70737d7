"""The suite's per-run figures beyond the trials' rows, and its runs on a varied plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from first_trial import first_trial_plateau_error

from pneumatic_joint_bringup.suite import (
    PLATEAU_SETTLE_TIME,
    README_BEGIN,
    README_END,
    case_joint,
    plateau_error,
    readme_block,
    summary_markdown,
)
from pneumatic_joint_description.profile import load_profile

DT = 1e-3


def test_the_plateau_error_counts_the_settled_part_of_each_plateau_only():
    # a move (0..0.5 s), a 1.5 s plateau, a move, a 0.2 s plateau (too short to count)
    move = np.linspace(0.0, 0.1, 500)
    reference = np.concatenate([move, np.full(1500, 0.1), 0.1 - move[:300], np.full(200, 0.04)])
    error = np.zeros_like(reference)
    error[600] = 0.05  # on the plateau before it settled: not counted
    settled = 500 + round(PLATEAU_SETTLE_TIME / DT) + 10
    error[settled] = -0.002
    error[400] = 0.3  # in the move
    error[-50] = 0.01  # on the short plateau
    assert plateau_error(reference, error, reference.size, DT) == pytest.approx(0.002)
    # only the requested motion counts (a trial cycle's return is not tracked)
    assert plateau_error(reference, error, settled, DT) == 0.0


def test_a_case_name_carries_its_joint_and_plant():
    assert case_joint("open_waypoints") == "default_joint"
    assert case_joint("open_waypoints@hand_axis") == "hand_axis"
    assert case_joint("open_waypoints+heavy") == "default_joint+heavy"
    assert case_joint("small_moves@hand_axis+sticky") == "hand_axis+sticky"


def test_the_summary_has_the_new_columns_only_when_every_run_has_them():
    row = {"law": "feedback", "case": "x", "reduction": 50.0, "rms_ratio_3": 0.1,
           "worst_step": 1.0, "trials": [{}] * 20}
    assert "trials to 95" not in summary_markdown([row])
    extended = {**row, "trials_to_95": None, "plateau_error_first_deg": 0.1}
    text = summary_markdown([extended, {**extended, "case": "y", "trials_to_95": 3}])
    # a run that never reached the cut: "more than the trials run"
    assert "| >20 | 0.1000 |" in text


def test_the_readme_block_is_one_row_per_law_with_its_plants_in_one_group():
    def run(law, case, reduction, step, to_95):
        return {"law": law, "case": case, "reduction": reduction, "worst_step": step,
                "trials_to_95": to_95, "trials": [{}] * 20}

    rows = [run("feedback", "a", 150.0, 1.0, 3), run("feedback", "b", 36.1, 1.06, None),
            run("feedback", "c", 100.0, 0.9, 5),
            run("feedback", "a@hand_axis", 25.04, 1.99, 12),
            run("feedback", "a+heavy", 0.0589, 3.78, 6), run("feedback", "a+sticky", 47.7, 1.1, 6),
            run("p", "a", 21.3, 2.28, None),
            {"law": "p", "case": "a@hand_axis", "refused": "bound"}]
    block = readme_block(rows)
    lines = block.splitlines()
    assert lines[0] == README_BEGIN and lines[-1] == README_END
    assert lines[1] == ("| law | default_joint × | step | to 95 % | hand_axis × | step | to 95 % "
                        "| default_joint+plants × | step | to 95 % |")
    # the median of 150, 36.1, 100; the worst reduction and the largest step of each group;
    # a run that never reached 95 % counts as more than the trials run
    assert lines[3] == ("| feedback | 100/36.1 | 1.06 | 5/>20 | 25.0/25.0 | 1.99 | 12/12 "
                        "| 23.9/0.059 | 3.78 | 6/6 |")
    # a law without runs in a group (here refused) has no figures there
    assert lines[4] == "| p | 21.3/21.3 | 2.28 | >20/>20 | – | – | – | – | – | – |"
    assert len(lines) == 6


def test_the_plant_variant_is_the_plant_the_nominal_controller_meets():
    """With a proportional-derivative loop (no integrator) a joint comes to rest where the
    loop's torque k_p e no longer exceeds static friction, so a plateau's offset is at most
    τ_s / k_p; on the plant with a third more friction it is larger, the controller's model
    the same."""
    nominal = load_profile("default_joint")
    kp = 9.375  # the shipped loop's k_p
    offsets = {}

    for plant in (None, "sticky"):
        offsets[plant] = first_trial_plateau_error(plant=plant)
    assert 0.0 < offsets[None] <= nominal.friction.static / kp
    assert offsets[None] < offsets["sticky"] <= 1.33 * nominal.friction.static / kp
    assert math.isfinite(offsets["sticky"])
