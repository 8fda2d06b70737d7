"""Learning on the real (nonlinear, stick-slip) plant, through the offline composition.

The offline path is the ROS path without transport (``integration/test_ilc_node.py`` shows
both give the same numbers), so these are the product's learning figures.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.joint_config import config_file
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_bringup.suite import (
    load_suite,
    markdown,
    readme_block,
    refigured,
    run_case,
)
from pneumatic_joint_control.joint_controller import load_gains
from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_ilc.convergence import check_convergence, convergence_bound
from pneumatic_joint_ilc.law_config import LAW_DEFAULTS, make_law
from pneumatic_joint_ilc.laws import FeedbackErrorLaw
from pneumatic_joint_ilc.models import ClosedLoopModel


def e_max(report: dict) -> np.ndarray:
    """The e_max per trial of the one joint of an offline report, degrees."""
    return np.array([t["e_max_deg"] for t in report["joints"][0]["trials"]])


def e_rms(report: dict) -> np.ndarray:
    """The e_rms per trial of the one joint of an offline report, degrees."""
    return np.array([t["e_rms_deg"] for t in report["joints"][0]["trials"]])


SUITE_RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results" / "suite.json"


def _suite_run(law: str, case: str) -> dict:
    runs = json.loads(SUITE_RESULTS.read_text())["runs"]
    return next(r for r in runs if r["law"] == law and r["case"] == case)


@pytest.mark.parametrize("law, case", [
    ("feedback", "default_rest_move"),
    ("feedback", "open_waypoints"),
    ("feedback", "default_rest_move@hand_axis"),
    ("p", "closed_waypoints"),
])
def test_suite_figures_are_the_committed_ones(law, case):
    """The suite is deterministic: rerun offline, every trial's e_max, e_rms and start error
    equals docs/results/suite.json (which the README's tables are rendered from) to 1e-6°."""
    cases, laws = load_suite()
    (spec,) = [c for c in cases if c["name"] == case]
    row = run_case((law, laws[law], spec, len(_suite_run(law, case)["trials"])))
    committed = _suite_run(law, case)
    for ran, kept in zip(row["trials"], committed["trials"], strict=True):
        for key in ("e_max_deg", "e_rms_deg", "start_error_deg"):
            assert ran[key] == pytest.approx(kept[key], abs=1e-6), (key, ran, kept)


def test_the_default_experiment_is_the_suites_default_run_and_learns_monotonically():
    """The experiment's (and the demo's) defaults: the default law on the default trajectory
    and joint, the run of the suite's headline row, every trial to 1e-6°."""
    em = e_max(run_offline(ExperimentConfig(trials=20)))
    committed = [t["e_max_deg"] for t in _suite_run("feedback", "default_rest_move")["trials"]]
    assert em == pytest.approx(committed, abs=1e-6)
    assert em[19] <= em[0] / 90
    assert np.all(em[1:] <= 1.1 * em[:-1]), em


def test_with_sensor_noise_the_error_settles_to_a_floor_and_stays():
    """100 trials with sensor noise: after the learning transient the error stays at its floor,
    the noise's spread around it, and does not drift up."""
    em = e_max(run_offline(ExperimentConfig(trials=100, noise=True)))
    assert em[-1] <= em[0] / 10
    floor = np.median(em[50:])
    assert np.max(em[50:]) <= 2.0 * floor, em
    assert np.median(em[75:]) <= 1.25 * np.median(em[25:50]), em


def test_the_papers_p_type_learns_under_the_shipped_loop():
    """The paper's P-type (``l[k] = k_p,ILC``) under the shipped loop (no integrator: G(0) =
    1/kp) learns the default trajectory 20x."""
    report = run_offline(ExperimentConfig(law="p", trials=20))
    em, rms = e_max(report), e_rms(report)
    assert em[19] <= em[0] / 20
    assert rms[19] <= rms[0] / 30
    assert np.all(em[1:] <= 1.15 * em[:-1]), em
    joint, = report["joints"]
    assert joint["convergence_bound"] < 1.0 and joint["convergence_note"] is None


def test_the_papers_p_type_under_the_pi_loop_is_marginal_and_stays_bounded():
    """Under the PI loop (G(1) = 0) the P-type's bound is 1 as ω -> 0: accepted with the
    warning, and on this plant it does not learn within 20 trials; it must stay bounded."""
    report = run_offline(ExperimentConfig(law="p", gains_file="controller_paper.yaml",
                                          trials=20))
    assert "no monotone-convergence guarantee" in report["joints"][0]["convergence_note"]
    em = e_max(report)
    assert np.all(em < 3 * em[0])


def test_feedback_law_learns_fastest_where_the_p_type_is_slowest():
    """1 - L G of the feedback law (gain 1, no delay) is the loop's sensitivity: near 0 at low
    frequency, where the P-type's factor tends to 1 (G(0) = 0), on the paper-like PI loop."""
    profile = default_profile()
    g = load_gains(config_file("controller_paper.yaml"))
    model = ClosedLoopModel.from_gains(profile, g.kp, g.ki, g.kd, g.pressure_gain, 1e-3)
    law = FeedbackErrorLaw(1.0, g.kp, g.ki, g.kd, delay=0, dt=1e-3)
    omega = 2 * np.pi * np.array([0.1, 0.2, 0.5]) * 1e-3  # 0.1..0.5 Hz in rad/sample
    factor = np.abs(1 - law._learning_response(omega) * model.frequency_response(omega))
    assert np.all(factor < 0.2), factor
    p_type = make_law("p", {}, model, 1e-3)
    p_factor = np.abs(1 - p_type._learning_response(omega) * model.frequency_response(omega))
    assert np.all(p_factor > 0.8), p_factor
    default = make_law("feedback", {}, model, 1e-3)
    assert check_convergence(default, model) == (pytest.approx(convergence_bound(default, model)),
                                                 None)
    with pytest.raises(ValueError, match="feedback torque"):
        default.update(np.zeros(10), np.zeros(10))
    table = default.update(np.zeros(200), np.zeros(200), feedback=np.full(200, 0.3))
    # a constant feedback torque is learned as a constant table, scaled by the gain γ
    assert np.allclose(table, LAW_DEFAULTS["feedback"]["gain"] * 0.3)
    # kept where the feedback no longer asks for more, and with a forgetting factor α
    # decaying by (1 - α) per update
    assert np.allclose(default.update(table, np.zeros(200), feedback=np.zeros(200)), table)
    forgetful = make_law("feedback", {"forgetting": 0.1}, model, 1e-3)
    again = forgetful.update(table, np.zeros(200), feedback=np.zeros(200))
    assert np.allclose(again, 0.9 * table)
    assert convergence_bound(forgetful, model) < convergence_bound(default, model)


def test_readme_shows_the_suite_table_of_the_committed_results():
    """The README's suite block and docs/results/suite.md are rendered from suite.json."""
    document = json.loads(SUITE_RESULTS.read_text())
    runs = refigured(document["runs"])
    assert runs == document["runs"]  # the committed figures are those of its trials
    readme = (SUITE_RESULTS.parents[2] / "README.md").read_text()
    assert readme_block(runs) in readme
    rendered = markdown(runs, document["trials"])
    assert (SUITE_RESULTS.parent / "suite.md").read_text() == rendered
