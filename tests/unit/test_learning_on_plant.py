"""Learning on the real (nonlinear, stick-slip) plant, through the offline composition.

The offline path is the ROS path without transport (tests/integration/test_ilc_node.py shows
both give the same numbers), so these are the product's learning figures.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_control.joint_controller import default_gains
from pneumatic_joint_ilc.laws import LAW_DEFAULTS, FeedbackErrorLaw, check_convergence, make_law
from pneumatic_joint_ilc.models import ClosedLoopModel
from pneumatic_joint_sim.profile import JointProfile, load_profile


def e_max(report: dict) -> np.ndarray:
    return np.array([t["e_max_deg"] for t in report["trials"]])


def e_rms(report: dict) -> np.ndarray:
    return np.array([t["e_rms_deg"] for t in report["trials"]])


@pytest.fixture(scope="module")
def feedback_run() -> dict:
    return run_offline(ExperimentConfig(law="feedback", trials=20))


def test_feedback_law_learns_the_friction_monotonically(feedback_run):
    em, rms = e_max(feedback_run), e_rms(feedback_run)
    assert 1.0 < em[0] < 3.0  # trial 1 is the feedback alone (paper: ~1.8°)
    assert em[19] <= em[0] / 50
    assert rms[19] <= rms[0] / 100
    # no bad learning transient
    assert np.all(em[1:] <= 1.1 * em[:-1]), em


# The stiction-damped loop (README, Results), as shipped for the nodes, with its law's gain.
STICTION_DAMPED_FILE = Path(__file__).resolve().parents[2] / "pneumatic_joint_control" / \
    "config" / "controller_stiction_damped.yaml"
STICTION_DAMPED_LAW = {"gain": 0.5}


def test_feedback_law_on_the_stiction_damped_loop_learns_a_hundredfold():
    """Just after a breakaway the friction falls with speed faster than the loop damps it
    (d tau_f/d omega < -(k_d + b)): the motion there is locally unstable, and the default
    loop's learning stalls at ~55x in 20 trials on it. With k_d + b above the steepest slope the
    feedback-error law reaches the issue's 100x in 20 trials (136x), monotonically."""
    gains = yaml.safe_load(STICTION_DAMPED_FILE.read_text())
    friction = load_profile("default_joint").friction
    # max over omega of (tau_s - tau_c) d/d omega exp(-(omega/omega_s)^2), at omega_s/sqrt 2
    steepest = ((friction.static - friction.coulomb) * math.sqrt(2.0) * math.exp(-0.5)
                / friction.stribeck_velocity)
    assert default_gains().kd + friction.viscous < steepest < gains["kd"] + friction.viscous
    em = e_max(run_offline(ExperimentConfig(law="feedback", trials=20, gains=gains,
                                            law_params=STICTION_DAMPED_LAW)))
    assert 1.0 < em[0] < 3.0
    assert em[19] <= em[0] / 120
    assert np.all(em[1:] <= 1.1 * em[:-1]), em


def test_hand_axis_learns_tenfold_with_its_own_tuning():
    """Paper Remark 4.1: the hand axis (friction ~30 % of its torque) with the Q of
    config/learning.yaml learns its ~9° friction error down 10x in 20 trials, monotonically."""
    em = e_max(run_offline(ExperimentConfig(law="feedback", profile="hand_axis", trials=20)))
    assert em[0] > 5.0  # the feedback alone: far worse than the default joint
    assert em[19] <= em[0] / 10
    assert np.all(em[1:] <= 1.1 * em[:-1]), em


def test_the_papers_p_type_learns_under_a_pd_position_loop():
    """The paper's P-type (``l[k] = k_p,ILC``) with the position loop's integrator off
    (``ki = 0`` for the controller and the ILC's model): 20x e_max and 30x e_rms in 20 trials
    (issue figures), no bad transient. The PD loop alone leaves more than the PI (the
    friction's plateau offsets stay), still inside the paper's range."""
    report = run_offline(ExperimentConfig(law="p", gains={"ki": 0.0}, trials=20))
    em, rms = e_max(report), e_rms(report)
    assert 1.0 < em[0] < 3.0
    assert em[19] <= em[0] / 20
    assert rms[19] <= rms[0] / 30
    assert np.all(em[1:] <= 1.1 * em[:-1]), em
    assert report["convergence_bound"] < 1.0


def test_the_papers_p_type_under_the_pi_loop_stays_bounded():
    """Documented limitation: under the PI loop (G(0) = 0) the P-type does not learn within
    20 trials on this plant (stiction winds the table up on the plateaus); it must at least
    stay bounded."""
    em = e_max(run_offline(ExperimentConfig(law="p", trials=20)))
    assert np.all(em < 3 * em[0])


def test_feedback_law_learns_fastest_where_the_p_type_is_slowest():
    """1 - L G of the feedback law (gain 1, no delay) is the loop's sensitivity: near 0 at low
    frequency, where the P-type's factor tends to 1 (G(0) = 0)."""
    profile = JointProfile()
    g = default_gains()
    model = ClosedLoopModel.from_gains(profile, g.kp, g.ki, g.kd, g.pressure_gain, 1e-3)
    law = FeedbackErrorLaw(1.0, g.kp, g.ki, g.kd, delay=0, dt=1e-3)
    omega = 2 * np.pi * np.array([0.1, 0.2, 0.5]) * 1e-3  # 0.1..0.5 Hz in rad/sample
    factor = np.abs(1 - law._learning_response(omega) * model.frequency_response(omega))
    assert np.all(factor < 0.2), factor
    p_type = make_law("p", {}, model, 1e-3)
    p_factor = np.abs(1 - p_type._learning_response(omega) * model.frequency_response(omega))
    assert np.all(p_factor > 0.8), p_factor
    default = make_law("feedback", {}, model, 1e-3)
    assert check_convergence(default, model) < 1.0
    with pytest.raises(ValueError, match="feedback torque"):
        default.update(np.zeros(10), np.zeros(10))
    table = default.update(np.zeros(200), np.zeros(200), feedback=np.full(200, 0.3))
    # a constant feedback torque is learned as a constant table, scaled by the gain γ
    assert np.allclose(table, LAW_DEFAULTS["feedback"]["gain"] * 0.3)
