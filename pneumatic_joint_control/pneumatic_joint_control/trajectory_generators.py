"""Generators of C³ trajectories: rest-and-move, sine, waypoints, and splines through points.

Every generator here is C³ (position, velocity, acceleration and jerk continuous) and starts
and ends at rest, as the controller's pressure-rate feedforward and back-to-back trials need
(``trajectory``).

Moves between plateaus are septic (7th-order) polynomials
``s(u) = 35u⁴ - 84u⁵ + 70u⁶ - 20u⁷``, ``u = (t - t0)/T``, whose first three derivatives
vanish at both ends (paper Fig. 7a shows such rest-and-move profiles).

The points of a ``trajectory_msgs/JointTrajectory`` (positions at ``time_from_start``,
optionally velocities) are joined by C³ septic Hermite segments (acceleration and jerk zero
at every point, ``from_joint_trajectory``). Where velocities are not given, an interior point
gets the mean of the slopes on either side, or 0 where they differ in sign (the joint stops
there); the first and last points are at rest.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from pneumatic_joint_control.trajectory import (
    MAX_POINTS,
    Trajectory,
    TrajectoryError,
    check_dt,
    check_extent,
    finite_number,
)

# Peak magnitudes of the septic blend's derivatives on u in [0, 1]: s', s'', s'''.
SEPTIC_PEAK_VELOCITY = 35.0 / 16.0
SEPTIC_PEAK_ACCELERATION = 7.5132
SEPTIC_PEAK_JERK = 52.5


# --- building blocks -------------------------------------------------------------------
def _sample_times(duration: float, dt: float) -> np.ndarray:
    """t_k = k dt for k = 0..round(duration/dt); refuses before allocating a huge array."""
    check_extent(duration, dt, math.inf, "trajectory")
    return np.arange(round(duration / dt) + 1) * dt


def septic_blend(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The C³ blend s(u) = 35u⁴ - 84u⁵ + 70u⁶ - 20u⁷ and its first three derivatives.

    Parameters:
        u: Normalised time, clipped to [0, 1], any shape.

    Returns:
        (s, s', s'', s''') with respect to u, same shape as ``u``.
    """
    u = np.clip(u, 0.0, 1.0)
    w = 1.0 - u
    s = u**4 * (35.0 - 84.0 * u + 70.0 * u**2 - 20.0 * u**3)
    ds = 140.0 * u**3 * w**3
    dds = 420.0 * u**2 * w**2 * (1.0 - 2.0 * u)
    ddds = 840.0 * u * w * (1.0 - 5.0 * u + 5.0 * u**2)
    return s, ds, dds, ddds


def septic_move_time(distance: float, max_velocity: float, max_acceleration: float) -> float:
    """Shortest septic move over ``distance`` (rad) within the velocity/acceleration bounds, s."""
    d = abs(distance)
    return max(SEPTIC_PEAK_VELOCITY * d / max_velocity,
               math.sqrt(SEPTIC_PEAK_ACCELERATION * d / max_acceleration))


