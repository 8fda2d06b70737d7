"""ILC learning laws u_{j+1} = Q(u_j + L e_j) (paper eq. 18-19) and their convergence check.

Conventions (see ``models``): u is the feedforward torque table τ_ILC (N m), e = φ_d - φ the
tracking error (rad), and the model G maps u to the angle, so Δe = -G Δu. With it the law with
positive L converges when (eq. 20a in the frequency domain)

    sup_ω |Q(e^{jω}) (1 - L(e^{jω}) G(e^{jω}) e^{jωv})| < 1.

Delay v (eq. 13): ``update`` receives e_j[k] for k = 0..N-1 as recorded, *not* shifted; the
law uses e_j[k + v] for table entry k (eq. 19a). For k + v >= N the error is held at its last
value e_j[N-1]: trials end at rest, so the final error is the best guess of what follows, and a
hold (unlike zeros) puts no artificial step into the error, which a PD law would differentiate
into a spike.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping

import numpy as np
from scipy import fft, optimize

from .models import ClosedLoopModel
from .q_filters import ButterworthQ, GaussianQ, IdentityQ, QFilter


class ConvergenceError(ValueError):
    """A law fails the convergence check; ``bound`` holds the offending bound value."""

    def __init__(self, message: str, bound: float) -> None:
        super().__init__(message)
        self.bound = bound


def _check_number(name: str, value, minimum: float = -math.inf, strict: bool = False,
                  allow_inf: bool = False) -> float:
    """A real number >= ``minimum`` (> with ``strict``), finite unless ``allow_inf``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf) or value < minimum \
            or (strict and value <= minimum):
        relation = ">" if strict else ">="
        raise ValueError(f"{name} must be a finite number {relation} {minimum:g}, "
                         f"got {value!r}")
    return value


def _check_int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


#: Lowest grid frequency, rad/sample: it stands for the limit ω -> 0. Every response here is
#: a rational function of e^{jω}, smooth at ω = 0 once the integrator pole of a controller
#: and the zero of G at z = 1 have cancelled, so at 1e-9 it equals its limit to ~1e-9.
OMEGA_LIMIT_ZERO = 1e-9
#: A bound within this of 1, reached only as ω -> 0, is "marginal" (see ``check_convergence``).
MARGINAL_TOLERANCE = 1e-6


def _frequency_grid(n_freq: int) -> np.ndarray:
    """``OMEGA_LIMIT_ZERO`` and n_freq frequencies spaced logarithmically from 1e-6 to π.

    A logarithmic grid resolves both ends: with integral action in the loop G(1) = 0, and
    |Q (1 - L G e^{jωv})| -> |Q(1)| = 1 as ω -> 0 for a law whose L stays finite there; a
    linear grid ω_i = iπ/n (the first point π/n) misses that approach and reports a supremum
    below 1 that a finer grid takes back.
    """
    n_freq = _check_int("n_freq", n_freq, 2)
    return np.concatenate([[OMEGA_LIMIT_ZERO], np.logspace(-6.0, math.log10(math.pi), n_freq)])


