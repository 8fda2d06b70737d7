"""The joint controller: position loop, torque split and flatness-based pressure loops.

Per sample (paper Fig. 5 without the valve compensation):

1. position loop (``position_controller``): ``tau = J phi_dd_d + k_d (phi_dot_d - phi_dot)
   + k_p e + k_I int e`` plus ``tau_ILC`` ([NH] eq. 10, 19b, 21), saturated with anti-windup;
2. split (``torque_split``, [NH] eq. 22) into clamped pressure demands and their rates;
3. pressure loops (``pressure_controller``, [NH] eq. 7, 9): one valve mass flow per chamber.

The pressure feedforward ``pdot_i,d`` needs ``taudot``. It is computed analytically, without
differentiating noisy signals:

- feedforward ``J phi_dd_d``  -> ``J phi_ddd_d`` (the reference jerk);
- PI ``k_p e + k_I int e``     -> ``k_p (phi_dot_d - phi_dot) + k_I e`` (measured velocity);
- velocity term ``k_d (phi_dot_d - phi_dot)`` -> 0 (e'' ~ 0 when tracking; the pressure
  feedback follows this part; why, see ``position_controller``);
- ILC ``tau_ILC[k]``           -> ``tau_ilc_rate`` given by the caller (a central difference
  of the table).

The step uses plain floats and slotted objects: apart from the returned ``ControlOutput`` it
allocates nothing but float temporaries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

from pneumatic_joint_control.position_controller import PositionController
from pneumatic_joint_control.pressure_controller import ChamberPressureController
from pneumatic_joint_control.torque_split import TorqueSplit
from pneumatic_joint_description.bounded_input import InputError, read_yaml_file
from pneumatic_joint_description.profile import JointProfile


class GainsError(ValueError):
    """A gains file or mapping is missing, malformed or holds an invalid value."""


@dataclass(frozen=True)
class ControllerGains:
    """Gains of the joint controller (SI).

    The defaults are those of the default joint (the stiction-damped loop for learning: kp of a
    triple pole at 12.5 rad/s, no integral action, kd 3 N m s/rad, pressure loop 500 1/s); a gains
    file holds other joints' overrides.

    Attributes:
        kp: Proportional gain of the position PI, N m/rad.
        ki: Integral gain of the position PI, N m/(rad s).
        kd: Velocity (damping) gain, N m s/rad.
        pressure_gain: k_i of [NH] eq. 9 for both chambers, 1/s; pressure time constant 1/k_i.
        torque_limit: Limit of |tau| (PI + ILC), N m; None = the largest torque whose pressure
            demands stay inside the clamps around p_m, ``2 V_spec min(p_supply - margin - p_m,
            p_m - p_atm - margin)``.
        pressure_margin: Distance of the pressure demands from p_atm and p_supply, Pa.
        integral_deadband: |e| below which the PI does not integrate, rad (see
            ``position_controller``).
    """

    kp: float = 9.375
    ki: float = 0.0
    kd: float = 3.0
    pressure_gain: float = 500.0
    torque_limit: float | None = None
    pressure_margin: float = 2.0e4
    integral_deadband: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "torque_limit" and value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise GainsError(f"gain '{f.name}' must be a finite number, got {value!r}")
        if min(self.kp, self.ki, self.kd) < 0:
            raise GainsError("kp, ki and kd must be >= 0")
        if self.pressure_gain <= 0:
            raise GainsError(f"pressure_gain must be > 0, got {self.pressure_gain}")
        if self.torque_limit is not None and self.torque_limit <= 0:
            raise GainsError(f"torque_limit must be > 0 or null, got {self.torque_limit}")
        if self.pressure_margin < 0:
            raise GainsError(f"pressure_margin must be >= 0, got {self.pressure_margin}")
        if self.integral_deadband < 0:
            raise GainsError(f"integral_deadband must be >= 0, got {self.integral_deadband}")

    @classmethod
    def from_dict(cls, data: dict) -> ControllerGains:
        """Gains from a flat mapping of the attribute names; missing keys keep the defaults."""
        if not isinstance(data, dict):
            raise GainsError(f"gains must be a mapping, got {type(data).__name__}")
        unknown = set(data) - {f.name for f in fields(cls)}
        if unknown:
            raise GainsError(f"unknown gain key(s) {sorted(unknown)}")
        return cls(**data)


def load_gains(path: str | Path, profile_name: str | None = None) -> ControllerGains:
    """Read gains from a YAML file: overrides of the built-in gains.

    The top-level keys apply to every joint; an optional ``profiles`` mapping holds
    per-profile overrides, applied when ``profile_name`` matches one of its keys.

    Raises:
        GainsError: unreadable file, unknown keys or invalid values.
    """
    path = Path(path)
    try:
        data = read_yaml_file(path)
    except (OSError, InputError) as exc:
        raise GainsError(f"cannot read gains file {path}: {exc}") from None
    if not isinstance(data, dict):
        raise GainsError(f"{path}: the gains file must be a YAML mapping")
    data = dict(data)
    overrides = data.pop("profiles", None) or {}
    if not isinstance(overrides, dict):
        raise GainsError(f"{path}: 'profiles' must be a mapping of profile name to gains")
    if profile_name is not None and profile_name in overrides:
        extra = overrides[profile_name]
        if not isinstance(extra, dict):
            raise GainsError(f"{path}: profiles.{profile_name} must be a mapping")
        data.update(extra)
    try:
        return ControllerGains.from_dict(data)
    except GainsError as exc:
        raise GainsError(f"{path}: {exc}") from None


@dataclass(frozen=True, slots=True)
class Measurement:
    """Sensor values of one sample: angle rad, velocity rad/s, chamber pressures Pa (absolute)."""

    angle: float
    velocity: float
    p1: float
    p2: float


@dataclass(frozen=True, slots=True)
class Reference:
    """Reference of one sample: phi_d rad, its velocity rad/s, acceleration rad/s², jerk rad/s³."""

    angle: float
    velocity: float
    acceleration: float
    jerk: float


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """Result of one controller step.

    Attributes:
        mass_flow_1, mass_flow_2: Valve commands, kg/s, positive into the chamber.
        tau_feedback: Feedback torque, PI + velocity term, N m (without J phi_dd_d and ILC,
            before saturation).
        tau_total: tau of [NH] eq. 21 after saturation, N m.
        p1_d, p2_d: Pressure demands, Pa.
    """

    mass_flow_1: float
    mass_flow_2: float
    tau_feedback: float
    tau_total: float
    p1_d: float
    p2_d: float


class JointController:
    """Flatness-based pressure control + position PI with feedforward ([NH] eq. 7-10, 21-22).

    Parameters:
        profile: Nominal joint model.
        gains: Controller gains.
        dt: Nominal sample period, s (used when ``step`` gets no ``dt``).
    """

    __slots__ = ("_dt", "_p_mean", "position", "pressure_1", "pressure_2", "profile", "split",
                 "torque_limit")

    def __init__(self, profile: JointProfile, gains: ControllerGains, dt: float = 1e-3) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be > 0, got {dt!r}")
        self.profile = profile
        self._dt = dt
        self._p_mean = profile.p_mean
        margin = gains.pressure_margin
        if not profile.p_atm + margin < profile.p_mean < profile.p_supply - margin:
            raise GainsError(f"pressure_margin {margin} Pa leaves no torque around "
                             f"p_m = {profile.p_mean} Pa")
        self.split = TorqueSplit.from_profile(profile, margin)
        capacity = self.split.torque_capacity(profile.p_mean)
        # The PI must saturate where the split does, or the anti-windup would not see it.
        self.torque_limit = capacity if gains.torque_limit is None else min(
            gains.torque_limit, capacity)
        self.position = PositionController(gains.kp, gains.ki, gains.kd, profile.inertia,
                                           self.torque_limit, gains.integral_deadband)
        self.pressure_1 = ChamberPressureController(profile, 1, gains.pressure_gain, dt)
        self.pressure_2 = ChamberPressureController(profile, 2, gains.pressure_gain, dt)

    def reset(self) -> None:
        """Clear the integral state (start of a run)."""
        self.position.reset()

    def step(self, meas: Measurement, ref: Reference, tau_ilc: float = 0.0,
             tau_ilc_rate: float = 0.0, dt: float | None = None) -> ControlOutput:
        """One control sample.

        Parameters:
            meas: Measured angle, velocity and pressures.
            ref: Reference with its derivatives.
            tau_ilc: Learned feedforward torque tau_ILC[k], N m.
            tau_ilc_rate: Its time derivative, N m/s.
            dt: Time since the previous step, s (> 0); None = the nominal dt.

        Returns:
            Valve mass flows, torques and pressure demands. A non-finite measurement (a failed
            sensor) gives zero flow, the valves' safe state, and leaves the integral as it
            was: one NaN must not poison the integrator for good.
        """
        if dt is None:
            dt = self._dt
        elif not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        angle = meas.angle
        velocity = meas.velocity
        pos = self.position
        if not math.isfinite(angle + velocity + meas.p1 + meas.p2):
            return ControlOutput(0.0, 0.0, pos.tau_feedback, pos.tau_total, self.split.p1_d,
                                 self.split.p2_d)
        tau = pos.update(ref.angle - angle, ref.velocity - velocity, ref.acceleration, ref.jerk,
                         dt, tau_ilc, tau_ilc_rate)
        split = self.split
        split.split(tau, pos.tau_rate, self._p_mean)
        m1 = self.pressure_1.mass_flow(angle, velocity, meas.p1, split.p1_d, split.p1_d_rate, dt)
        m2 = self.pressure_2.mass_flow(angle, velocity, meas.p2, split.p2_d, split.p2_d_rate, dt)
        return ControlOutput(m1, m2, pos.tau_feedback, tau, split.p1_d, split.p2_d)