# --- generators ------------------------------------------------------------------------
def rest_move(plateaus: Sequence[tuple[float, float]], move_time: Sequence[float] | float,
              dt: float, name: str = "rest_move") -> Trajectory:
    """Plateaus joined by septic moves (paper Fig. 7a).

    Parameters:
        plateaus: ``[(hold_time, angle), ...]``, s and rad, at least one. The trajectory holds
            ``angle_0`` for ``hold_0``, moves to ``angle_1`` in ``move_time[0]``, holds it for
            ``hold_1``, and so on; hold times may be 0 (two moves back to back stay C³).
        move_time: Duration of each of the ``len(plateaus) - 1`` moves, s (> 0), or one value
            for all.
        dt: Sample period, s.
        name: Name of the trajectory.

    Returns:
        The sampled trajectory, duration ``sum(holds) + sum(moves)``.
    """
    dt = check_dt(dt)
    if isinstance(plateaus, (str, bytes)) or len(plateaus) == 0:
        raise TrajectoryError("rest_move needs at least one (hold_time, angle) plateau")
    if len(plateaus) > MAX_POINTS:
        raise TrajectoryError(f"rest_move has {len(plateaus)} plateaus, at most {MAX_POINTS}")
    holds, angles = [], []
    for i, plateau in enumerate(plateaus):
        if len(plateau) != 2:
            raise TrajectoryError(f"plateau {i} must be a (hold_time, angle) pair, got {plateau!r}")
        hold = finite_number(plateau[0], f"hold time of plateau {i}")
        if hold < 0:
            raise TrajectoryError(f"hold time of plateau {i} must be >= 0, got {hold}")
        holds.append(hold)
        angles.append(finite_number(plateau[1], f"angle of plateau {i}"))
    n_moves = len(plateaus) - 1
    if isinstance(move_time, (int, float, np.floating, np.integer)):
        moves = [move_time] * n_moves
    else:
        moves = list(move_time)
        if len(moves) != n_moves:
            raise TrajectoryError(f"{len(plateaus)} plateaus need {n_moves} move times, "
                                  f"got {len(moves)}")
    moves = [finite_number(m, f"move time {i}") for i, m in enumerate(moves)]
    for i, m in enumerate(moves):
        if m <= 0:
            raise TrajectoryError(f"move time {i} must be > 0, got {m}")
    duration = sum(holds) + sum(moves)
    t = _sample_times(duration, dt)
    angle = np.full_like(t, angles[0])
    velocity = np.zeros_like(t)
    acceleration = np.zeros_like(t)
    jerk = np.zeros_like(t)
    starts, t0 = [], holds[0]
    for i, m in enumerate(moves):
        starts.append(t0)
        t0 += m + holds[i + 1]
    if moves:
        # Sample k belongs to the last move that starts at or before t_k (with the plateau
        # after it): one vectorised pass, O(N + moves) however many moves there are.
        move = np.searchsorted(np.array(starts), t, side="right") - 1
        k = np.flatnonzero(move >= 0)
        move = move[k]
        heights = [b - a for a, b in itertools.pairwise(angles)]
        per_move = [np.array(values) for values in (
            starts, moves, angles[:-1], heights,
            [h / m for h, m in zip(heights, moves, strict=True)],
            [h / m**2 for h, m in zip(heights, moves, strict=True)],
            [h / m**3 for h, m in zip(heights, moves, strict=True)])]
        start, span, base, height, dv, da, dj = (values[move] for values in per_move)
        s, ds, dds, ddds = septic_blend((t[k] - start) / span)
        angle[k] = base + height * s
        velocity[k] = dv * ds
        acceleration[k] = da * dds
        jerk[k] = dj * ddds
    return Trajectory(name, dt, angle, velocity, acceleration, jerk)


def sine(amplitude: float, frequency: float, cycles: float, offset: float, dt: float,
         name: str = "sine") -> Trajectory:
    """``offset + amplitude w(t) sin(2 pi f t)`` with a C³ fade ``w`` in and out.

    ``w`` rises from 0 to 1 over the first period with the septic blend and falls back over
    the last (over half the duration when ``cycles < 2``), so the sine starts and ends at
    rest at ``offset`` with continuous acceleration and jerk.

    Parameters:
        amplitude: rad.
        frequency: Hz, > 0.
        cycles: Number of periods, > 0 (need not be an integer).
        offset: Centre angle, rad.
        dt: Sample period, s.
        name: Name of the trajectory.
    """
    dt = check_dt(dt)
    amplitude = finite_number(amplitude, "sine amplitude")
    frequency = finite_number(frequency, "sine frequency")
    cycles = finite_number(cycles, "sine cycles")
    offset = finite_number(offset, "sine offset")
    if frequency <= 0 or cycles <= 0:
        raise TrajectoryError(f"sine frequency and cycles must be > 0, got {frequency}, {cycles}")
    duration = cycles / frequency
    fade = min(1.0 / frequency, duration / 2.0)
    t = _sample_times(duration, dt)
    w, dw, ddw, dddw = (np.ones_like(t), np.zeros_like(t), np.zeros_like(t), np.zeros_like(t))
    for u, sign, mask in (((t / fade), 1.0, t < fade),
                          (((duration - t) / fade), -1.0, t > duration - fade)):
        s, ds, dds, ddds = septic_blend(u)
        # d/dt of s((T - t)/fade) flips the sign of the odd derivatives.
        w[mask] *= s[mask]
        dw[mask] = sign * ds[mask] / fade
        ddw[mask] = dds[mask] / fade**2
        dddw[mask] = sign * ddds[mask] / fade**3
    om = 2.0 * math.pi * frequency
    sn, cs = np.sin(om * t), np.cos(om * t)
    angle = offset + amplitude * w * sn
    velocity = amplitude * (dw * sn + om * w * cs)
    acceleration = amplitude * (ddw * sn + 2 * om * dw * cs - om**2 * w * sn)
    jerk = amplitude * (dddw * sn + 3 * om * ddw * cs - 3 * om**2 * dw * sn - om**3 * w * cs)
    return Trajectory(name, dt, angle, velocity, acceleration, jerk)


