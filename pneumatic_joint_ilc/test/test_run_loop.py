"""The loop a run is learned with: the gains its start event carries, read and modelled."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from pneumatic_joint_control.gain_values import GAIN_NAMES, gain_values
from pneumatic_joint_control.joint_controller import ControllerGains, GainsError
from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_ilc.learner import IterativeLearner, build_learning
from pneumatic_joint_ilc.learning import Assembler, Learner
from pneumatic_joint_ilc.run_loop import differing_gains, run_gains

DT = 1e-3
TID = "0123456789abcdef"
#: The controller's loop, other than the ILC's declared (built-in) one: the PI loop of
#: config/controller_pi.yaml (with a torque limit), and a law whose tables are computed on the
#: model of the loop (the norm-optimal law inverts it).
RUN_GAINS = ControllerGains(kp=60.0, ki=600.0, integral_deadband=5e-4, torque_limit=8.0)
LAW = "norm_optimal"


def start_event(*joint_gains: ControllerGains):
    """A run's start event as the controller fills it: an array per gain, a value per joint."""
    values = [gain_values(gains) for gains in joint_gains]
    return SimpleNamespace(**{name: [v[name] for v in values] for name in GAIN_NAMES})


def test_the_start_event_gives_each_joints_gains_back():
    event = start_event(ControllerGains(), RUN_GAINS)
    assert event.torque_limit == [0.0, 8.0]  # automatic is 0
    assert run_gains(event, 2) == [ControllerGains(), RUN_GAINS]


@pytest.mark.parametrize("event, message", [
    (SimpleNamespace(**{name: [] for name in GAIN_NAMES}),
     r"carries 0 kp, 0 ki, .* values, not one per joint \(1\)"),
    (start_event(ControllerGains(), ControllerGains()), r"2 kp, .* not one per joint \(1\)"),
    (SimpleNamespace(**{**start_event(ControllerGains()).__dict__, "kd": [math.nan]}),
     "joint 0: gain 'kd' must be a finite number"),
    (SimpleNamespace(**{**start_event(ControllerGains()).__dict__, "pressure_gain": [0.0]}),
     "joint 0: pressure_gain must be > 0"),
])
def test_gains_the_model_cannot_use_are_refused_with_the_reason(event, message):
    with pytest.raises(GainsError, match=message):
        run_gains(event, 1)


def test_the_differing_gains_are_named():
    assert differing_gains([ControllerGains()], [ControllerGains()]) == []
    assert differing_gains([ControllerGains(), RUN_GAINS],
                           [ControllerGains(), ControllerGains()]) == ["kp", "ki",
                                                                       "torque_limit",
                                                                       "integral_deadband"]


def trial(error: np.ndarray):
    """A complete trial's records of one joint: ``error`` (rad), no feedforward yet, the
    feedback torque of a stiff loop on it (N m)."""
    assembler = Assembler(1)
    for k, e in enumerate(error):
        assembler.add(1, k, TID, [0.0], [-e], [e], [0.0], [30.0 * e])
    return assembler.finish(1, TID, error.size, True)


def learner_on(gains: ControllerGains) -> tuple[Learner, float]:
    law, bound, _ = build_learning(default_profile(), gains, DT, LAW, {})
    return Learner([IterativeLearner(law, bound, DT)]), bound


def test_a_run_with_other_gains_is_learned_with_the_model_of_their_loop():
    declared, declared_bound = learner_on(ControllerGains())
    run, run_bound = learner_on(RUN_GAINS)
    assert run_bound != declared_bound
    # What the node does at the run's start: the run's gains, then every joint's law on them.
    gains = run_gains(start_event(RUN_GAINS), 1)
    assert differing_gains(gains, [ControllerGains()]) == ["kp", "ki", "torque_limit",
                                                           "integral_deadband"]
    law, bound, _ = build_learning(default_profile(), gains[0], DT, LAW, {})
    declared.set_laws([(law, bound)])
    assert declared.bound == run_bound
    error = 0.01 * np.sin(np.linspace(0.0, 2.0 * np.pi, 500)) ** 2
    taken = declared.decide(TID, 1, trial(error), [error.size], error.size)
    wanted = run.decide(TID, 1, trial(error), [error.size], error.size)
    unchanged, _ = learner_on(ControllerGains())
    other = unchanged.decide(TID, 1, trial(error), [error.size], error.size)
    assert taken.learned and np.array_equal(taken.tables[0], wanted.tables[0])
    assert not np.allclose(taken.tables[0], other.tables[0])
    assert declared.tables[TID].history[-1]["convergence_bound"] == run_bound

