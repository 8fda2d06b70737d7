"""ROS-free model of the pneumatic swivel joint: explicit state, deterministic stepping.

Physics ([NH] eq. 2a-2c, plus what the paper leaves out):

    J φ̈ = V_spec (p1 - p2) - τ_f(φ̇) + τ_load
    ṗ1  = n (R T ṁ1 - p1 V_spec φ̇) / V1,   V1 = V_spec (φ_max + φ) + V_dead
    ṗ2  = n (R T ṁ2 + p2 V_spec φ̇) / V2,   V2 = V_spec (φ_max - φ) + V_dead

State (Drake style, one flat vector, shape ``(STATE_SIZE,)``, SI units)::

    x = [angle rad, velocity rad/s, p1 Pa, p2 Pa, flow1 kg/s, flow2 kg/s]

``flow1``/``flow2`` are the valves' lagged flows (the first-order lag states). The chamber
receives that flow scaled by the pressure-limit factor (below), which is 1 everywhere except in
the last ``PRESSURE_LIMIT_BAND`` before the supply (inflow) or ambient (outflow) pressure.

One call of :meth:`PneumaticJointModel.step` advances by ``dt`` with the valve command and the
load held constant (zero-order hold), in a fixed number of equal sub-steps h. The integrator is
a velocity-Verlet splitting, K(h/2) C(h) K(h) C(h) ... C(h) K(h/2), chosen so that no part of
the dynamics has to be made stable by a small step:

- K, the velocity kick, Moreau-style time-stepping for stick-slip friction. The torque that
  would bring the joint to rest within the kick is ``J ω / Δt + τ_drive``; if static friction
  can supply it (``|·| ≤ τ_s``) the joint sticks (ω = 0 exactly), otherwise it slides against
  the Stribeck torque at the current speed, the viscous part implicit. Why not a regularised
  sign (tanh(ω/ε)): to hold the joint within 1e-4 rad under 0.8 τ_s, ε must be tiny, and the
  damping slope τ_s/ε then needs sub-steps far below 1 µs for explicit integration. The
  set-valued stick law is exact at ω = 0, costs nothing and cannot chatter. The Stribeck
  torque τ_f(ω) = sign(ω)(τ_c + (τ_s - τ_c) exp(-(ω/ω_s)²)) + b ω is smooth for ω ≠ 0 and
  tends to τ_s, the stick threshold, as ω → 0. A kick against an end stop the joint rests on
  keeps no velocity into the stop.
- C, the chamber update: the angle drifts with the kicked velocity and is clamped at ±φ_max
  (inelastic hard stop: the velocity into the stop is dropped). The pressures follow from
  s = p Vⁿ, which obeys ds/dt = n R T ṁ Vⁿ⁻¹: the compression part p ← p (V_old/V_new)ⁿ is
  exact (a fast swing into the small end-stop volume cannot drive a pressure negative or
  unstable), and the valve mass over the sub-step sees Vⁿ⁻¹ at the mid-volume (V is linear in
  time during the drift). At fixed volume this is exact mass balance, Δp = n R T Δm / V. The
  valve lag is integrated exactly (constant command), so Δm is the exact integral of the
  lagged flow, scaled by the pressure-limit factor.

Smooth motion converges at second order (3 sub-steps: ~1e-5 rad from the converged solution on
a 3 s swing); stick-slip transitions and stop impacts are first order, as for any time-stepping
scheme that does not locate events.

The pressure-limit factor falls linearly from 1 to 0 over the band before p_supply (inflow) or
p_atm (outflow). The sub-step is bounded so that the largest flow into the smallest chamber
moves the pressure by at most half the band, which makes the approach to a limit monotone: no
overshoot past p_supply or below p_atm from the valve, no chatter. A linear ramp (rather than a
smoother one) gives the lowest slope for the band and hence the largest admissible sub-step.

Everything inside a step is plain Python float arithmetic (numpy per-call overhead would
dominate at this size); arrays appear only at the step boundary. The plant runs this at 1 kHz.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from pneumatic_joint_description.profile import JointProfile

STATE_SIZE = 6
ANGLE, VELOCITY, P1, P2, FLOW1, FLOW2 = range(STATE_SIZE)

PRESSURE_LIMIT_BAND = 1.0e4
"""Width of the band before p_supply / p_atm in which the valve flow is faded out, Pa."""

# Largest valve pressure change per sub-step (full flow, dead volume), as a fraction of the
# band. Up to 1 keeps the approach to a limit monotone; 0.5 leaves room for the mid-volume
# factor of a compressing chamber and keeps the fade resolved over a few sub-steps.
_LIMITER_STEP_FRACTION = 0.5
_LAG_SUBSTEPS = 4  # sub-steps per valve time constant: the flow-pressure coupling stays accurate
_MECH_PHASE_PER_SUBSTEP = 0.1  # rad of the stiffest pneumatic-spring oscillation per sub-step


def _finite_or_zero(value: float) -> float:
    """``value`` as a float; NaN and ±inf (a broken upstream signal) become 0."""
    value = float(value)
    return value if math.isfinite(value) else 0.0


def _velocity_kick(profile: JointProfile, duration: float) -> Callable[[float, float], float]:
    """``kick(w, drive) -> w'``: velocity (rad/s) after ``duration`` s under ``drive`` (N m).

    ``drive`` is every torque except friction. With friction, the stick-slip time-stepping of
    the module docstring: stick (w' = 0) if static friction can stop the joint within
    ``duration``, else slide against the Stribeck torque at ``w``, viscous part implicit.
    """
    fr = profile.friction
    inertia = profile.inertia
    if not fr.enabled:
        gain = duration / inertia

        def kick(w: float, drive: float) -> float:
            return w + gain * drive

        return kick

    j_over_t = inertia / duration
    slide_gain = 1.0 / (j_over_t + fr.viscous)
    t_static = fr.static
    t_coulomb = fr.coulomb
    t_stribeck = fr.static - fr.coulomb
    inv_w_stribeck = 1.0 / fr.stribeck_velocity

    def kick(w: float, drive: float) -> float:
        stop_torque = j_over_t * w + drive  # torque that would bring the joint to rest
        if -t_static <= stop_torque <= t_static:
            return 0.0
        r = w * inv_w_stribeck
        slide = t_coulomb + t_stribeck * math.exp(-r * r)
        if stop_torque > 0.0:
            return (stop_torque - slide) * slide_gain
        return (stop_torque + slide) * slide_gain

    return kick


class PneumaticJointModel:
    """Deterministic discrete-time joint model; holds parameters only, never state.

    Args:
        profile: Joint parameters.
        dt: Step period, s (the command and the load are held over one step).
        substeps: Fixed number of sub-steps per step. ``None`` picks the smallest count that
            keeps the sub-step within the stability and accuracy bounds for this profile
            (see :meth:`max_substep`); an explicit count below that bound is refused.
    """

    def __init__(self, profile: JointProfile, dt: float = 1e-3, substeps: int | None = None):
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
        self.profile = profile
        self.dt = float(dt)
        min_substeps = max(1, math.ceil(self.dt / self.max_substep(profile) - 1e-9))
        if substeps is None:
            substeps = min_substeps
        elif substeps < min_substeps:
            raise ValueError(f"profile '{profile.name}' needs at least {min_substeps} "
                             f"sub-steps per {self.dt} s step, got {substeps}")
        self.substeps = int(substeps)

        h = self.dt / self.substeps
        tau = profile.valve.time_constant
        lag_decay = math.exp(-h / tau)
        # Everything the sub-step needs, as one tuple of floats (unpacked once per step).
        self._constants = (
            h, profile.v_spec, profile.phi_max, profile.v_dead, profile.n, profile.nrt,
            profile.p_supply - PRESSURE_LIMIT_BAND, profile.p_atm + PRESSURE_LIMIT_BAND,
            profile.p_supply, profile.p_atm, 1.0 / PRESSURE_LIMIT_BAND,
            # lag over h: flow = c + (f - c) e^{-h/τ}, mass = c h + (f - c) τ (1 - e^{-h/τ})
            lag_decay, tau * (1.0 - lag_decay),
        )
        self._kick_full = _velocity_kick(profile, h)
        self._kick_half = _velocity_kick(profile, 0.5 * h)

    @staticmethod
    def max_substep(profile: JointProfile) -> float:
        """Largest admissible sub-step for ``profile``, s.

        The minimum of: the pressure-limiter bound (full valve flow into the dead volume moves
        the pressure by at most half the limiter band), a quarter of the valve time constant,
        and 0.1 rad of phase of the stiffest pneumatic spring (both chambers at p_supply in the
        dead volume), so that the symplectic mechanics stays accurate.
        """
        limiter = (_LIMITER_STEP_FRACTION * PRESSURE_LIMIT_BAND * profile.v_dead
                   / (profile.nrt * profile.valve.max_mass_flow))
        lag = profile.valve.time_constant / _LAG_SUBSTEPS
        k_max = 2.0 * profile.n * profile.v_spec ** 2 * profile.p_supply / profile.v_dead
        mechanics = _MECH_PHASE_PER_SUBSTEP / math.sqrt(k_max / profile.inertia)
        return min(limiter, lag, mechanics)

    def initial_state(self, angle: float = 0.0, p1: float | None = None,
                      p2: float | None = None) -> np.ndarray:
        """State at rest: ``angle`` (rad), pressures (Pa, default p_mean), zero flows."""
        prof = self.profile
        p1 = prof.p_mean if p1 is None else float(p1)
        p2 = prof.p_mean if p2 is None else float(p2)
        if not (math.isfinite(angle) and abs(angle) <= prof.phi_max):
            raise ValueError(f"initial angle {angle!r} is outside the end stops ±{prof.phi_max}")
        if not (math.isfinite(p1) and math.isfinite(p2) and p1 >= 0 and p2 >= 0):
            raise ValueError(f"initial pressures must be finite and >= 0, got {p1!r}, {p2!r}")
        return np.array([float(angle), 0.0, p1, p2, 0.0, 0.0])

    def step(self, x: np.ndarray, mass_flow_cmd: tuple[float, float],
             load_torque: float = 0.0) -> np.ndarray:
        """State after one step ``dt``; pure (``x`` is not modified) and deterministic.

        Args:
            x: State at step k, shape ``(STATE_SIZE,)``.
            mass_flow_cmd: Commanded valve mass flows (ṁ1, ṁ2), kg/s, positive into the
                chamber; saturated to ±max_mass_flow, non-finite values count as zero.
            load_torque: External torque on the joint, N m, positive in +angle direction;
                a non-finite value counts as zero.

        Returns:
            State at step k+1, a new array of shape ``(STATE_SIZE,)``.
        """
        (h, v_spec, phi_max, v_dead, n, nrt, p_in_fade, p_out_fade, p_supply, p_atm, inv_band,
         lag_decay, lag_mass) = self._constants
        kick_full = self._kick_full
        kick_half = self._kick_half
        angle, w, p1, p2, f1, f2 = np.asarray(x, dtype=np.float64).tolist()
        m_max = self.profile.valve.max_mass_flow
        c1 = min(m_max, max(-m_max, _finite_or_zero(mass_flow_cmd[0])))
        c2 = min(m_max, max(-m_max, _finite_or_zero(mass_flow_cmd[1])))
        load = _finite_or_zero(load_torque)
        c1h = c1 * h
        c2h = c2 * h
        v1 = v_spec * (phi_max + angle) + v_dead
        v2 = v_spec * (phi_max - angle) + v_dead

        # Velocity Verlet: K(h/2) [C(h) K(h)]... C(h) K(h/2), where K is the velocity kick
        # and C drifts the angle and updates the chambers (volume change, then valve mass).
        w = kick_half(w, v_spec * (p1 - p2) + load)
        last = self.substeps - 1
        for i in range(self.substeps):
            # drift, inelastic end stops
            new_angle = angle + h * w
            if new_angle >= phi_max:
                new_angle = phi_max
                w = min(w, 0.0)
            elif new_angle <= -phi_max:
                new_angle = -phi_max
                w = max(w, 0.0)

            # volume change: s = p V^n obeys ds/dt = n R T ṁ V^(n-1); the compression part is
            # exact, the valve mass sees V^(n-1) at the mid-volume (V is linear in t here)
            if new_angle != angle:
                angle = new_angle
                v1_new = v_spec * (phi_max + angle) + v_dead
                v2_new = v_spec * (phi_max - angle) + v_dead
                q1 = v1 / v1_new
                q2 = v2 / v2_new
                p1 *= q1 ** n
                p2 *= q2 ** n
                gain1 = nrt * (0.5 + 0.5 * q1) ** (n - 1.0) / v1_new
                gain2 = nrt * (0.5 + 0.5 * q2) ** (n - 1.0) / v2_new
                v1 = v1_new
                v2 = v2_new
            else:
                gain1 = nrt / v1
                gain2 = nrt / v2

            # valve: exact lag, exact delivered mass, faded out near supply / ambient
            m1 = c1h + (f1 - c1) * lag_mass
            m2 = c2h + (f2 - c2) * lag_mass
            f1 = c1 + (f1 - c1) * lag_decay
            f2 = c2 + (f2 - c2) * lag_decay
            if m1 > 0.0:
                if p1 > p_in_fade:
                    m1 *= max(0.0, (p_supply - p1) * inv_band)
            elif p1 < p_out_fade:
                m1 *= max(0.0, (p1 - p_atm) * inv_band)
            if m2 > 0.0:
                if p2 > p_in_fade:
                    m2 *= max(0.0, (p_supply - p2) * inv_band)
            elif p2 < p_out_fade:
                m2 *= max(0.0, (p2 - p_atm) * inv_band)
            p1 += gain1 * m1
            p2 += gain2 * m2

            drive = v_spec * (p1 - p2) + load
            w = kick_half(w, drive) if i == last else kick_full(w, drive)
            # resting against a stop: the contact takes the velocity into it
            if (w > 0.0 and angle >= phi_max) or (w < 0.0 and angle <= -phi_max):
                w = 0.0

        # The lag is a convex combination of in-range values; clamp only rounding.
        f1 = min(m_max, max(-m_max, f1))
        f2 = min(m_max, max(-m_max, f2))
        return np.array((angle, w, p1, p2, f1, f2))
