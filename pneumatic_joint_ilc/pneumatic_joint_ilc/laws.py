"""ILC learning laws u_{j+1} = Q(u_j + L e_j) ([NH] eq. 18-19).

Conventions (see ``models``): u is the feedforward torque table τ_ILC (N m), e = φ_d - φ the
tracking error (rad), and the model G maps u to the angle, so Δe = -G Δu. Each law gives its
convergence factor |Q (1 - L G e^{jωv})| per frequency; ``convergence`` takes its supremum.

Delay v ([NH] eq. 13): ``update`` receives e_j[k] for k = 0..N-1 as recorded, *not* shifted; the
law uses e_j[k + v] for table entry k ([NH] eq. 19a). For k + v >= N the error is held at its last
value e_j[N-1]: trials end at rest, so the final error is the best guess of what follows, and a
hold (unlike zeros) puts no artificial step into the error, which a PD law would differentiate
into a spike.
"""

from __future__ import annotations

import itertools
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
from scipy import fft

from .argument_checks import check_int, check_number
from .models import ClosedLoopModel
from .q_filters import IdentityQ, QFilter


class LearningLaw(ABC):
    """One learning law: the update between trials and its convergence factor.

    Attributes:
        name: Law name as used by ``law_config.make_law`` and stored with a table.
        delay: v of [NH] eq. 13, samples.
        q: Zero-phase Q filter.
        torque_limit: Saturation of the table, N m (``update`` clips to ±torque_limit).
        forgetting: α of the update Q((1 - α) u_j + L e_j), 0 <= α < 1: the robust ILC's
            forgetting factor. A table entry that no error asks for decays towards zero.
    """

    name: str

    def __init__(self, delay: int, q: QFilter, torque_limit: float,
                 forgetting: float = 0.0) -> None:
        self.delay = check_int("delay", delay, 0)
        self.forgetting = check_number("forgetting", forgetting, 0.0)
        if not self.forgetting < 1.0:
            raise ValueError(f"forgetting must be in [0, 1), got {forgetting!r}")
        if not isinstance(q, QFilter):
            raise ValueError(f"q must be a QFilter, got {q!r}")
        self.q = q
        self.torque_limit = check_number("torque_limit", torque_limit, 0.0, strict=True,
                                         allow_inf=True)

    def update(self, u: np.ndarray, e: np.ndarray, feedback: np.ndarray | None = None,
               trials_learned: int = 0, e_max_history: Sequence[float] = ()) -> np.ndarray:
        """Next table u_{j+1} from the applied table and the error of trial j.

        Args:
            u: Table u_j applied in trial j, shape (N,), N m.
            e: Error e_j[k] = φ_d[k] - φ[k] of trial j, k = 0..N-1 (not shifted), shape (N,),
                rad.
            feedback: Feedback torque of trial j (PI and velocity terms), shape (N,), N m;
                only the feedback-error law uses it (and requires it).
            trials_learned: How many trials the table u_j has been learned from (0: a new
                table); only a law with a schedule (``FastStartLaw``) uses it.
            e_max_history: e_max (rad) of every trial the table has been learned from, trial
                j last; only a law that reacts to the measured errors (``RelaxedLaw``) uses it.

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
        return np.clip(self.linear_update(u, e, feedback), -self.torque_limit,
                       self.torque_limit)

    def _kept(self, u: np.ndarray) -> np.ndarray:
        """(1 - α) u: what the update keeps of the applied table."""
        return u if self.forgetting == 0.0 else (1.0 - self.forgetting) * u

    @abstractmethod
    def linear_update(self, u: np.ndarray, e: np.ndarray,
                      feedback: np.ndarray | None) -> np.ndarray:
        """The linear step Q((1 - α) u + L e) of [NH] eq. 18, without saturation or input checks.

        ``update`` clips it to the torque limit; the lifted-domain analysis
        (``convergence.spectral_radius_estimate``) iterates it as it is, since the map it
        studies must be linear.

        Args:
            u: Table u_j, shape (N,), N m, finite.
            e: Error e_j (not shifted), shape (N,), rad, finite.
            feedback: Feedback torque of trial j, shape (N,), N m: the feedback-error law's
                input, which the other laws ignore.

        Returns:
            u_{j+1} before saturation, shape (N,), N m.
        """

    @abstractmethod
    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        """L(e^{jω}) e^{jωv}: the learning operator from e_j to Δu, delay included."""

    def convergence_factor(self, model: ClosedLoopModel, omega: np.ndarray) -> np.ndarray:
        """|Q(e^{jω}) (1 - α - L(e^{jω}) G(e^{jω}) e^{jωv})|: per frequency, [NH] eq. 20a.

        Args:
            model: Closed-loop model G (τ_ILC -> φ).
            omega: Frequencies, rad/sample, any shape.

        Returns:
            The factor, dimensionless, shape of ``omega``.
        """
        g = model.frequency_response(omega)
        return np.abs(self.q.frequency_response(omega)
                      * (1.0 - self.forgetting - self._learning_response(omega) * g))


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
        self.gain = check_number("gain", gain, 0.0, strict=True)

    def __repr__(self) -> str:
        return f"PTypeLaw(gain={self.gain:g}, delay={self.delay}, q={self.q!r})"

    def linear_update(self, u: np.ndarray, e: np.ndarray, _feedback=None) -> np.ndarray:
        return self.q.apply(self._kept(u) + self.gain * _shifted(e, self.delay))

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        return self.gain * np.exp(1j * omega * self.delay)


class PITypeLaw(PTypeLaw):
    """P-type law plus the loop's integrator transfer: the torque the integrator supplied.

    u_{j+1}[k] = Q(u_j[k] + gain e_j[k + v] + k_I dt Σ_{i <= k + v, |e_j[i]| >= d} e_j[i]),

    k_I the position loop's integral gain and d its integral deadband. The integrator starts
    each trial at zero and integrates the errors outside its deadband, so the sum is the
    torque k_I ∫e it held at sample k + v of trial j: the table takes over what the
    integrator had to supply (the friction's steady torque on a plateau), and in the next
    trial the integrator need not build it up again. In the frequency domain (the deadband
    left out) L = (gain + k_I dt / (1 - e^{-jω})) e^{jωv}; with G(e^{jω}) -> jω/(k_I dt) as
    ω -> 0 (the loop's integrator, G(1) = 0), L G -> 1 and the factor |1 - L G| -> 0: the
    slow components converge, where the plain P-type's factor tends to 1 (a marginal bound).
    With a deadband the step is linear in the errors outside it only.

    Args:
        gain: k_p,ILC, N m/rad (> 0).
        integral_gain: k_I of the loop, N m/(rad s) (> 0).
        delay: v, samples.
        q: Q filter.
        dt: Sample period, s.
        torque_limit: Table saturation, N m.
        integral_deadband: The loop's integral deadband d, rad (>= 0).
    """

    name = "pi"

    def __init__(self, gain: float, integral_gain: float, delay: int,
                 q: QFilter | None = None, dt: float = 1e-3, torque_limit: float = math.inf,
                 forgetting: float = 0.0, integral_deadband: float = 0.0) -> None:
        super().__init__(gain, delay, q, torque_limit, forgetting)
        self.integral_gain = check_number("integral_gain", integral_gain, 0.0, strict=True)
        self.dt = check_number("dt", dt, 0.0, strict=True)
        self.integral_deadband = check_number("integral_deadband", integral_deadband, 0.0)

    def __repr__(self) -> str:
        return (f"PITypeLaw(gain={self.gain:g}, integral_gain={self.integral_gain:g}, "
                f"delay={self.delay}, q={self.q!r}, "
                f"integral_deadband={self.integral_deadband:g})")

    def linear_update(self, u: np.ndarray, e: np.ndarray, _feedback=None) -> np.ndarray:
        integrated = np.where(np.abs(e) >= self.integral_deadband, e, 0.0)
        integral = self.integral_gain * self.dt * np.cumsum(integrated)
        return self.q.apply(self._kept(u) + self.gain * _shifted(e, self.delay)
                            + _shifted(integral, self.delay))

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        z_inv = np.exp(-1j * omega)
        with np.errstate(divide="ignore", invalid="ignore"):
            integral = self.integral_gain * self.dt / (1.0 - z_inv)
        return (self.gain + integral) * np.exp(1j * omega * self.delay)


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
        self.kp = check_number("kp", kp, 0.0)
        self.kd = check_number("kd", kd, 0.0)
        if self.kp == 0 and self.kd == 0:
            raise ValueError("a PD law needs kp > 0 or kd > 0")
        self.dt = check_number("dt", dt, 0.0, strict=True)

    def __repr__(self) -> str:
        return (f"PDTypeLaw(kp={self.kp:g}, kd={self.kd:g}, delay={self.delay}, "
                f"q={self.q!r}, dt={self.dt:g})")

    def linear_update(self, u: np.ndarray, e: np.ndarray, _feedback=None) -> np.ndarray:
        shifted = _shifted(e, self.delay)
        rate = np.gradient(shifted, self.dt) if shifted.size > 1 else np.zeros_like(shifted)
        return self.q.apply(self._kept(u) + self.kp * shifted + self.kd * rate)

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        return (self.kp + 1j * self.kd * np.sin(omega) / self.dt) * np.exp(1j * omega * self.delay)


class FeedbackErrorLaw(LearningLaw):
    """Feedback-error law: u_{j+1}[k] = Q(u_j[k] + γ τ_fb,j[k + v]).

    τ_fb,j is the torque the feedback controller (PI and velocity terms) had to add in trial
    j. If the trial repeats, u_j + τ_fb,j is the whole torque the joint needed, friction
    included, so the table learns it directly. In the lifted form this is [NH] eq. 18 with the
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
        self.gain = check_number("gain", gain, 0.0, strict=True)
        self.kp = check_number("kp", kp, 0.0)
        self.ki = check_number("ki", ki, 0.0)
        self.kd = check_number("kd", kd, 0.0)
        self.dt = check_number("dt", dt, 0.0, strict=True)

    def __repr__(self) -> str:
        return (f"FeedbackErrorLaw(gain={self.gain:g}, kp={self.kp:g}, ki={self.ki:g}, "
                f"kd={self.kd:g}, delay={self.delay}, q={self.q!r})")

    def linear_update(self, u: np.ndarray, e: np.ndarray,
                      feedback: np.ndarray | None) -> np.ndarray:
        if feedback is None:
            raise ValueError("the feedback-error law needs the trial's feedback torque")
        return self.q.apply(self._kept(u) + self.gain * _shifted(feedback, self.delay))

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        z_inv = np.exp(-1j * omega)
        with np.errstate(divide="ignore", invalid="ignore"):
            c = self.kp + self.ki * self.dt / (1.0 - z_inv) + self.kd * (1.0 - z_inv) / self.dt
        return self.gain * c * np.exp(1j * omega * self.delay)


class _ComposedLaw(LearningLaw):
    """A law made of another one, ``inner``: its linear step and learning operator are inner's.

    For ``FastStartLaw`` inner is the steady law (the one a table converges under), for
    ``RelaxedLaw`` the relaxed law at its full step.
    """

    def __init__(self, name: str, inner: LearningLaw) -> None:
        super().__init__(inner.delay, inner.q, inner.torque_limit, inner.forgetting)
        self.name = name
        self.inner = inner

    def linear_update(self, u: np.ndarray, e: np.ndarray,
                      feedback: np.ndarray | None) -> np.ndarray:
        return self.inner.linear_update(u, e, feedback)

    def _learning_response(self, omega: np.ndarray) -> np.ndarray:
        return self.inner._learning_response(omega)


class FastStartLaw(_ComposedLaw):
    """A fast law for a new table's first trials, then a steady one.

    The first ``start_trials`` updates of a table (``update``'s ``trials_learned``) are the
    ``start`` law's, every later one the ``steady`` law's. A start law that nearly inverts the
    loop in a low band (the feedback-error law at γ = 1: 1 - L G is the loop's sensitivity,
    ~0 up to a few Hz) takes most of trial 1's error out in two updates; the steady law then
    learns the rest (breakaways, above the start law's band) without the hunting that a step
    that large causes on plateaus static friction holds. Each update contracts by its own
    law's factor, so the convergence factor is the larger of the two at every frequency.

    Args:
        start: The law of the first updates.
        steady: The law of every later update (its delay, Q and torque limit are this law's).
        start_trials: How many updates of a new table the start law makes (>= 1).
    """

    def __init__(self, name: str, start: LearningLaw, steady: LearningLaw,
                 start_trials: int) -> None:
        super().__init__(name, steady)
        self.start = start
        self.steady = steady
        self.start_trials = check_int("start_trials", start_trials, 1)

    def __repr__(self) -> str:
        return (f"FastStartLaw(start={self.start!r} for {self.start_trials} trials, "
                f"steady={self.steady!r})")

    def update(self, u: np.ndarray, e: np.ndarray, feedback: np.ndarray | None = None,
               trials_learned: int = 0, e_max_history: Sequence[float] = ()) -> np.ndarray:
        law = self.start if trials_learned < self.start_trials else self.steady
        return law.update(u, e, feedback)

    def convergence_factor(self, model: ClosedLoopModel, omega: np.ndarray) -> np.ndarray:
        return np.maximum(self.start.convergence_factor(model, omega),
                          self.steady.convergence_factor(model, omega))


#: A trial's e_max above this multiple of the previous trial's is a rise (``RelaxedLaw``).
RISE_RATIO = 1.1
#: Rises of a table's history that ``RelaxedLaw`` does not count: one rise is how a steady law
#: takes over from a fast start on plateaus static friction holds; hunting rises again and again.
FREE_RISES = 1
#: The smallest step ``RelaxedLaw`` takes, as a fraction of its law's.
MIN_STEP = 0.25


class RelaxedLaw(_ComposedLaw):
    """A law whose step shrinks each time the measured error rises again (hunting).

    u_{j+1} = u_j + s_j (law(u_j, e_j) - u_j),   s_j = max(MIN_STEP, relaxation^r_j),

    r_j the trials of the table's history whose e_max exceeded RISE_RATIO times the previous
    trial's, less FREE_RISES. Stiction makes the response to a table change depend on where
    a breakaway falls, so a step that the linear model says contracts can overshoot a
    breakaway and the next one undershoot it: the error rises every second trial. A smaller
    step takes the table to the breakaway without jumping across it. The steps already taken
    are kept; s never grows back, so a table whose plant changed learns on at the small step.

    Per frequency the step maps the table's error z -> (1 - s) + s z, z the law's factor: its
    magnitude is at most 1 - s (1 - |z|), which for s in [MIN_STEP, 1] is largest at
    s = MIN_STEP. The bound is thus below 1 exactly where the law's is.

    Args:
        law: The law whose step is relaxed (its delay, Q and torque limit are this law's).
        relaxation: The factor of each counted rise, 0 < relaxation <= 1.
    """

    def __init__(self, law: LearningLaw, relaxation: float) -> None:
        super().__init__(law.name, law)
        self.relaxation = check_number("relaxation", relaxation, 0.0, strict=True)
        if not self.relaxation <= 1.0:
            raise ValueError(f"relaxation must be in (0, 1], got {relaxation!r}")

    def __repr__(self) -> str:
        return f"RelaxedLaw({self.inner!r}, relaxation={self.relaxation:g})"

    def step_fraction(self, e_max_history: Sequence[float]) -> float:
        """The step's fraction s for the e_max (any unit) of the trials learned, oldest first."""
        history = [float(x) for x in e_max_history]
        rises = sum(1 for before, after in itertools.pairwise(history)
                    if after > RISE_RATIO * before)
        return max(MIN_STEP, self.relaxation ** max(0, rises - FREE_RISES))

    def update(self, u: np.ndarray, e: np.ndarray, feedback: np.ndarray | None = None,
               trials_learned: int = 0, e_max_history: Sequence[float] = ()) -> np.ndarray:
        # Both tables lie within the torque limit, so does every point between them.
        step = self.step_fraction(e_max_history)
        full = self.inner.update(u, e, feedback, trials_learned, e_max_history)
        return full if step == 1.0 else (1.0 - step) * np.asarray(u, dtype=float) + step * full

    def convergence_factor(self, model: ClosedLoopModel, omega: np.ndarray) -> np.ndarray:
        factor = self.inner.convergence_factor(model, omega)
        return np.maximum(factor, 1.0 - MIN_STEP * (1.0 - factor))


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
        self.weight_e = check_number("weight_e", weight_e, 0.0, strict=True)
        self.weight_du = check_number("weight_du", weight_du, 0.0, strict=True)
        self.iterations = check_int("iterations", iterations, 1)
        self.regularisation = self.weight_du / self.weight_e
        self._cached_preconditioner: tuple[int, int, np.ndarray] | None = None

    def __repr__(self) -> str:
        return (f"NormOptimalLaw(weight_e={self.weight_e:g}, weight_du={self.weight_du:g}, "
                f"iterations={self.iterations}, q={self.q!r}, model={self.model!r})")

    def linear_update(self, u: np.ndarray, e: np.ndarray, _feedback=None) -> np.ndarray:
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
