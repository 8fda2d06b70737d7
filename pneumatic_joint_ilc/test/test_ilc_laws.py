"""Learning laws on a synthetic linear closed loop, the convergence check and the factory.

The synthetic loop is the linearised model of the joint controller (``ClosedLoopModel.
from_gains``) with the gains of the paper-like loop (the bringup's controller_paper.yaml). Each
trial gives e_j = G (d - u_j) (+ noise): d is the friction torque of the default joint along the
reference (Stribeck, as the plant has it), which the ILC has to learn; e_0 ≈ 1.7°.
"""

import math
import re
import tracemalloc

import numpy as np
import pytest

from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_ilc.convergence import (
    MARGINAL_TOLERANCE,
    ConvergenceError,
    check_convergence,
    convergence_bound,
    marginal_frequency,
    spectral_radius_estimate,
)
from pneumatic_joint_ilc.law_config import LAW_DEFAULTS, make_law
from pneumatic_joint_ilc.laws import (
    MIN_STEP,
    NormOptimalLaw,
    PDTypeLaw,
    PTypeLaw,
    RelaxedLaw,
)
from pneumatic_joint_ilc.models import ClosedLoopModel
from pneumatic_joint_ilc.q_filters import IdentityQ

DT = 1e-3
GAINS = {"kp": 9.375, "ki": 39.0625, "kd": 0.75, "pressure_gain": 150.0}
# P- and PD-type tuning for this linear PI loop. The laws' defaults are tuned for the PD loop
# (ki = 0) on the nonlinear plant, under which the P-type learns there; on this linear loop
# the friction torque reaches the error through G, whose G(0) = 0 hides its slow part too.
LINEAR_PI_TUNING = {"gain": 14.0, "delay": 35, "q_cutoff_hz": 26.5}
PROFILE = default_profile()


def _reference(dt=DT):
    """Rest and move: 0 -> 75° -> -45° -> 0 with smooth (quintic) moves, 6.8 s."""
    plateaus = [(0.5, 0.0), (1.0, math.radians(75)), (1.0, math.radians(-45)), (1.5, 0.0)]
    moves = [0.8, 1.2, 0.8]
    pieces = [np.full(round(plateaus[0][0] / dt), plateaus[0][1])]
    for (_, start), (rest, end), move in zip(plateaus[:-1], plateaus[1:], moves, strict=True):
        s = np.arange(round(move / dt)) / round(move / dt)
        pieces.append(start + (end - start) * (10 * s**3 - 15 * s**4 + 6 * s**5))
        pieces.append(np.full(round(rest / dt), end))
    return np.concatenate(pieces)


def _friction(velocity):
    fr = PROFILE.friction
    r = velocity / fr.stribeck_velocity
    return np.sign(velocity) * (fr.coulomb + (fr.static - fr.coulomb) * np.exp(-r * r))


@pytest.fixture(scope="module")
def model():
    return ClosedLoopModel.from_gains(PROFILE, dt=DT, **GAINS)


@pytest.fixture(scope="module")
def disturbance():
    return _friction(np.gradient(_reference(), DT))


def _run(law, model, d, trials, noise=0.0, seed=0):
    """e_max of the true error per trial (trial 0: feedback only) and the last table."""
    rng = np.random.default_rng(seed)
    u = np.zeros(d.size)
    e_max = []
    for _ in range(trials + 1):
        e = model.apply(d - u)
        e_max.append(np.max(np.abs(e)))
        u = law.update(u, e + noise * rng.standard_normal(d.size))
    return np.array(e_max), u


def _p_law(**kw):
    return make_law("p", {**LINEAR_PI_TUNING, **kw}, None, DT)


def _norm_optimal(model, **kw):
    return make_law("norm_optimal", kw, model, DT)


def test_feedback_alone_leaves_the_papers_error(model, disturbance):
    e0 = np.max(np.abs(model.apply(disturbance)))
    assert 1.2 < math.degrees(e0) < 2.2