def waypoints(times: Sequence[float], angles: Sequence[float], dt: float,
              move_time: float | None = None, final_hold: float = 0.5,
              name: str = "waypoints") -> Trajectory:
    """Plateaus given by arrival times: the joint is at ``angles[i]`` from ``times[i]`` on.

    The trajectory starts at rest at ``angles[0]`` at t = 0 (``times[0] >= 0``), each move to
    ``angles[i+1]`` takes ``move_time`` and ends at ``times[i+1]``, and the last plateau is
    held for ``final_hold``.

    Parameters:
        times: Plateau arrival times, s, strictly increasing, shape (M,), M >= 1.
        angles: Plateau angles, rad, shape (M,).
        dt: Sample period, s.
        move_time: Duration of every move, s; default half the shortest interval between
            waypoints. Must fit into every interval.
        final_hold: Hold of the last plateau, s (>= 0).
        name: Name of the trajectory.
    """
    times = [finite_number(x, f"waypoint time {i}") for i, x in enumerate(times)]
    angles = [finite_number(x, f"waypoint angle {i}") for i, x in enumerate(angles)]
    if not times:
        raise TrajectoryError("waypoints: no waypoints given")
    if len(times) != len(angles):
        raise TrajectoryError(f"waypoints: {len(times)} times but {len(angles)} angles")
    if times[0] < 0:
        raise TrajectoryError(f"waypoints: the first time must be >= 0, got {times[0]}")
    gaps = [b - a for a, b in itertools.pairwise(times)]
    if any(g <= 0 for g in gaps):
        raise TrajectoryError(f"waypoints: times must be strictly increasing, got {times}")
    final_hold = finite_number(final_hold, "waypoints final hold")
    if final_hold < 0:
        raise TrajectoryError(f"waypoints: final hold must be >= 0, got {final_hold}")
    if move_time is None:
        move_time = 0.5 * min(gaps) if gaps else 1.0
    move_time = finite_number(move_time, "waypoints move time")
    if move_time <= 0:
        raise TrajectoryError(f"waypoints: move time must be > 0, got {move_time}")
    if gaps and move_time > min(gaps) + 1e-12:
        raise TrajectoryError(f"waypoints: move time {move_time} s does not fit into the "
                              f"shortest interval between waypoints ({min(gaps)} s)")
    if gaps:
        holds = [times[0] + gaps[0] - move_time] + [g - move_time for g in gaps[1:]]
        holds.append(final_hold)
    else:
        holds = [times[0] + final_hold]
    plateaus = [(max(h, 0.0), a) for h, a in zip(holds, angles, strict=True)]
    return rest_move(plateaus, move_time, dt, name=name)


# --- points of a JointTrajectory -------------------------------------------------------
def _septic_hermite_basis() -> np.ndarray:
    """Coefficients of the septic Hermite basis on u in [0, 1], shape (4, 8).

    The septic has p(0), p'(0), p(1), p'(1) given and p'', p''' zero at both ends. Rows for p0, v0
    (scaled by T), p1, v1 (scaled by T); columns for the powers u^0..u^7.
    """
    rows = []
    for u in (0.0, 1.0):
        for order in range(4):
            row = np.zeros(8)
            for n in range(order, 8):
                row[n] = math.perm(n, order) * u ** (n - order)
            rows.append(row)
    system = np.array(rows)  # conditions: p, p', p'', p''' at u = 0, then at u = 1
    rhs = np.zeros((8, 4))
    rhs[0, 0], rhs[1, 1], rhs[4, 2], rhs[5, 3] = 1.0, 1.0, 1.0, 1.0
    return np.linalg.solve(system, rhs).T


_HERMITE = _septic_hermite_basis()