class LearningLaw(ABC):
    """One learning law: the update between trials and its convergence bound.

    Attributes:
        name: Law name as used by ``make_law`` and stored with a table.
        delay: v of eq. 13, samples.
        q: Zero-phase Q filter.
        torque_limit: Saturation of the table, N m (``update`` clips to ±torque_limit).
        forgetting: α of the update Q((1 - α) u_j + L e_j), 0 <= α < 1: the robust ILC's
            forgetting factor. A table entry that no error asks for decays towards zero.
    """

    name: str

    def __init__(self, delay: int, q: QFilter, torque_limit: float,
                 forgetting: float = 0.0) -> None:
        self.delay = _check_int("delay", delay, 0)
        self.forgetting = _check_number("forgetting", forgetting, 0.0)
        if not self.forgetting < 1.0:
            raise ValueError(f"forgetting must be in [0, 1), got {forgetting!r}")
        if not isinstance(q, QFilter):
            raise ValueError(f"q must be a QFilter, got {q!r}")
        self.q = q
        self.torque_limit = _check_number("torque_limit", torque_limit, 0.0, strict=True,
                                          allow_inf=True)

    def update(self, u: np.ndarray, e: np.ndarray,
               feedback: np.ndarray | None = None) -> np.ndarray:
        """Next table u_{j+1} from the applied table and the error of trial j.

        Args:
            u: Table u_j applied in trial j, shape (N,), N m.
            e: Error e_j[k] = φ_d[k] - φ[k] of trial j, k = 0..N-1 (not shifted), shape (N,),
                rad.
            feedback: Feedback torque of trial j (PI and velocity terms), shape (N,), N m;
                only the feedback-error law uses it (and requires it).

        Returns:
            u_{j+1}, shape (N,), N m, clipped to ±torque_limit.
        """
        u = np.asarray(u, dtype=float)
        e = np.asarray(e, dtype=float)
        if u.ndim != 1 or u.shape != e.shape or u.size == 0:
            raise ValueError(f"u and e must be 1-D of equal length, got {u.shape} and {e.shape}")
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(e))):
            raise ValueError("u or e holds NaN or inf")
        if feedback is not None:
            feedback = np.asarray(feedback, dtype=float)
            if feedback.shape != u.shape or not np.all(np.isfinite(feedback)):
                raise ValueError(f"feedback must be finite, of shape {u.shape}")
        return np.clip(self._learn(u, e, feedback), -self.torque_limit, self.torque_limit)

    def _kept(self, u: np.ndarray) -> np.ndarray:
        """(1 - α) u: what the update keeps of the applied table."""
        return u if self.forgetting == 0.0 else (1.0 - self.forgetting) * u

    @abstractmethod
    def _learn(self, u: np.ndarray, e: np.ndarray, feedback: np.ndarray | None) -> np.ndarray:
        """The linear step Q(u + L e) without saturation (validated inputs)."""

    @abstractmethod
    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        """L(e^{jω}) e^{jωv}: the learning operator from e_j to Δu, delay included."""

    def convergence_factor(self, model: ClosedLoopModel, omega: np.ndarray) -> np.ndarray:
        """|Q(e^{jω}) (1 - α - L(e^{jω}) G(e^{jω}) e^{jωv})| at ``omega`` (rad/sample)."""
        g = model.frequency_response(omega)
        return np.abs(self.q.frequency_response(omega)
                      * (1.0 - self.forgetting - self._learning_response(omega) * g))

    def convergence_bound(self, model: ClosedLoopModel, n_freq: int = 4096) -> float:
        """Frequency-domain form of eq. 20a, sup_ω |Q (1 - L G e^{jωv})|, 0 < ω <= π.

        The supremum is taken over a logarithmic grid that includes ω = π and the limit
        ω -> 0 (``_frequency_grid``). A value < 1 means the table converges monotonically,
        away from the trial ends, on the given model; a value of 1 reached only as ω -> 0
        (``is_marginal``) guarantees nothing for the slowest components of the table. Run it
        with a model other than the one a law was designed on to check robustness.

        Args:
            model: Closed-loop model G (τ_ILC -> φ).
            n_freq: Number of grid frequencies.

        Returns:
            The bound, dimensionless.
        """
        omega = _frequency_grid(n_freq)
        with np.errstate(divide="ignore", invalid="ignore"):
            factor = self.convergence_factor(model, omega)
        i = int(np.argmax(factor))
        if 0 < i < omega.size - 1:  # an interior peak: refine it between its neighbours
            peak = optimize.minimize_scalar(
                lambda w: -float(self.convergence_factor(model, np.array([w]))[0]),
                bounds=(omega[i - 1], omega[i + 1]), method="bounded",
                options={"xatol": 1e-12 * omega[i + 1]})
            return max(float(factor[i]), -float(peak.fun))
        return float(factor[i])

    def marginal_frequency(self, model: ClosedLoopModel, n_freq: int = 4096) -> float | None:
        """The band edge (Hz) below which the bound is reached, when the bound is "marginal";
        else None.

        Marginal: the factor tends to 1 as ω -> 0 and exceeds 1 by at most
        ``MARGINAL_TOLERANCE`` anywhere. That is integral action in the loop (G(1) = 0) with
        a learning operator that stays finite at ω = 0 (P-, PD-type, norm-optimal): the
        slowest components of the table are hardly changed by the update, so the error they
        cause (which the loop's integrator rejects) converges, if at all, arbitrarily slowly,
        and may even grow by up to the tolerance per trial. Components above the edge
        converge monotonically.
        """
        omega = _frequency_grid(n_freq)
        with np.errstate(divide="ignore", invalid="ignore"):
            factor = self.convergence_factor(model, omega)
        if abs(factor[0] - 1.0) > MARGINAL_TOLERANCE or factor.max() > 1.0 + MARGINAL_TOLERANCE:
            return None
        reached = np.flatnonzero(factor >= 1.0 - MARGINAL_TOLERANCE)
        return float(omega[reached[-1]] / (2.0 * math.pi * model.dt))