def test_p_type_learns_20x_in_20_trials_without_transient_growth(model, disturbance):
    law = _p_law()
    e_max, _ = _run(law, model, disturbance, 20)
    assert e_max[0] / e_max[20] >= 20
    assert np.all(e_max[1:] <= 1.1 * e_max[:-1])


def test_norm_optimal_learns_100x_in_20_trials_and_beats_p_type(model, disturbance):
    e_p, _ = _run(_p_law(), model, disturbance, 20)
    e_no, _ = _run(_norm_optimal(model, input_weight=1e-5, q_cutoff_hz=40.0), model,
                   disturbance, 20)
    assert e_no[0] / e_no[20] >= 100
    assert np.all(e_no[1:] < e_p[1:])
    assert np.all(e_no[1:] <= 1.1 * e_no[:-1])


# (law for the loop, least e_max reduction at the floor). The norm-optimal defaults (7 Hz Q,
# tuned for the stiction of the nonlinear plant) stop at the Q floor earlier than the
# settings for a linear loop.
FLOOR_CASES = {
    "p": (lambda m: make_law("p", LINEAR_PI_TUNING, m, DT), 20),
    "norm_optimal": (lambda m: _norm_optimal(m, input_weight=1e-5, q_cutoff_hz=40.0), 100),
    "norm_optimal_defaults": (lambda m: make_law("norm_optimal", {}, m, DT), 5),
}


@pytest.mark.parametrize("case", FLOOR_CASES)
def test_200_trials_stay_at_the_floor(model, disturbance, case):
    make, reduction = FLOOR_CASES[case]
    e_max, _ = _run(make(model), model, disturbance, 200)
    assert e_max[200] <= 1.5 * e_max.min()
    assert e_max[0] / e_max[200] >= reduction


@pytest.mark.parametrize("case", FLOOR_CASES)
def test_with_measurement_noise_the_floor_holds(model, disturbance, case):
    make, reduction = FLOOR_CASES[case]
    noise = 2e-4  # rad, white, on the measured error only
    e_max, u = _run(make(model), model, disturbance, 150, noise=noise)
    early, late = np.median(e_max[30:60]), e_max[100:]
    assert np.max(late) <= 2.0 * early  # no drift of the true error
    assert e_max[0] / np.max(late) >= min(reduction, 10)
    assert np.all(np.isfinite(u)) and np.max(np.abs(u)) < 1.0


def test_convergence_bound_of_the_defaults(model):
    # Under the PI loop (integral action, G(1) = 0) the laws whose L stays finite at ω = 0 have
    # a bound of 1 in the limit ω -> 0: accepted as marginal, with the band named.
    for name in ("p", "pd", "norm_optimal"):
        law = make_law(name, {}, model, DT)
        bound, note = check_convergence(law, model)
        assert abs(bound - 1.0) <= MARGINAL_TOLERANCE
        assert note is not None and "no monotone-convergence guarantee" in note
    bound, note = check_convergence(make_law("feedback", {}, model, DT), model)
    assert bound < 0.9 and note is None


def _old_linear_grid_bound(law, model, n_freq=4096):
    """The bound as the linear grid ω_i = iπ/n, i >= 1, evaluated it."""
    return float(np.max(law.convergence_factor(model, np.pi * np.arange(1, n_freq + 1) / n_freq)))


