"""Position loop: the PI of [NH] eq. 10 plus flatness feedforward and a velocity term.

[NH] eq. 10 is a pure PI, ``tau_PI = k_p e + k_I int e dt`` with ``e = phi_d - phi``. Acting
through the (fast) pressure loop on the inertia J, it gives the loop
``J s² + k_p s + k_I`` per s: no damping term at all, so the closed loop oscillates and only the
pressure-loop lag and friction keep it stable. This module deviates from the paper on purpose
and computes

    tau_fb = J phi_dd_d + k_d (phi_d_d - phi_d) + k_p e + k_I int e dt

- ``J phi_dd_d`` is the flatness feedforward: phi is a flat output of the friction-free joint,
  so the reference alone determines the torque that moves J along it;
- ``k_d (phi_dot_d - phi_dot)`` damps the loop; with the feedforward and an ideal pressure
  loop, the error obeys ``J e''' + k_d e'' + k_p e' + k_I e = -taudot_disturbance`` and the
  three gains place three poles.

Anti-windup by clamping (conditional integration): when the total torque (this feedback plus
the ILC feedforward) exceeds the limit and the error would drive it further out, the integral
is held.

Integral deadband: errors smaller than ``integral_deadband`` are not integrated. A joint held
by static friction a hair off its reference cannot be moved by a torque below breakaway, but
the integral of that residual error ramps on for the whole plateau, trial after trial; a
learning law that learns the feedback torque (``feedback``) then learns the ramp into the
table, the plateau torque creeps towards static friction, and a trial dozens of trials later
breaks loose early. The deadband (far below the friction error it is there to remove) stops
the ramp; the classic stiction remedy of positioning drives.

The module also returns taudot, which the pressure loop needs as feedforward ([NH] eq. 9 via the
split). It is analytic, nothing noisy is differentiated:

    taudot = J phi_ddd_d + k_p (phi_dot_d - phi_dot) + k_I e + taudot_offset   (0 if saturated)

The rate of the velocity term, ``k_d (phi_dd_d - phi_dd)``, is left out, i.e. taken as 0 (good
tracking: e'' ~ 0); the pressure feedback follows that part with its time constant 1/k_i.
Why not the model estimate ``phi_dd ~ V_spec (p_1 - p_2)/J``: it ignores friction (Remark
2.1), so during motion it lags the pressures behind the friction torque. A differentiated
velocity would be noisy. The price is a design rule: the damping loop's crossover ``k_d/J``
must stay well below the pressure loop's ``k_i`` (docs/design.md, "Control and learning").
"""

from __future__ import annotations

import math


class PositionController:
    """PI ([NH] eq. 10) + velocity term + J phi_dd_d, with an explicit integral state.

    Parameters:
        kp: N m/rad.
        ki: N m/(rad s).
        kd: N m s/rad.
        inertia: Nominal J, kg m².
        torque_limit: Symmetric limit of the total torque, N m (> 0).
        integral_deadband: |e| below which the error is not integrated, rad (>= 0).

    After ``update`` the attributes hold ``tau_feedback`` (N m, the PI and velocity terms:
    without J phi_dd_d and the offset, unsaturated), ``tau_total`` (N m, saturated),
    and ``tau_rate`` (N m/s, 0 while saturated). ``integral`` (rad s) is the state.
    """

    __slots__ = ("inertia", "integral", "integral_deadband", "kd", "ki", "kp", "tau_feedback",
                 "tau_rate", "tau_total", "torque_limit")

    def __init__(self, kp: float, ki: float, kd: float, inertia: float,
                 torque_limit: float, integral_deadband: float = 0.0) -> None:
        for key, value in (("kp", kp), ("ki", ki), ("kd", kd),
                           ("integral_deadband", integral_deadband)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{key} must be finite and >= 0, got {value!r}")
        if not (math.isfinite(torque_limit) and torque_limit > 0):
            raise ValueError(f"torque_limit must be > 0, got {torque_limit!r}")
        self.kp = float(kp)
        self.ki = float(ki)
        self.kd = float(kd)
        self.inertia = float(inertia)
        self.torque_limit = float(torque_limit)
        self.integral_deadband = float(integral_deadband)
        self.reset()

    def reset(self, integral: float = 0.0) -> None:
        """Set the integral state (rad s) and clear the outputs."""
        self.integral = integral
        self.tau_feedback = 0.0
        self.tau_total = 0.0
        self.tau_rate = 0.0

    def update(self, error: float, velocity_error: float, acceleration_ref: float,
               jerk_ref: float, dt: float, torque_offset: float = 0.0,
               torque_offset_rate: float = 0.0) -> float:
        """One sample of the position loop.

        Parameters:
            error: e = phi_d - phi, rad.
            velocity_error: phi_dot_d - phi_dot, rad/s.
            acceleration_ref: phi_dd_d, rad/s².
            jerk_ref: phi_ddd_d, rad/s³ (only enters taudot).
            dt: Sample period, s.
            torque_offset: Feedforward added before saturation (tau_ILC), N m.
            torque_offset_rate: Its rate, N m/s.

        Returns:
            The saturated total torque, N m.
        """
        ki = self.ki
        integrating = abs(error) >= self.integral_deadband
        integral = self.integral + error * dt if integrating else self.integral
        base = self.inertia * acceleration_ref + self.kd * velocity_error + self.kp * error
        fb = base + ki * integral
        total = fb + torque_offset
        limit = self.torque_limit
        if integrating and ((total > limit and error > 0.0) or (total < -limit and error < 0.0)):
            # The integral would wind further into the saturation: hold it.
            integral = self.integral
            fb = base + ki * integral
            total = fb + torque_offset
            integrating = False
        self.integral = integral
        # What the feedback had to add to the model feedforward: the signal the ILC's
        # feedback-error law learns from.
        self.tau_feedback = fb - self.inertia * acceleration_ref
        if total > limit or total < -limit:
            self.tau_total = math.copysign(limit, total)
            self.tau_rate = 0.0
        else:
            rate = self.inertia * jerk_ref + self.kp * velocity_error + torque_offset_rate
            if integrating:
                rate += ki * error
            self.tau_total = total
            self.tau_rate = rate
        return self.tau_total