def _shifted(e: np.ndarray, delay: int) -> np.ndarray:
    """e[k + delay] for k = 0..N-1, held at e[N-1] beyond the trial end."""
    if delay == 0:
        return e
    index = np.minimum(np.arange(e.size) + delay, e.size - 1)
    return e[index]


class PTypeLaw(LearningLaw):
    """P-type law of the paper, l[k] = k_p,ILC: u_{j+1}[k] = Q(u_j[k] + gain e_j[k + v]).

    Args:
        gain: k_p,ILC, N m/rad (> 0).
        delay: v, samples.
        q: Q filter.
        torque_limit: Table saturation, N m.
    """

    name = "p"

    def __init__(self, gain: float, delay: int, q: QFilter | None = None,
                 torque_limit: float = math.inf, forgetting: float = 0.0) -> None:
        super().__init__(delay, IdentityQ() if q is None else q, torque_limit, forgetting)
        self.gain = _check_number("gain", gain, 0.0, strict=True)

    def __repr__(self) -> str:
        return f"PTypeLaw(gain={self.gain:g}, delay={self.delay}, q={self.q!r})"

    def _learn(self, u: np.ndarray, e: np.ndarray, _feedback=None) -> np.ndarray:
        return self.q.apply(self._kept(u) + self.gain * _shifted(e, self.delay))

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        return self.gain * np.exp(1j * omega * self.delay)


class PDTypeLaw(LearningLaw):
    """PD-type law: u_{j+1}[k] = Q(u_j[k] + kp e_j[k + v] + kd ė_j[k + v]).

    ė is the central difference (e[k+1] - e[k-1]) / (2 dt) of the shifted error (one-sided at
    the table ends); in the frequency domain L = kp + kd j sin(ω)/dt.

    Args:
        kp: Proportional learning gain, N m/rad (>= 0).
        kd: Derivative learning gain, N m s/rad (>= 0); kp + kd > 0.
        delay: v, samples.
        q: Q filter.
        dt: Sample period, s.
        torque_limit: Table saturation, N m.
    """

    name = "pd"

    def __init__(self, kp: float, kd: float, delay: int, q: QFilter | None = None,
                 dt: float = 1e-3, torque_limit: float = math.inf,
                 forgetting: float = 0.0) -> None:
        super().__init__(delay, IdentityQ() if q is None else q, torque_limit, forgetting)
        self.kp = _check_number("kp", kp, 0.0)
        self.kd = _check_number("kd", kd, 0.0)
        if self.kp == 0 and self.kd == 0:
            raise ValueError("a PD law needs kp > 0 or kd > 0")
        self.dt = _check_number("dt", dt, 0.0, strict=True)

    def __repr__(self) -> str:
        return (f"PDTypeLaw(kp={self.kp:g}, kd={self.kd:g}, delay={self.delay}, "
                f"q={self.q!r}, dt={self.dt:g})")

    def _learn(self, u: np.ndarray, e: np.ndarray, _feedback=None) -> np.ndarray:
        shifted = _shifted(e, self.delay)
        rate = np.gradient(shifted, self.dt) if shifted.size > 1 else np.zeros_like(shifted)
        return self.q.apply(self._kept(u) + self.kp * shifted + self.kd * rate)

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        return (self.kp + 1j * self.kd * np.sin(omega) / self.dt) * np.exp(1j * omega * self.delay)