def from_joint_trajectory(times: Sequence[float], positions: Sequence[float],
                          velocities: Sequence[float] | None, dt: float,
                          name: str = "joint_trajectory") -> Trajectory:
    """A C³ trajectory through the points of a ``JointTrajectory`` (module docstring).

    Parameters:
        times: ``time_from_start`` of each point, s, strictly increasing; the first >= 0 (the
            joint holds the first position until then).
        positions: Angle at each point, rad.
        velocities: Velocity at each point, rad/s, or None (estimated).
        dt: Sample period, s.
        name: Name of the trajectory.

    Raises:
        TrajectoryError: too few or too many points, lengths that differ, times not
            increasing, a non-finite value.
    """
    n = len(times)
    if n < 2:
        raise TrajectoryError(f"a joint trajectory needs at least 2 points, got {n}")
    if n > MAX_POINTS:
        raise TrajectoryError(f"a joint trajectory may have at most {MAX_POINTS} points, got {n}")
    if len(positions) != n or (velocities is not None and len(velocities) != n):
        raise TrajectoryError("every point needs one position (and one velocity, if any)")
    t = np.array([finite_number(x, f"point {i} time_from_start") for i, x in enumerate(times)])
    p = np.array([finite_number(x, f"point {i} position") for i, x in enumerate(positions)])
    if t[0] < 0 or np.any(np.diff(t) <= 0):
        raise TrajectoryError("time_from_start must start at >= 0 and increase strictly")
    tk = _sample_times(t[-1], check_dt(dt))
    samples = tk.size
    slopes = np.diff(p) / np.diff(t)
    if velocities is None:
        v = np.zeros(n)
        inner = np.where(slopes[:-1] * slopes[1:] > 0, 0.5 * (slopes[:-1] + slopes[1:]), 0.0)
        v[1:-1] = inner
    else:
        v = np.array([finite_number(x, f"point {i} velocity") for i, x in enumerate(velocities)])
    out = [np.full(samples, p[0]), np.zeros(samples), np.zeros(samples), np.zeros(samples)]
    # Each segment's septic and its derivatives' coefficients (np.polynomial's arithmetic),
    # then every moving sample evaluated at once by Horner's rule: O(points + samples).
    spans = np.diff(t)
    coeffs = [np.array([_HERMITE.T @ np.array([p[i], v[i] * span, p[i + 1], v[i + 1] * span])
                        for i, span in enumerate(spans)])]
    for _ in range(3):
        coeffs.append(coeffs[-1][:, 1:] * np.arange(1, coeffs[-1].shape[1]))
    k = np.flatnonzero(tk >= t[0])
    segment = np.clip(np.searchsorted(t, tk[k], side="right") - 1, 0, n - 2)
    u = (tk[k] - t[segment]) / spans[segment]
    for order, c in enumerate(coeffs):
        value = c[segment, -1] + u * 0
        for j in range(2, c.shape[1] + 1):
            value = c[segment, -j] + value * u
        if order:
            value = value / np.array([span ** order for span in spans])[segment]
        out[order][k] = value
    return Trajectory(name, dt, *out)


# --- the default test trajectory ---------------------------------------------------------
#: Plateaus of DEFAULT_REST_MOVE: (hold s, angle rad). Start at rest at 0, up to +75°, down
#: to -45°, back to 0: fast moves (up to ~3.8 rad/s) and long holds, where static friction
#: shows, like paper Fig. 7a.
DEFAULT_REST_MOVE_PLATEAUS = ((0.5, 0.0), (1.0, math.radians(75.0)),
                              (1.0, math.radians(-45.0)), (1.5, 0.0))
#: Move times of DEFAULT_REST_MOVE, s.
DEFAULT_REST_MOVE_TIMES = (0.8, 1.2, 0.8)
#: Default parameters of the sine preset: amplitude rad, frequency Hz, cycles, offset rad.
DEFAULT_SINE = (0.5, 0.5, 4.0, 0.0)


def default_rest_move(dt: float = 1e-3, name: str = "default_rest_move") -> Trajectory:
    """The default test trajectory (6.8 s) sampled at ``dt``, named ``name``."""
    return rest_move(DEFAULT_REST_MOVE_PLATEAUS, DEFAULT_REST_MOVE_TIMES, dt, name=name)


#: The default trajectory at 1 kHz.
DEFAULT_REST_MOVE = default_rest_move()
