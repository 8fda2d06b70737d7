"""Closed-loop model G (τ_ILC -> φ): linearisation, lifted products, identification."""

import math
import tracemalloc

import numpy as np
import pytest
from scipy import signal

from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_ilc.convergence import convergence_bound
from pneumatic_joint_ilc.laws import PTypeLaw
from pneumatic_joint_ilc.models import ClosedLoopModel
from pneumatic_joint_ilc.q_filters import GaussianQ

DT = 1e-3
# The gains of the paper-like loop, config/controller_paper.yaml (triple pole at 12.5 rad/s).
GAINS = {"kp": 9.375, "ki": 39.0625, "kd": 0.75, "pressure_gain": 150.0}


@pytest.fixture(scope="module")
def model():
    return ClosedLoopModel.from_gains(default_profile(), dt=DT, **GAINS)


def test_sign_convention_more_torque_more_angle(model):
    # A positive torque step moves the joint forward before the integrator takes it back.
    response = model.apply(np.ones(3000))
    assert response[200] > 0
    assert np.max(response) > 0 > np.min(response) * 1e3  # never noticeably negative
    omega = 2 * math.pi * np.array([0.5, 1.0, 2.0]) * DT
    assert np.all(model.frequency_response(omega).real > 0)


def test_integral_action_gives_zero_dc_gain(model):
    peak = np.max(np.abs(model.frequency_response(np.linspace(0, math.pi, 1000))))
    assert abs(model.frequency_response(np.array([0.0]))[0]) < 1e-6 * peak
    # low frequencies: G ≈ s / ki
    omega = 2 * math.pi * 0.01 * DT
    expected = omega / DT / GAINS["ki"]
    assert abs(model.frequency_response(np.array(omega))) == pytest.approx(expected, rel=0.02)


def test_without_integral_action_the_dc_gain_is_one_over_kp():
    """A PD loop (ki = 0): the factor s common to numerator and denominator is cancelled, so
    the model is of order 4, stable, and G(0) = 1/kp (a constant torque moves the joint)."""
    pd = ClosedLoopModel.from_gains(default_profile(), dt=DT, **{**GAINS, "ki": 0.0})
    assert pd.a.size - 1 == 4 and np.all(np.abs(np.roots(pd.a)) < 1.0)
    assert pd.frequency_response(np.array([0.0]))[0] == pytest.approx(1.0 / GAINS["kp"])
    assert pd.apply(np.ones(5000))[-1] == pytest.approx(1.0 / GAINS["kp"], rel=1e-3)


def test_apply_equals_the_lifted_convolution(model):
    u = np.random.default_rng(0).standard_normal(3000)
    np.testing.assert_allclose(model.apply(u), signal.lfilter(model.b, model.a, u),
                               rtol=0, atol=1e-12 * np.abs(u).sum())
    g = model.impulse_response(50)
    lifted = np.tril(np.array([[g[i - j] if i >= j else 0.0 for j in range(50)]
                               for i in range(50)]))
    np.testing.assert_allclose(model.apply(u[:50]), lifted @ u[:50], atol=1e-15)
    np.testing.assert_allclose(model.apply_transpose(u[:50]), lifted.T @ u[:50], atol=1e-15)


def test_transpose_is_the_adjoint(model):
    rng = np.random.default_rng(1)
    u, e = rng.standard_normal((2, 7001))
    assert model.apply(u) @ e == pytest.approx(u @ model.apply_transpose(e), rel=1e-10)


def test_impulse_response_is_causal_and_matches_the_frequency_response(model):
    g = model.impulse_response(20000)
    assert g[0] == 0.0  # zero-order hold: the table acts from the next sample on
    assert abs(g[-1]) < 1e-12 * np.max(np.abs(g))  # the loop has settled
    omega = np.array([0.001, 0.01, 0.1, 1.0])
    dtft = np.exp(-1j * np.outer(omega, np.arange(g.size))) @ g
    np.testing.assert_allclose(model.frequency_response(omega), dtft, rtol=1e-6, atol=1e-12)


def test_transport_delay_shifts_the_response():
    delayed = ClosedLoopModel.from_gains(default_profile(), dt=DT, transport_delay=3, **GAINS)
    plain = ClosedLoopModel.from_gains(default_profile(), dt=DT, **GAINS)
    np.testing.assert_allclose(delayed.impulse_response(500)[3:],
                               plain.impulse_response(497), atol=1e-15)


def test_unstable_or_invalid_gains_are_refused():
    with pytest.raises(ValueError, match="stabilise"):
        ClosedLoopModel.from_gains(default_profile(), kp=9.0, ki=4000.0, kd=0.0,
                                   pressure_gain=150.0, dt=DT)
    with pytest.raises(ValueError, match="kp"):
        ClosedLoopModel.from_gains(default_profile(), kp=-1.0, ki=1.0, kd=0.1,
                                   pressure_gain=150.0, dt=DT)
    with pytest.raises(ValueError, match="finite"):
        ClosedLoopModel.from_gains(default_profile(), kp=math.nan, ki=1.0, kd=0.1,
                                   pressure_gain=150.0, dt=DT)


def test_large_trials_are_applied_in_n_log_n(model):
    u = np.random.default_rng(2).standard_normal(100_000)
    tracemalloc.start()
    for _ in range(5):
        y = model.apply(u)
        z = model.apply_transpose(y)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50 * u.nbytes  # FFT convolution: O(N) memory, no dense N x N matrix
    assert np.all(np.isfinite(z))


def _recorded_trials(model, trials=6, noise=2e-6):
    """Trials of a P-type ILC on ``model``: tables and errors as the ILC node records them."""
    n = 3000
    k = np.arange(n)
    friction = 0.3 * np.tanh(np.sin(2 * math.pi * k / n) / 0.1)
    rng = np.random.default_rng(3)
    law = PTypeLaw(12.0, 30, GaussianQ(sigma_samples=8))
    u = np.zeros(n)
    us, es = [], []
    for _ in range(trials):
        e = model.apply(friction - u) + noise * rng.standard_normal(n)
        us.append(u)
        es.append(e)
        u = law.update(u, e)
    return np.array(us), np.array(es)


def test_identified_fir_matches_the_loop_in_the_excited_band(model):
    us, es = _recorded_trials(model)
    fir = ClosedLoopModel.identify(us, es, n_taps=1000, dt=DT)
    assert fir.a.tolist() == [1.0] and fir.b.size == 1000
    omega = 2 * math.pi * np.array([0.5, 1.0, 2.0, 4.0, 8.0]) * DT
    true = model.frequency_response(omega)
    np.testing.assert_allclose(fir.frequency_response(omega), true, rtol=0.1,
                               atol=0.02 * np.max(np.abs(true)))
    # a law checked on the identified model gets nearly the same bound as on the true one
    law = PTypeLaw(12.0, 30, GaussianQ(sigma_samples=8))
    assert convergence_bound(law, fir) == pytest.approx(convergence_bound(law, model), abs=0.01)


def test_identification_needs_changing_tables():
    flat = np.zeros((3, 100))
    with pytest.raises(ValueError, match="never changed"):
        ClosedLoopModel.identify(flat, flat, n_taps=10, dt=DT)
    with pytest.raises(ValueError, match="M >= 2"):
        ClosedLoopModel.identify(flat[:1], flat[:1], n_taps=10, dt=DT)
    with pytest.raises(ValueError, match="n_taps"):
        ClosedLoopModel.identify(np.ones((2, 5)), np.ones((2, 5)), n_taps=6, dt=DT)