class FeedbackErrorLaw(LearningLaw):
    """Feedback-error law: u_{j+1}[k] = Q(u_j[k] + γ τ_fb,j[k + v]).

    τ_fb,j is the torque the feedback controller (PI and velocity terms) had to add in trial
    j. If the trial repeats, u_j + τ_fb,j is the whole torque the joint needed, friction
    included, so the table learns it directly. In the lifted form this is eq. 18 with the
    learning operator L = γ C, C the discrete feedback controller (kp + ki dt/(1 - z⁻¹) +
    kd (1 - z⁻¹)/dt): then 1 - L G = 1 - γ C G, which is the closed loop's sensitivity for
    γ = 1. For the project's triple-pole design |S| < 1 at every frequency, and it is ~0 at
    low frequencies, exactly where the P-type law is slowest (the feedback's integrator makes
    G(0) = 0 and arg G -> +90°). The measured τ_fb also carries the integrator state over
    from before the trial, which C e cannot.

    Why it beats the P-type on this plant: stiction. On a plateau the P-type keeps adding
    gain·e to a table that has no effect until the torque breaks the joint loose, and the
    table winds up and hunts; the feedback torque there is the torque the integrator found,
    which is what the next trial needs from the start of the plateau.

    Args:
        gain: γ, dimensionless (0 < γ <= 1 in practice).
        kp, ki, kd: The feedback controller's gains (N m/rad, N m/(rad s), N m s/rad).
        delay: v, samples: the lag of the torque path (pressure loop and valve).
        q: Q filter.
        dt: Sample period, s.
        torque_limit: Table saturation, N m.
    """

    name = "feedback"

    def __init__(self, gain: float, kp: float, ki: float, kd: float, delay: int,
                 q: QFilter | None = None, dt: float = 1e-3,
                 torque_limit: float = math.inf, forgetting: float = 0.0) -> None:
        super().__init__(delay, IdentityQ() if q is None else q, torque_limit, forgetting)
        self.gain = _check_number("gain", gain, 0.0, strict=True)
        self.kp = _check_number("kp", kp, 0.0)
        self.ki = _check_number("ki", ki, 0.0)
        self.kd = _check_number("kd", kd, 0.0)
        self.dt = _check_number("dt", dt, 0.0, strict=True)

    def __repr__(self) -> str:
        return (f"FeedbackErrorLaw(gain={self.gain:g}, kp={self.kp:g}, ki={self.ki:g}, "
                f"kd={self.kd:g}, delay={self.delay}, q={self.q!r})")

    def _learn(self, u: np.ndarray, e: np.ndarray, feedback: np.ndarray | None) -> np.ndarray:
        if feedback is None:
            raise ValueError("the feedback-error law needs the trial's feedback torque")
        return self.q.apply(self._kept(u) + self.gain * _shifted(feedback, self.delay))

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        z_inv = np.exp(-1j * omega)
        with np.errstate(divide="ignore", invalid="ignore"):
            c = self.kp + self.ki * self.dt / (1.0 - z_inv) + self.kd * (1.0 - z_inv) / self.dt
        return self.gain * c * np.exp(1j * omega * self.delay)


