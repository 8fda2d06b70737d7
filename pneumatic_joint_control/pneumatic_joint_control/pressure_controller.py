"""Flatness-based pressure loop of one chamber ([NH] eq. 5-9).

The chamber pressure is a flat output of [NH] eq. 2b/2c. Solving
``pdot_i = n/V_i (R T mdot_i - p_i Vdot_i)`` for the mass flow ([NH] eq. 7) and imposing the
linear error dynamics of [NH] eq. 9 gives

    nu_i   = pdot_i,d - k_i (p_i - p_i,d)
    mdot_i = V_i/(n R T) (nu_i + n p_i Vdot_i / V_i) = (V_i nu_i + n p_i Vdot_i)/(n R T)

with the chamber volumes of the profile, dead volume included:
``V_1 = V_spec (phi_max + phi) + V_dead``, ``Vdot_1 = +V_spec phidot`` and
``V_2 = V_spec (phi_max - phi) + V_dead``, ``Vdot_2 = -V_spec phidot``.
The flow is then saturated to the valve's limit.

Discretisation: the loop runs at a sample period dt with the flow held between samples. With
the continuous gain the sampled error pole would be ``1 - k_i dt`` (8 % faster than designed
at k_i dt = 0.15); the controller uses ``k_eff = (1 - exp(-k_i dt))/dt`` instead, so the
sampled error decays exactly like ``exp(-k_i t)``: the time constant is 1/k_i as designed.
"""

from __future__ import annotations

import math

from pneumatic_joint_description.profile import JointProfile


class ChamberPressureController:
    """Pressure controller of chamber 1 or 2 ([NH] eq. 7 and 9).

    Parameters:
        profile: Nominal joint model (V_spec, phi_max, V_dead, n R T, valve limit).
        chamber: 1 (volume grows with the angle) or 2 (shrinks with it).
        gain: k_i of [NH] eq. 9, 1/s: the designed pressure time constant is 1/gain.
        dt: Nominal sample period, s.
    """

    __slots__ = ("_dt", "_k_eff", "_max_flow", "_n", "_nrt", "_sign", "_v0", "_v_spec", "gain")

    def __init__(self, profile: JointProfile, chamber: int, gain: float, dt: float) -> None:
        if chamber not in (1, 2):
            raise ValueError(f"chamber must be 1 or 2, got {chamber!r}")
        if not (math.isfinite(gain) and gain > 0):
            raise ValueError(f"pressure gain must be > 0, got {gain!r}")
        self.gain = float(gain)
        self._sign = 1.0 if chamber == 1 else -1.0
        self._v_spec = profile.v_spec
        self._v0 = profile.v_spec * profile.phi_max + profile.v_dead
        self._n = profile.n
        self._nrt = profile.nrt
        self._max_flow = profile.valve.max_mass_flow
        self._dt = -1.0
        self._k_eff = 0.0
        self._set_dt(dt)

    def _set_dt(self, dt: float) -> None:
        self._dt = dt
        self._k_eff = -math.expm1(-self.gain * dt) / dt

    def mass_flow(self, angle: float, velocity: float, pressure: float, demand: float,
                  demand_rate: float, dt: float) -> float:
        """Valve mass flow for one sample.

        Parameters:
            angle: phi, rad.
            velocity: phidot, rad/s.
            pressure: Measured p_i, Pa.
            demand: p_i,d, Pa.
            demand_rate: pdot_i,d, Pa/s.
            dt: Sample period of this step, s.

        Returns:
            mdot_i, kg/s (positive into the chamber), within +-valve.max_mass_flow.
        """
        if dt != self._dt:
            self._set_dt(dt)
        sv = self._sign * self._v_spec
        nu = demand_rate - self._k_eff * (pressure - demand)
        flow = ((self._v0 + sv * angle) * nu + self._n * pressure * sv * velocity) / self._nrt
        limit = self._max_flow
        if flow > limit:
            return limit
        if flow < -limit:
            return -limit
        return flow
