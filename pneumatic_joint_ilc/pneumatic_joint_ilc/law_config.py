"""The learning laws by parameter: names, defaults, the "unset" value, and the factory.

A law is configured by named parameters (``PARAMETER_NAMES``): the ILC node's ROS parameters,
the experiment's ``law_params`` and a joint's tuning file (``law_tuning``) all use these names.
``make_law`` layers them: ``COMMON_DEFAULTS`` and ``LAW_DEFAULTS``, then the joint's tuning,
then every parameter that is not at its ``UNSET`` value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from .argument_checks import check_int, check_number
from .laws import (
    FastStartLaw,
    FeedbackErrorLaw,
    LearningLaw,
    NormOptimalLaw,
    PDTypeLaw,
    PITypeLaw,
    PTypeLaw,
    RelaxedLaw,
)
from .models import ClosedLoopModel
from .q_filters import ButterworthQ, GaussianQ, IdentityQ, QFilter

# Defaults of ``make_law``: chosen on the trajectory suite (pneumatic_joint_bringup's
# config/suite.yaml) for the default joint under its shipped loop (controller.yaml); the P- and
# PD-type for the paper-like loop (controller_paper.yaml). Other joints take their own values
# from config/learning.yaml; ``convergence.check_convergence`` refuses those that violate the
# bound.
LAW_DEFAULTS: dict[str, dict[str, object]] = {
    "p": {"gain": 10.0, "delay": 35, "q_cutoff_hz": 20.0},
    "pd": {"gain": 10.0, "derivative_gain": 0.02, "delay": 35, "q_cutoff_hz": 20.0},
    # The P-type with the integrator transfer, for a loop with integral action
    # (controller_pi.yaml); its integral gain is the loop's k_I.
    "pi": {"gain": 60.0, "delay": 20, "q_cutoff_hz": 20.0},
    # γ = 0.5, v = 10 (pressure loop + valve lag), Butterworth Q (order 4, forward-backward)
    # at 30 Hz.
    "feedback": {"gain": 0.5, "delay": 10, "q_filter": "butterworth", "q_order": 4,
                 "q_cutoff_hz": 30.0},
    # The feedback law (these are its steady parameters) after a fast start (FAST_START).
    "feedback_fast": {"gain": 0.5, "delay": 10, "q_filter": "butterworth", "q_order": 4,
                      "q_cutoff_hz": 30.0},
    # λ = 3e-4 and a 7 Hz Q: stiction makes the response to table changes above ~10 Hz
    # erratic; on a linear loop λ = 1e-5 and a 40 Hz Q learn far faster.
    "norm_optimal": {"error_weight": 1.0, "input_weight": 3e-4, "iterations": 50,
                     "q_cutoff_hz": 7.0},
}
#: The start of "feedback_fast": the feedback law at γ = 1 behind a Gaussian Q of 7 Hz for a
#: new table's first two updates (chosen on the suite: 95 % of trial 1's RMS error gone by
#: trial 3 or 4; at 10-15 Hz the steady law's later steps grew more).
FAST_START = {"gain": 1.0, "q_cutoff_hz": 7.0, "trials": 2}
#: The default law of the ILC node, the experiment command and the demo.
DEFAULT_LAW = "feedback"
#: Parameters every law takes, with their defaults.
COMMON_DEFAULTS: dict[str, object] = {"q_filter": "gaussian", "q_order": 2,
                                      "torque_limit": math.inf, "forgetting": 0.0,
                                      "step_relaxation": 1.0}
#: The value of each law parameter that means "not set: use the joint's tuning, else the law's
#: default". A ROS parameter cannot be absent, so the ILC node declares its law parameters with
#: these values (and their types, which the experiment matches).
UNSET: dict[str, object] = {"gain": 0.0, "derivative_gain": 0.0, "delay": -1, "forgetting": -1.0,
                            "q_cutoff_hz": 0.0, "error_weight": 0.0, "input_weight": 0.0,
                            "iterations": 0, "q_filter": "", "q_order": 0,
                            "step_relaxation": 0.0}
#: Every parameter name ``make_law`` takes.
PARAMETER_NAMES = frozenset(UNSET) | frozenset(COMMON_DEFAULTS)


def _make_q(kind: object, cutoff: float, order: object, dt: float) -> QFilter:
    """The Q filter named by ``kind`` ("gaussian", "butterworth" or "none"); cutoff in Hz."""
    if kind == "none":
        return IdentityQ()
    if kind == "gaussian":
        return GaussianQ(cutoff_hz=cutoff, dt=dt)
    if kind == "butterworth":
        return ButterworthQ(check_int("q_order", order, 1), cutoff, dt)
    raise ValueError(f"unknown q_filter {kind!r}; known: 'gaussian', 'butterworth', 'none'")


def make_law(name: str, params: Mapping[str, object], model: ClosedLoopModel | None,
             dt: float, torque_limit: float | None = None,
             tuning: Mapping[str, object] | None = None) -> LearningLaw:
    """Build a law from node parameters.

    Parameter names (all optional; ``PARAMETER_NAMES``):

    - ``gain``: P-type (and PI-type) k_p,ILC, or the PD's proportional gain, N m/rad; the
      feedback-error law's γ (dimensionless);
    - ``derivative_gain``: the PD's gain on de/dt, N m s/rad;
    - ``delay``: v, samples (P, PI, PD and feedback; the norm-optimal law takes its delays from
      the model);
    - ``q_filter``: "gaussian", "butterworth" or "none"; ``q_cutoff_hz``: its -3 dB
      frequency, Hz; ``q_order``: the Butterworth order of one pass;
    - ``error_weight``, ``input_weight``, ``iterations``: the norm-optimal law's weight_e
      (1/rad²), weight_du (1/(N m)²) and CG iteration limit;
    - ``torque_limit``: table saturation, N m (or the ``torque_limit`` argument);
    - ``forgetting``: α of Q((1 - α) u + L e), 0 <= α < 1;
    - ``step_relaxation``: the factor of the step for each repeated rise of the error
      (``RelaxedLaw``), 0 < value <= 1; 1: the law's own step always.

    A value of None or its ``UNSET`` value (0, -1 for the delay, "" for the filter) selects
    the joint's ``tuning``, else the law's default (``LAW_DEFAULTS``). Parameters that the
    chosen law does not use are ignored, so that a node can pass all of its parameters and
    switch laws at run time; unknown names are an error.

    Args:
        name: "p", "pi", "pd", "feedback", "feedback_fast" or "norm_optimal" ("pi": the
            P-type with the loop's integrator transfer, its integral gain the model's k_I;
            "feedback_fast": the feedback law after the fast start ``FAST_START``, the
            parameters those of its steady part).
        params: Parameter values by name.
        model: Closed-loop model; required by "norm_optimal".
        dt: Sample period of the trials, s.
        torque_limit: Table saturation, N m, if not given in ``params``.
        tuning: The joint's own defaults (``law_tuning``), between ``LAW_DEFAULTS`` and
            ``params``.

    Returns:
        The law.

    Raises:
        ValueError: Unknown law or parameter, or a bad value; the message says which.
    """
    if name not in LAW_DEFAULTS:
        raise ValueError(f"unknown learning law {name!r}; known: {sorted(LAW_DEFAULTS)}")
    unknown = sorted(set(params) - PARAMETER_NAMES)
    if unknown:
        raise ValueError(f"unknown ILC parameter(s) {unknown}; known: {sorted(PARAMETER_NAMES)}")
    if torque_limit is not None and params.get("torque_limit") is not None:
        raise ValueError("torque_limit given both as a parameter and as an argument")
    dt = check_number("dt", dt, 0.0, strict=True)
    p: dict[str, object] = {**COMMON_DEFAULTS, **LAW_DEFAULTS[name], **(tuning or {})}
    if torque_limit is not None:
        p["torque_limit"] = torque_limit
    for key, value in params.items():
        if value is not None and not (key in UNSET and value == UNSET[key]):
            p[key] = value
    limit = check_number("torque_limit", p["torque_limit"], 0.0, strict=True, allow_inf=True)
    q = _make_q(p["q_filter"], check_number("q_cutoff_hz", p["q_cutoff_hz"], 0.0, strict=True),
                p["q_order"], dt)
    relaxation = check_number("step_relaxation", p["step_relaxation"], 0.0, strict=True)
    if not relaxation <= 1.0:
        raise ValueError(f"step_relaxation must be in (0, 1], got {relaxation!r}")
    law = _law_of(name, p, model, dt, q, limit)
    return law if relaxation == 1.0 else RelaxedLaw(law, relaxation)


def _law_of(name: str, p: Mapping[str, object], model: ClosedLoopModel | None, dt: float,
            q: QFilter, limit: float) -> LearningLaw:
    """The law ``name`` of the layered parameters ``p`` (``make_law``), not relaxed."""
    forgetting = p["forgetting"]
    if name == "p":
        return PTypeLaw(check_number("gain", p["gain"], 0.0, strict=True),
                        check_int("delay", p["delay"], 0), q, limit, forgetting)
    if name == "pd":
        return PDTypeLaw(check_number("gain", p["gain"], 0.0),
                         check_number("derivative_gain", p["derivative_gain"], 0.0),
                         check_int("delay", p["delay"], 0), q, dt, limit, forgetting)
    if model is None:
        raise ValueError(f"law {name!r} needs a closed-loop model")
    if name == "pi":
        if model.feedback_gains is None or not model.feedback_gains[1] > 0:
            raise ValueError("law 'pi' needs a model of a loop with integral action (ki > 0)")
        return PITypeLaw(check_number("gain", p["gain"], 0.0, strict=True),
                         model.feedback_gains[1], check_int("delay", p["delay"], 0), q, dt,
                         limit, forgetting, model.integral_deadband)
    if name in ("feedback", "feedback_fast"):
        if model.feedback_gains is None:
            raise ValueError(f"law {name!r} needs a model built from the controller gains")
        delay = check_int("delay", p["delay"], 0)
        steady = FeedbackErrorLaw(check_number("gain", p["gain"], 0.0, strict=True),
                                  *model.feedback_gains, delay, q, dt, limit, forgetting)
        if name == "feedback":
            return steady
        start = FeedbackErrorLaw(FAST_START["gain"], *model.feedback_gains, delay,
                                 GaussianQ(cutoff_hz=FAST_START["q_cutoff_hz"], dt=dt), dt,
                                 limit, forgetting)
        return FastStartLaw(name, start, steady, FAST_START["trials"])
    if not math.isclose(model.dt, dt, rel_tol=1e-9):
        raise ValueError(f"the model's sample period {model.dt:g} s differs from dt {dt:g} s")
    return NormOptimalLaw(model, check_number("error_weight", p["error_weight"], 0.0, strict=True),
                          check_number("input_weight", p["input_weight"], 0.0, strict=True),
                          q, check_int("iterations", p["iterations"], 1), limit, forgetting)