class NormOptimalLaw(LearningLaw):
    """Model-based norm-optimal law (Amann et al.): the step minimises the predicted error.

    Δu_j = argmin  weight_e ||e_j - Ĝ Δu||² + weight_du ||Δu||²,
         = (ĜᵀĜ + λ I)⁻¹ Ĝᵀ e_j,   λ = weight_du / weight_e,
    u_{j+1} = Q(u_j + Δu_j).

    The lifted system is solved by preconditioned conjugate gradients with the matrix-free
    ``apply`` and ``apply_transpose`` of the model: O(N log N) per iteration, no N x N
    matrix. The model carries the loop's delays, so the law needs no extra shift (delay = 0).
    Per frequency the error shrinks by λ / (|G|² + λ) on an exact model: λ trades speed
    against robustness to model error and against noise (the step amplifies noise by up to
    1 / (2 sqrt λ)).

    Args:
        model: Model Ĝ the law is designed on.
        weight_e: Weight on the predicted error, 1/rad² (> 0).
        weight_du: Weight on the table change, 1/(N m)² (> 0).
        q: Q filter.
        iterations: Maximum CG iterations per update (stops earlier at a relative residual
            of 1e-6, typically after 5-20; a capped solve is a more strongly regularised
            step, still a descent).
        torque_limit: Table saturation, N m.
    """

    name = "norm_optimal"

    def __init__(self, model: ClosedLoopModel, weight_e: float, weight_du: float,
                 q: QFilter | None = None, iterations: int = 50,
                 torque_limit: float = math.inf, forgetting: float = 0.0) -> None:
        super().__init__(0, IdentityQ() if q is None else q, torque_limit, forgetting)
        if not isinstance(model, ClosedLoopModel):
            raise ValueError(f"model must be a ClosedLoopModel, got {model!r}")
        self.model = model
        self.weight_e = _check_number("weight_e", weight_e, 0.0, strict=True)
        self.weight_du = _check_number("weight_du", weight_du, 0.0, strict=True)
        self.iterations = _check_int("iterations", iterations, 1)
        self.regularisation = self.weight_du / self.weight_e
        self._cached_preconditioner: tuple[int, int, np.ndarray] | None = None

    def __repr__(self) -> str:
        return (f"NormOptimalLaw(weight_e={self.weight_e:g}, weight_du={self.weight_du:g}, "
                f"iterations={self.iterations}, q={self.q!r}, model={self.model!r})")

    def _learn(self, u: np.ndarray, e: np.ndarray, _feedback=None) -> np.ndarray:
        return self.q.apply(self._kept(u) + self._step(e))

    def _step(self, e: np.ndarray) -> np.ndarray:
        """Preconditioned CG solution of (ĜᵀĜ + λ I) Δu = Ĝᵀ e, started from Δu = 0.

        Preconditioner: the inverse of the circulant approximation, 1 / (|Ĝ(e^{jω})|² + λ)
        applied by FFT on a zero-padded grid (restricted to the trial it is symmetric positive
        definite). It captures the loop's spectrum, so CG needs a few iterations instead of
        the ~sqrt(|Ĝ|²_max / λ) of plain CG; what is left are the trial ends.
        """
        model, lam = self.model, self.regularisation
        n = e.size
        nfft, weights = self._preconditioner(n)

        def precondition(r: np.ndarray) -> np.ndarray:
            return fft.irfft(fft.rfft(r, nfft) * weights, nfft)[:n]

        rhs = model.apply_transpose(e)
        x = np.zeros_like(rhs)
        r = rhs.copy()
        z = precondition(r)
        p = z.copy()
        rz = float(r @ z)
        stop = 1e-12 * float(rhs @ rhs)  # relative residual 1e-6
        for _ in range(self.iterations):
            if float(r @ r) <= stop:
                break
            ap = model.apply_transpose(model.apply(p)) + lam * p
            alpha = rz / float(p @ ap)
            x += alpha * p
            r -= alpha * ap
            z = precondition(r)
            rz_next = float(r @ z)
            p = z + (rz_next / rz) * p
            rz = rz_next
        return x

    def _preconditioner(self, n: int) -> tuple[int, np.ndarray]:
        """FFT length and weights 1 / (|Ĝ|² + λ) for trials of n samples (cached)."""
        if self._cached_preconditioner is None or self._cached_preconditioner[0] != n:
            nfft = fft.next_fast_len(2 * n, real=True)
            omega = 2.0 * np.pi * np.arange(nfft // 2 + 1) / nfft
            g = self.model.frequency_response(omega)
            self._cached_preconditioner = (n, nfft, 1.0 / (np.abs(g) ** 2 + self.regularisation))
        return self._cached_preconditioner[1], self._cached_preconditioner[2]

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        g = self.model.frequency_response(omega)
        return np.conj(g) / (np.abs(g) ** 2 + self.regularisation)


def spectral_radius_estimate(law: LearningLaw, model: ClosedLoopModel, n: int,
                             iterations: int = 50) -> float:
    """Power-iteration estimate of ρ(Q(I - L G)) of eq. 20a for trials of n samples.

    Iterates the lifted homogeneous map u -> Q(u + L e) with e = -G u, matrix-free and with
    the law's own shift, end handling and Q (saturation left out: the map must be linear).
    The estimate is the mean growth per iteration over the second half of the iterations,
    which washes out the start vector; for a non-normal map it converges slowly, and values
    near 1 are expected for loops with integral action (their slowest modes learn slowly).

    Args:
        law: The learning law.
        model: Closed-loop model G.
        n: Trial length, samples.
        iterations: Power iterations (>= 2).

    Returns:
        Estimated spectral radius, dimensionless.
    """
    n = _check_int("n", n, 1)
    iterations = _check_int("iterations", iterations, 2)
    x = np.random.default_rng(0).standard_normal(n)
    x /= np.linalg.norm(x)
    log_growth = 0.0
    for i in range(iterations):
        x = law._learn(x, -model.apply(x))
        norm = float(np.linalg.norm(x))
        if norm == 0.0:
            return 0.0
        x /= norm
        if i >= iterations // 2:
            log_growth += math.log(norm)
    return math.exp(log_growth / (iterations - iterations // 2))


def check_convergence(law: LearningLaw, model: ClosedLoopModel,
                      limit: float = 1.0) -> tuple[float, str | None]:
    """Refuse a law whose convergence bound on ``model`` is not below ``limit``.

    A marginal bound (``LearningLaw.marginal_frequency``: 1 within ``MARGINAL_TOLERANCE``,
    reached as ω -> 0; a P-, PD-type or norm-optimal law under a loop with integral action) is
    accepted with a warning that names the band below which nothing is guaranteed: the
    components above it converge monotonically, those below it arbitrarily slowly or not at
    all. Whether such a law learns in a given number of trials is a measured figure, not a
    guarantee.

    Args:
        law: The learning law.
        model: Closed-loop model G (τ_ILC -> φ).
        limit: Largest acceptable bound (1 = monotonic convergence; lower for a margin).

    Returns:
        The bound, and None or the warning for a marginal bound.

    Raises:
        ConvergenceError: bound >= limit (and not marginal); the message names the bound.
    """
    bound = law.convergence_bound(model)
    edge = (law.marginal_frequency(model)
            if limit == 1.0 and bound >= 1.0 - MARGINAL_TOLERANCE else None)
    if edge is not None:
        return bound, (f"learning law {law!r}: sup_ω |Q (1 - L G e^(jωv))| = {bound:.9f}, "
                       f"reached below {edge:.3g} Hz as ω -> 0 (integral action in the loop, "
                       "G(1) = 0): no monotone-convergence guarantee for components of the "
                       f"table slower than {1.0 / edge:.3g} s")
    if not bound < limit:
        raise ConvergenceError(
            f"learning law {law!r} fails the convergence check (eq. 20a): "
            f"sup_ω |Q (1 - L G e^(jωv))| = {bound:.6f} >= {limit:g}. Lower the gain, "
            "change the delay v or lower the Q cutoff.", bound)
    return bound, None


# Defaults of ``make_law``: chosen on the trajectory suite (pneumatic_joint_bringup's
# config/suite.yaml) for the default joint under its shipped loop (controller.yaml); the P- and
# PD-type for the paper-like loop (controller_paper.yaml). Other joints take their own values
# from config/learning.yaml; ``check_convergence`` refuses those that violate the bound.
LAW_DEFAULTS: dict[str, dict[str, object]] = {
    "p": {"gain": 10.0, "delay": 35, "q_cutoff_hz": 20.0},
    "pd": {"gain": 10.0, "derivative_gain": 0.02, "delay": 35, "q_cutoff_hz": 20.0},
    # γ = 0.5, v = 10 (pressure loop + valve lag), Butterworth Q (order 4, forward-backward)
    # at 30 Hz.
    "feedback": {"gain": 0.5, "delay": 10, "q_filter": "butterworth", "q_order": 4,
                 "q_cutoff_hz": 30.0},
    # λ = 3e-4 and a 7 Hz Q: stiction makes the response to table changes above ~10 Hz
    # erratic; on a linear loop λ = 1e-5 and a 40 Hz Q learn far faster.
    "norm_optimal": {"error_weight": 1.0, "input_weight": 3e-4, "iterations": 50,
                     "q_cutoff_hz": 7.0},
}
#: The default law of the ILC node, the experiment command and the demo.
DEFAULT_LAW = "feedback"
# Parameters every law takes, with their defaults.
COMMON_DEFAULTS: dict[str, object] = {"q_filter": "gaussian", "q_order": 2,
                                      "torque_limit": math.inf, "forgetting": 0.0}
# The value of a law parameter that means "not set: use the law's default" (the node's
# parameters cannot be absent, so they use these).
UNSET: dict[str, object] = {"gain": 0.0, "derivative_gain": 0.0, "delay": -1, "forgetting": -1.0,
                            "q_cutoff_hz": 0.0, "error_weight": 0.0, "input_weight": 0.0,
                            "iterations": 0, "q_filter": "", "q_order": 0}
PARAMETER_NAMES = frozenset(UNSET) | frozenset(COMMON_DEFAULTS)


def _make_q(kind: object, cutoff: float, order: object, dt: float) -> QFilter:
    if kind == "none":
        return IdentityQ()
    if kind == "gaussian":
        return GaussianQ(cutoff_hz=cutoff, dt=dt)
    if kind == "butterworth":
        return ButterworthQ(_check_int("q_order", order, 1), cutoff, dt)
    raise ValueError(f"unknown q_filter {kind!r}; known: 'gaussian', 'butterworth', 'none'")


def make_law(name: str, params: Mapping[str, object], model: ClosedLoopModel | None,
             dt: float, torque_limit: float | None = None,
             tuning: Mapping[str, object] | None = None) -> LearningLaw:
    """Build a law from node parameters.

    Parameter names (all optional; ``PARAMETER_NAMES``):

    - ``gain``: P-type k_p,ILC, or the PD's proportional gain, N m/rad; the feedback-error
      law's γ (dimensionless);
    - ``derivative_gain``: the PD's gain on de/dt, N m s/rad;
    - ``delay``: v, samples (P and PD; the norm-optimal law takes its delays from the model);
    - ``q_filter``: "gaussian", "butterworth" or "none"; ``q_cutoff_hz``: its -3 dB
      frequency, Hz; ``q_order``: the Butterworth order of one pass;
    - ``error_weight``, ``input_weight``, ``iterations``: the norm-optimal law's weight_e
      (1/rad²), weight_du (1/(N m)²) and CG iteration limit;
    - ``torque_limit``: table saturation, N m (or the ``torque_limit`` argument);
    - ``forgetting``: α of Q((1 - α) u + L e), 0 <= α < 1.

    A value of None or its ``UNSET`` value (0, -1 for the delay, "" for the filter) selects
    the joint's ``tuning``, else the law's default (``LAW_DEFAULTS``). Parameters that the
    chosen law does not use are ignored, so that a node can pass all of its parameters and
    switch laws at run time; unknown names are an error.

    Args:
        name: "p", "pd", "feedback" or "norm_optimal".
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
    dt = _check_number("dt", dt, 0.0, strict=True)
    p: dict[str, object] = {**COMMON_DEFAULTS, **LAW_DEFAULTS[name], **(tuning or {})}
    if torque_limit is not None:
        p["torque_limit"] = torque_limit
    for key, value in params.items():
        if value is not None and not (key in UNSET and value == UNSET[key]):
            p[key] = value
    limit = _check_number("torque_limit", p["torque_limit"], 0.0, strict=True, allow_inf=True)
    q = _make_q(p["q_filter"], _check_number("q_cutoff_hz", p["q_cutoff_hz"], 0.0, strict=True),
                p["q_order"], dt)
    forgetting = p["forgetting"]
    if name == "p":
        return PTypeLaw(_check_number("gain", p["gain"], 0.0, strict=True),
                        _check_int("delay", p["delay"], 0), q, limit, forgetting)
    if name == "pd":
        return PDTypeLaw(_check_number("gain", p["gain"], 0.0),
                         _check_number("derivative_gain", p["derivative_gain"], 0.0),
                         _check_int("delay", p["delay"], 0), q, dt, limit, forgetting)
    if model is None:
        raise ValueError(f"law {name!r} needs a closed-loop model")
    if name == "feedback":
        if model.feedback_gains is None:
            raise ValueError("law 'feedback' needs a model built from the controller gains")
        return FeedbackErrorLaw(_check_number("gain", p["gain"], 0.0, strict=True),
                                *model.feedback_gains, _check_int("delay", p["delay"], 0), q,
                                dt, limit, forgetting)
    if not math.isclose(model.dt, dt, rel_tol=1e-9):
        raise ValueError(f"the model's sample period {model.dt:g} s differs from dt {dt:g} s")
    return NormOptimalLaw(model, _check_number("error_weight", p["error_weight"], 0.0, strict=True),
                          _check_number("input_weight", p["input_weight"], 0.0, strict=True),
                          q, _check_int("iterations", p["iterations"], 1), limit, forgetting)