def test_bound_is_never_taken_back_by_a_finer_grid(model):
    """The P-type under the PI loop: the old linear grid reported a bound below 1 (it starts at
    π/4096); finer grids approach 1; the logarithmic grid with the ω -> 0 limit reports 1."""
    law = make_law("p", {}, model, DT)
    old = _old_linear_grid_bound(law, model)
    assert old < 0.999  # what the old grid printed
    fine = _old_linear_grid_bound(law, model, 2**20)
    assert old < fine
    bound = convergence_bound(law, model)
    assert bound >= fine and bound >= 1.0 - MARGINAL_TOLERANCE
    edge = marginal_frequency(law, model)
    assert edge is not None and edge < 0.01  # Hz: only components slower than 100 s
    # A law with a real margin: the bound is at least every finer grid's value.
    feedback = make_law("feedback", {}, model, DT)
    assert convergence_bound(feedback, model) >= _old_linear_grid_bound(feedback, model, 2**20)
    assert marginal_frequency(feedback, model) is None


def test_too_large_gain_is_refused_with_the_bound_in_the_message(model, disturbance):
    law = _p_law(gain=40.0)
    bound = convergence_bound(law, model)
    assert bound > 1.0
    with pytest.raises(ConvergenceError) as info:
        check_convergence(law, model)
    assert info.value.bound == bound
    assert f"{bound:.6f}" in str(info.value)
    # and the bound is right: this law does diverge on the loop
    e_max, _ = _run(law, model, disturbance, 40)
    assert e_max[-1] > e_max[0]


def test_limit_gives_a_margin(model):
    law = _p_law()
    bound, _ = check_convergence(law, model)
    with pytest.raises(ConvergenceError, match=re.escape(f"{bound:.6f}")):
        check_convergence(law, model, limit=bound)


def test_norm_optimal_bound_follows_its_frequency_law(model):
    lam = 1e-4
    law = NormOptimalLaw(model, 1.0, lam)
    omega = np.linspace(0.001, 0.1, 50)
    g = model.frequency_response(omega)
    predicted = lam / (np.abs(g) ** 2 + lam)
    factor = np.abs(1 - law._learning_response(omega) * g)
    np.testing.assert_allclose(factor, predicted, rtol=1e-9)


def test_spectral_radius_estimate_tells_stable_from_unstable(model):
    n = 2000
    stable = spectral_radius_estimate(_p_law(), model, n, iterations=60)
    unstable = spectral_radius_estimate(PTypeLaw(200.0, 0, IdentityQ()), model, n,
                                        iterations=60)
    assert stable < 1.0
    assert unstable > 1.0


def test_update_shifts_by_the_delay_and_holds_the_last_error():
    law = PTypeLaw(2.0, 3, IdentityQ())
    e = np.zeros(20)
    e[10] = 1.0
    u = law.update(np.zeros(20), e)
    assert np.flatnonzero(u).tolist() == [7] and u[7] == 2.0
    e = np.zeros(20)
    e[-1] = 1.0
    u = law.update(np.ones(20), e)
    # e[k + v] for k + v >= N is e[N-1]: the last v + 1 entries learn from it
    assert u.tolist() == [1.0] * 16 + [3.0] * 4


def test_pd_law_adds_the_central_difference_of_the_error():
    law = PDTypeLaw(1.0, 0.5, 0, IdentityQ(), dt=0.1)
    e = np.arange(10.0) ** 2
    u = law.update(np.zeros(10), e)
    np.testing.assert_allclose(u[1:-1], e[1:-1] + 0.5 * (e[2:] - e[:-2]) / 0.2)


def test_pd_law_converges_on_the_loop(model, disturbance):
    law = make_law("pd", LINEAR_PI_TUNING, model, DT)
    assert check_convergence(law, model)[0] < 1.0 + MARGINAL_TOLERANCE
    e_max, _ = _run(law, model, disturbance, 20)
    assert e_max[0] / e_max[20] >= 10


def test_table_is_clipped_to_the_torque_limit():
    law = PTypeLaw(100.0, 0, IdentityQ(), torque_limit=0.5)
    u = law.update(np.zeros(5), np.array([1.0, -1.0, 0.001, 0.0, 0.1]))
    assert u.tolist() == [0.5, -0.5, 0.1, 0.0, 0.5]


