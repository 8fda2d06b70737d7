"""The position loop with integral action (config/controller_pi.yaml) on the stick-slip plant."""

from __future__ import annotations

import numpy as np
from first_trial import first_trial_plateau_error

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.joint_config import config_file
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_control.joint_controller import load_gains
from pneumatic_joint_description.profile import default_profile

PI_LOOP = "controller_pi.yaml"


def test_without_learning_the_pi_loop_holds_the_plateaus_the_pd_loop_cannot():
    """Without an integrator a joint stops where k_p e falls below static friction, up to
    τ_s / k_p off. The PI loop's integrator breaks it loose again; after a breakaway the torque
    in excess of sliding friction (at most τ_s - τ_c) is taken back by k_p within about
    (τ_s - τ_c) / k_p, so the joint settles that close to its plateau."""
    friction = default_profile().friction
    pd, pi = load_gains(config_file("controller.yaml")), load_gains(config_file(PI_LOOP))
    offset_pd = first_trial_plateau_error(gains_file=None)
    offset_pi = first_trial_plateau_error(gains_file=PI_LOOP)
    assert 0.5 * friction.static / pd.kp < offset_pd <= friction.static / pd.kp
    assert offset_pi <= (friction.static - friction.coulomb) / pi.kp
    assert np.degrees(offset_pi) <= 0.2


def test_the_default_law_learns_monotonically_under_the_pi_loop():
    report, = run_offline(ExperimentConfig(gains_file=PI_LOOP, trials=20))["joints"]
    e_max = np.array([t["e_max_deg"] for t in report["trials"]])
    assert report["convergence_bound"] < 1.0
    assert e_max[0] / e_max[-1] >= 20
    assert np.all(e_max[1:] <= 1.1 * e_max[:-1])


def test_the_integrator_transfer_makes_the_p_type_learn_under_the_pi_loop():
    """The paper's P-type under integral action is marginal (G(1) = 0) and hunts the torque the
    integrator left on each plateau; with the integrator's torque moved into the table (law
    "pi") the bound is below 1 and it learns several times further in 20 trials."""
    runs = {law: run_offline(ExperimentConfig(law=law, gains_file=PI_LOOP, trials=20,
                                              law_params={"gain": 60.0, "delay": 20}))
            ["joints"][0] for law in ("p", "pi")}
    assert runs["p"]["convergence_note"] is not None
    assert runs["pi"]["convergence_bound"] < 1.0 and runs["pi"]["convergence_note"] is None
    last = {law: run["trials"][-1]["e_max_deg"] for law, run in runs.items()}
    assert last["pi"] < 0.5 * last["p"]