def test_update_validates_its_inputs():
    law = PTypeLaw(1.0, 0)
    with pytest.raises(ValueError, match="equal length"):
        law.update(np.zeros(5), np.zeros(6))
    with pytest.raises(ValueError, match="NaN"):
        law.update(np.zeros(2), np.array([0.0, math.nan]))


def test_laws_scale_to_100000_samples(model):
    n = 100_000
    rng = np.random.default_rng(4)
    u, e = 0.1 * rng.standard_normal(n), 1e-3 * rng.standard_normal(n)
    tracemalloc.start()
    for law in (_p_law(), make_law("pd", {}, model, DT),
                _norm_optimal(model, iterations=10)):
        out = law.update(u, e)
        assert out.shape == (n,) and np.all(np.isfinite(out))
        convergence_bound(law, model, n_freq=n // 2)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 100 * u.nbytes  # O(N) memory: a dense lifted matrix would need 80 GB


def test_make_law_defaults_and_unset_values(model):
    law = make_law("p", {"gain": 0.0, "delay": -1, "q_cutoff_hz": 0.0,
                         "derivative_gain": 0.3, "error_weight": 0.0}, model, DT)
    assert isinstance(law, PTypeLaw)
    assert law.gain == LAW_DEFAULTS["p"]["gain"]
    assert law.delay == LAW_DEFAULTS["p"]["delay"]
    assert law.q.cutoff_hz == pytest.approx(LAW_DEFAULTS["p"]["q_cutoff_hz"])
    assert law.torque_limit == math.inf
    law = make_law("pd", {"gain": 5.0, "derivative_gain": 0.01, "delay": 7,
                          "q_filter": "butterworth", "q_cutoff_hz": 12.0, "q_order": 3},
                   model, DT, torque_limit=6.0)
    assert (law.kp, law.kd, law.delay, law.q.order, law.torque_limit) == (5.0, 0.01, 7, 3, 6.0)
    law = make_law("norm_optimal", {"q_filter": "none", "input_weight": 1e-3}, model, DT)
    assert isinstance(law, NormOptimalLaw) and isinstance(law.q, IdentityQ)
    assert law.delay == 0 and law.regularisation == pytest.approx(1e-3)


@pytest.mark.parametrize(("name", "params", "model_given", "message"), [
    ("q", {}, True, "unknown learning law 'q'"),
    ("p", {"gian": 3.0}, True, "unknown ILC parameter"),
    ("p", {"gain": -2.0}, True, "gain"),
    ("p", {"delay": 2.5}, True, "delay"),
    ("p", {"q_filter": "median"}, True, "q_filter"),
    ("p", {"q_cutoff_hz": 900.0}, True, "cutoff_hz"),
    ("pd", {"q_filter": "butterworth", "q_order": -1}, True, "q_order"),
    ("p", {"torque_limit": 0.0}, True, "torque_limit"),
    ("norm_optimal", {}, False, "needs a closed-loop model"),
    ("norm_optimal", {"input_weight": -1.0}, True, "input_weight"),
])
def test_make_law_refuses_bad_names_and_values(model, name, params, model_given, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        make_law(name, params, model if model_given else None, DT)


def test_make_law_refuses_a_torque_limit_given_twice(model):
    with pytest.raises(ValueError, match="both"):
        make_law("p", {"torque_limit": 3.0}, model, DT, torque_limit=3.0)


def test_norm_optimal_needs_a_model_of_the_same_sample_period(model):
    with pytest.raises(ValueError, match="sample period"):
        make_law("norm_optimal", {}, model, 2e-3)


def _pi_law(model, **kw):
    return make_law("pi", {**LINEAR_PI_TUNING, **kw}, model, DT)


def test_pi_type_adds_the_torque_the_loops_integrator_held():
    model = ClosedLoopModel.from_gains(PROFILE, dt=DT, integral_deadband=0.01, **GAINS)
    law = _pi_law(model, q_filter="none", delay=0)
    e = np.array([0.02, 0.005, -0.03, 0.0, 0.04])
    integrated = np.array([0.02, 0.0, -0.03, 0.0, 0.04])  # |e| < 0.01 rad is not integrated
    expected = law.gain * e + GAINS["ki"] * DT * np.cumsum(integrated)
    assert np.allclose(law.update(np.zeros(5), e), expected)
    assert law.integral_gain == GAINS["ki"] and law.integral_deadband == 0.01


def test_pi_type_is_not_marginal_where_the_p_type_is(model):
    """Under integral action G(1) = 0: the P-type's factor tends to 1 as ω -> 0, the PI-type's
    to 0 (its integral of the error cancels the loop's zero)."""
    p, pi = _p_law(), _pi_law(model)
    assert marginal_frequency(p, model) is not None
    bound, warning = check_convergence(pi, model)
    assert bound < 1.0 and warning is None
    assert pi.convergence_factor(model, np.array([1e-6]))[0] < 1e-3
    assert p.convergence_factor(model, np.array([1e-6]))[0] == pytest.approx(1.0, abs=1e-6)


def test_pi_type_moves_the_integrators_steady_torque_into_the_table(model):
    """A constant friction torque (the Coulomb torque of the default joint) is rejected by the
    loop's integrator in every trial, so its error is a transient at the trial start only. The
    PI-type's table takes the torque over within a few trials, so the integrator has nothing
    left to supply; the P-type's learns it only through that transient and leaves it to the
    integrator meanwhile (what a trial's history decides on a plateau static friction holds)."""
    n, coulomb = 3000, PROFILE.friction.coulomb
    d = np.full(n, coulomb)
    inner = slice(n // 10, -n // 10)  # away from the filtered ends
    e_pi, u_pi = _run(_pi_law(model), model, d, 5)
    _, u_p = _run(_p_law(), model, d, 5)
    assert np.max(np.abs(u_pi[inner] - coulomb)) < 0.1 * coulomb
    assert np.max(np.abs(u_p[inner] - coulomb)) > 0.5 * coulomb
    assert np.all(e_pi[1:] <= e_pi[:-1])


def test_fast_start_takes_the_first_updates_then_the_steady_law(model):
    fast = make_law("feedback_fast", {}, model, DT)
    steady = make_law("feedback", {}, model, DT)
    rng = np.random.default_rng(1)
    u, e, fb = (rng.standard_normal(500) for _ in range(3))
    for learned in range(fast.start_trials):
        assert np.array_equal(fast.update(u, e, fb, trials_learned=learned),
                              fast.start.update(u, e, fb))
    assert np.array_equal(fast.update(u, e, fb, trials_learned=fast.start_trials),
                          steady.update(u, e, fb))
    omega = np.logspace(-4, math.log10(math.pi), 200)
    assert np.array_equal(fast.convergence_factor(model, omega), np.maximum(
        fast.start.convergence_factor(model, omega), steady.convergence_factor(model, omega)))
    assert check_convergence(fast, model)[0] < 1.0


def test_fast_start_takes_most_of_the_error_out_in_two_updates():
    """Under a loop without integrator (the shipped PD loop) the feedback law at γ = 1 has the
    factor |Q S|, S the loop's sensitivity, which is ~0 in the band of the friction torque
    along a slow trajectory: two updates remove ~95 % of its error, where the steady law's γ
    of 0.5 leaves about (1 - γ)² = 25 %."""
    kp, kd = 9.375, 3.0
    pd = ClosedLoopModel.from_gains(PROFILE, kp, 0.0, kd, 500.0, DT)
    d = _friction(np.gradient(_reference(), DT))

    def feedback_torque(e):  # C e of the loop's PD terms, as the law's model of it
        return kp * e + kd * np.diff(e, prepend=0.0) / DT

    rms = {}
    for name in ("feedback", "feedback_fast"):
        law = make_law(name, {}, pd, DT)
        u = np.zeros(d.size)
        errors = []
        for learned in range(3):
            e = pd.apply(d - u)
            errors.append(np.sqrt(np.mean(e ** 2)))
            u = law.update(u, e, feedback_torque(e), trials_learned=learned)
        rms[name] = errors[2] / errors[0]
    assert rms["feedback_fast"] <= 0.05
    assert rms["feedback"] >= 0.2


def test_relaxed_step_counts_the_repeated_rises_of_e_max():
    law = RelaxedLaw(PTypeLaw(gain=1.0, delay=0), relaxation=0.5)
    assert law.step_fraction([]) == law.step_fraction([1.0]) == 1.0
    assert law.step_fraction([1.0, 1.2]) == 1.0  # the first rise is not counted
    assert law.step_fraction([1.0, 1.2, 1.0, 1.3]) == 0.5
    assert law.step_fraction([1.0, 1.05, 1.1, 1.15, 1.2]) == 1.0  # within 1.1 x: no rise
    assert law.step_fraction([1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0, 2.0]) == MIN_STEP
    rng = np.random.default_rng(3)
    u, e = rng.standard_normal(200), rng.standard_normal(200)
    full = law.inner.update(u, e)
    np.testing.assert_allclose(law.update(u, e, e_max_history=[1.0, 2.0, 1.0, 2.0]),
                               u + 0.5 * (full - u))
    np.testing.assert_array_equal(law.update(u, e, e_max_history=[1.0, 0.5]), full)


def test_relaxed_step_stops_the_hunting_of_an_overestimated_gain():
    """A plant whose gain is 2.6 x what the law is tuned for: every full step multiplies the
    error by 1 - 2.6 = -1.6, so e_max rises every trial. Relaxed, the first rise is taken at the
    full step, from the second on at s = 0.5: 1 - 0.5 x 2.6 = -0.3, and the error falls with no
    rise after it."""
    n, plant_gain = 400, 2.6
    d = np.sin(np.linspace(0.0, 3.0 * np.pi, n))

    def run(law):
        u, e_max = np.zeros(n), []
        for learned in range(20):
            e = d - plant_gain * u
            e_max.append(float(np.max(np.abs(e))))
            u = law.update(u, e, trials_learned=learned, e_max_history=e_max)
        return np.array(e_max)

    plain = run(PTypeLaw(gain=1.0, delay=0))
    relaxed = run(RelaxedLaw(PTypeLaw(gain=1.0, delay=0), relaxation=0.5))
    np.testing.assert_allclose(plain[1:] / plain[:-1], 1.6)
    np.testing.assert_allclose(relaxed[1:3] / relaxed[:2], 1.6)
    np.testing.assert_allclose(relaxed[3:] / relaxed[2:-1], 0.3)


def test_relaxed_bound_is_below_one_where_the_laws_is(model):
    omega = np.logspace(-4, math.log10(math.pi), 300)
    for name, params in (("feedback", {}), ("feedback_fast", {})):
        law = make_law(name, params, model, DT)
        relaxed = make_law(name, {**params, "step_relaxation": 0.5}, model, DT)
        assert isinstance(relaxed, RelaxedLaw) and relaxed.name == law.name
        factor = law.convergence_factor(model, omega)
        np.testing.assert_allclose(relaxed.convergence_factor(model, omega),
                                   1.0 - MIN_STEP * (1.0 - factor))
        assert check_convergence(law, model)[0] <= check_convergence(relaxed, model)[0] < 1.0
    assert not isinstance(make_law("p", {"step_relaxation": 0.0}, model, DT), RelaxedLaw)
    assert not isinstance(make_law("p", {"step_relaxation": 1.0}, model, DT), RelaxedLaw)
    with pytest.raises(ValueError, match="step_relaxation"):
        make_law("p", {"step_relaxation": 1.5}, model, DT)
