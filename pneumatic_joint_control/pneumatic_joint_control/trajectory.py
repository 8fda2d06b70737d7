"""Reference trajectories phi_d(t) with their first three derivatives, sampled at dt.

The controller needs the angle, velocity and acceleration of the reference (PI, velocity term,
feedforward J phi_dd_d) and the jerk for the pressure-rate feedforward (eq. 9 needs
pdot_d, and pdot_d follows tau_dot, which contains J phi_ddd_d). Every generator here is
therefore C³: position, velocity, acceleration and jerk are continuous, and each trajectory
starts and ends at rest, so a trial can be repeated back to back.

Moves between plateaus are septic (7th-order) polynomials
``s(u) = 35u⁴ - 84u⁵ + 70u⁶ - 20u⁷``, ``u = (t - t0)/T``, whose first three derivatives
vanish at both ends (paper Fig. 7a shows such rest-and-move profiles).

Sampling: a trajectory of duration ``T`` has ``N = round(T/dt) + 1`` samples at
``t_k = k dt``, ``k = 0..N-1``; sample ``k`` is the reference of control step ``k`` of a trial.

Presets of the RunTrajectory service (``from_request``), ``parameters`` vector:

- ``"rest_move"`` (also ``""``): empty -> ``DEFAULT_REST_MOVE``; otherwise
  ``[move_time, hold_0, angle_0, hold_1, angle_1, ...]``: one move time (s) for every move,
  then one (hold time s, angle rad) pair per plateau, at least one plateau.
- ``"sine"``: empty -> ``[0.5, 0.5, 4, 0]``; otherwise ``[amplitude, frequency, cycles]`` or
  ``[amplitude, frequency, cycles, offset]`` (rad, Hz, -, rad).
- ``"waypoints"``: the plateaus come from ``waypoint_times`` / ``waypoint_angles``;
  ``parameters`` is empty or ``[move_time]`` or ``[move_time, final_hold]`` (s).
"""

from __future__ import annotations

import hashlib
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from pneumatic_joint_control.joint_controller import Reference
from pneumatic_joint_description.profile import JointProfile

#: Fewer samples than this (10 ms at 1 kHz) is not a trial worth learning from.
MIN_SAMPLES = 10
#: Absolute cap on the samples of one trajectory: 600 s at 1 kHz. It bounds the memory of a
#: trial (four references, the recorded error and one ILC table: ~30 MB) whatever the request.
MAX_SAMPLES = 600_001
#: Largest number of plateaus, waypoints or points of one trajectory; checked before any work,
#: so that a request is refused at once instead of tying the controller up.
MAX_POINTS = 10_000
#: Speed and acceleration tolerance of the "starts and ends at rest" check, rad/s and rad/s².
REST_TOLERANCE = 1e-3

# Peak magnitudes of the septic blend's derivatives on u in [0, 1]: s', s'', s'''.
SEPTIC_PEAK_VELOCITY = 35.0 / 16.0
SEPTIC_PEAK_ACCELERATION = 7.5132
SEPTIC_PEAK_JERK = 52.5


class TrajectoryError(ValueError):
    """A trajectory request is malformed or the trajectory violates the joint's limits."""


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled reference phi_d[k] and its derivatives.

    Attributes:
        name: Human-readable name (not part of the id).
        dt: Sample period, s.
        angle: phi_d[k], rad, shape (N,).
        velocity: phi_dot_d[k], rad/s, shape (N,).
        acceleration: phi_ddot_d[k], rad/s², shape (N,).
        jerk: phi_dddot_d[k], rad/s³, shape (N,).
        tracked_samples: The first samples that are the requested motion, for a trial cycle
            (``trial_cycle``) that appends a return; None: all N.

    The arrays are copied to read-only float64 so that ``trajectory_id`` stays the id of
    what is tracked. Equality is identity; compare ``trajectory_id`` for "same motion".
    """

    name: str
    dt: float
    angle: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    tracked_samples: int | None = None
    # Python-float copies for the 1 kHz loop (indexing a list is ~10x cheaper than numpy).
    _lists: tuple = field(init=False, repr=False)
    _id: str = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.dt, (int, float)) and math.isfinite(self.dt) and self.dt > 0):
            raise TrajectoryError(f"sample period dt must be a finite number > 0, got {self.dt!r}")
        arrays = []
        for key in ("angle", "velocity", "acceleration", "jerk"):
            arr = np.array(getattr(self, key), dtype=np.float64)
            if arr.ndim != 1:
                raise TrajectoryError(f"trajectory {key} must be 1-D, got shape {arr.shape}")
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
            arrays.append(arr)
        if len({a.shape[0] for a in arrays}) != 1:
            raise TrajectoryError("trajectory angle, velocity, acceleration and jerk must have "
                                  f"the same length, got {[a.shape[0] for a in arrays]}")
        n = arrays[0].shape[0]
        tracked = self.tracked_samples
        if tracked is not None and (isinstance(tracked, bool) or not isinstance(tracked, int)
                                    or not 1 <= tracked <= n):
            raise TrajectoryError(f"tracked_samples must be an integer in 1..{n}, got "
                                  f"{tracked!r}")
        digest = hashlib.sha256(np.float64(self.dt).tobytes())
        for arr in arrays:
            digest.update(arr.tobytes())
        if tracked is not None and tracked != n:
            digest.update(np.int64(tracked).tobytes())
        object.__setattr__(self, "_id", digest.hexdigest()[:16])
        object.__setattr__(self, "_lists", tuple(a.tolist() for a in arrays))

    @property
    def samples(self) -> int:
        """Number of samples N."""
        return self.angle.shape[0]

    @property
    def tracked(self) -> int:
        """Samples of the requested motion: ``tracked_samples``, or N."""
        return self.samples if self.tracked_samples is None else self.tracked_samples

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, (N - 1) dt, s."""
        return (self.samples - 1) * self.dt

    @property
    def trajectory_id(self) -> str:
        """First 16 hex digits of the SHA-256 over dt and the four sample arrays (float64)."""
        return self._id

    @property
    def start_angle(self) -> float:
        """phi_d[0], rad."""
        return self._lists[0][0]

    @property
    def end_angle(self) -> float:
        """phi_d[N-1], rad."""
        return self._lists[0][-1]

    def reference(self, k: int) -> Reference:
        """Reference of sample ``k`` (0 <= k < N) as plain floats."""
        a, v, acc, j = self._lists
        return Reference(a[k], v[k], acc[k], j[k])


# --- building blocks -------------------------------------------------------------------
def _check_dt(dt: float) -> float:
    if not (isinstance(dt, (int, float)) and not isinstance(dt, bool)
            and math.isfinite(dt) and dt > 0):
        raise TrajectoryError(f"sample period dt must be a finite number > 0, got {dt!r}")
    return float(dt)


def _sample_times(duration: float, dt: float) -> np.ndarray:
    """t_k = k dt for k = 0..round(duration/dt); refuses before allocating a huge array."""
    count = round(duration / dt) + 1
    if count > MAX_SAMPLES:
        raise TrajectoryError(f"trajectory of {duration:.6g} s at dt = {dt:g} s has {count} "
                              f"samples, more than the cap of {MAX_SAMPLES}")
    return np.arange(count) * dt


def _finite(value: float, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TrajectoryError(f"{what} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise TrajectoryError(f"{what} must be finite, got {value}")
    return value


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
    dt = _check_dt(dt)
    if isinstance(plateaus, (str, bytes)) or len(plateaus) == 0:
        raise TrajectoryError("rest_move needs at least one (hold_time, angle) plateau")
    if len(plateaus) > MAX_POINTS:
        raise TrajectoryError(f"rest_move has {len(plateaus)} plateaus, at most {MAX_POINTS}")
    holds, angles = [], []
    for i, plateau in enumerate(plateaus):
        if len(plateau) != 2:
            raise TrajectoryError(f"plateau {i} must be a (hold_time, angle) pair, got {plateau!r}")
        hold = _finite(plateau[0], f"hold time of plateau {i}")
        if hold < 0:
            raise TrajectoryError(f"hold time of plateau {i} must be >= 0, got {hold}")
        holds.append(hold)
        angles.append(_finite(plateau[1], f"angle of plateau {i}"))
    n_moves = len(plateaus) - 1
    if isinstance(move_time, (int, float, np.floating, np.integer)):
        moves = [move_time] * n_moves
    else:
        moves = list(move_time)
        if len(moves) != n_moves:
            raise TrajectoryError(f"{len(plateaus)} plateaus need {n_moves} move times, "
                                  f"got {len(moves)}")
    moves = [_finite(m, f"move time {i}") for i, m in enumerate(moves)]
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
    # Move i writes its samples and the plateau after it, up to the next move's start: every
    # sample once, O(N + moves) however many moves there are.
    bounds = [*np.searchsorted(t, starts, side="left").tolist(), t.size]
    for i, m in enumerate(moves):
        first, end = bounds[i], bounds[i + 1]
        if first >= end:
            continue
        height = angles[i + 1] - angles[i]
        s, ds, dds, ddds = septic_blend((t[first:end] - starts[i]) / m)
        angle[first:end] = angles[i] + height * s
        velocity[first:end] = height / m * ds
        acceleration[first:end] = height / m**2 * dds
        jerk[first:end] = height / m**3 * ddds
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
    dt = _check_dt(dt)
    amplitude = _finite(amplitude, "sine amplitude")
    frequency = _finite(frequency, "sine frequency")
    cycles = _finite(cycles, "sine cycles")
    offset = _finite(offset, "sine offset")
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
    times = [_finite(x, f"waypoint time {i}") for i, x in enumerate(times)]
    angles = [_finite(x, f"waypoint angle {i}") for i, x in enumerate(angles)]
    if not times:
        raise TrajectoryError("waypoints: no waypoints given")
    if len(times) != len(angles):
        raise TrajectoryError(f"waypoints: {len(times)} times but {len(angles)} angles")
    if times[0] < 0:
        raise TrajectoryError(f"waypoints: the first time must be >= 0, got {times[0]}")
    gaps = [b - a for a, b in itertools.pairwise(times)]
    if any(g <= 0 for g in gaps):
        raise TrajectoryError(f"waypoints: times must be strictly increasing, got {times}")
    final_hold = _finite(final_hold, "waypoints final hold")
    if final_hold < 0:
        raise TrajectoryError(f"waypoints: final hold must be >= 0, got {final_hold}")
    if move_time is None:
        move_time = 0.5 * min(gaps) if gaps else 1.0
    move_time = _finite(move_time, "waypoints move time")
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


def default_rest_move(dt: float = 1e-3) -> Trajectory:
    """The default test trajectory (6.8 s) sampled at ``dt``."""
    return rest_move(DEFAULT_REST_MOVE_PLATEAUS, DEFAULT_REST_MOVE_TIMES, dt,
                     name="default_rest_move")


#: The default trajectory at 1 kHz.
DEFAULT_REST_MOVE = default_rest_move()


# --- validation and the service entry point -------------------------------------------------
def validate(traj: Trajectory, profile: JointProfile, max_duration: float) -> None:
    """Check that ``traj`` is safe and sensible for ``profile``.

    Raises:
        TrajectoryError: naming the first violation found: too few samples (< MIN_SAMPLES) or
            too many (> MAX_SAMPLES), duration over ``max_duration`` (s), non-finite values,
            |angle| over ``profile.reachable_angle``, |velocity| or |acceleration| over
            ``profile.limits``, or not starting and ending at rest.
    """
    n = traj.samples
    if n < MIN_SAMPLES:
        raise TrajectoryError(f"trajectory '{traj.name}' has {n} samples, fewer than "
                              f"{MIN_SAMPLES}")
    if n > MAX_SAMPLES:
        raise TrajectoryError(f"trajectory '{traj.name}' has {n} samples, more than the cap "
                              f"of {MAX_SAMPLES}")
    if traj.duration > max_duration + 0.5 * traj.dt:
        raise TrajectoryError(f"trajectory '{traj.name}' lasts {traj.duration:.6g} s, longer "
                              f"than the allowed {max_duration:g} s")
    for key in ("angle", "velocity", "acceleration", "jerk"):
        arr = getattr(traj, key)
        if not np.all(np.isfinite(arr)):
            k = int(np.flatnonzero(~np.isfinite(arr))[0])
            raise TrajectoryError(f"trajectory '{traj.name}': {key} is not finite at sample {k}")
    lim = profile.limits
    for key, bound, unit in (("angle", profile.reachable_angle, "rad"),
                             ("velocity", lim.max_velocity, "rad/s"),
                             ("acceleration", lim.max_acceleration, "rad/s²")):
        arr = getattr(traj, key)
        k = int(np.argmax(np.abs(arr)))
        if abs(arr[k]) > bound:
            raise TrajectoryError(
                f"trajectory '{traj.name}': |{key}| reaches {abs(arr[k]):.4g} {unit} at "
                f"t = {k * traj.dt:.3f} s, over the limit {bound:.4g} {unit} of joint "
                f"'{profile.name}'")
    for where, k in (("start", 0), ("end", n - 1)):
        if (abs(traj.velocity[k]) > REST_TOLERANCE
                or abs(traj.acceleration[k]) > REST_TOLERANCE):
            raise TrajectoryError(f"trajectory '{traj.name}' does not {where} at rest "
                                  "(a trial must be repeatable back to back)")


def _floats(values: Sequence[float], what: str) -> list[float]:
    try:
        out = [float(v) for v in values]
    except (TypeError, ValueError):
        raise TrajectoryError(f"{what} must be numbers, got {values!r}") from None
    for i, v in enumerate(out):
        if not math.isfinite(v):
            raise TrajectoryError(f"{what}[{i}] is not finite ({v})")
    return out


def from_request(preset: str, parameters: Sequence[float], waypoint_times: Sequence[float],
                 waypoint_angles: Sequence[float], profile: JointProfile, dt: float,
                 max_duration: float) -> Trajectory:
    """Build and validate the trajectory of a RunTrajectory request.

    Parameters:
        preset: ``"rest_move"`` (or ``""``), ``"sine"`` or ``"waypoints"``; see the module
            docstring for the ``parameters`` vector of each.
        parameters: Preset parameters, SI.
        waypoint_times, waypoint_angles: Plateaus of the ``waypoints`` preset (s, rad); must be
            empty for the other presets.
        profile: Joint the trajectory is for (limits).
        dt: Sample period, s.
        max_duration: Longest allowed trajectory, s.

    Raises:
        TrajectoryError: malformed request or a trajectory that fails ``validate``.
    """
    for values, what in ((parameters, "parameters"), (waypoint_times, "waypoint_times"),
                         (waypoint_angles, "waypoint_angles")):
        if len(values) > 2 * MAX_POINTS + 1:  # cheap checks first: nothing built yet
            raise TrajectoryError(f"{what} has {len(values)} values, at most "
                                  f"{2 * MAX_POINTS + 1}")
    params = _floats(parameters, "parameters")
    times = _floats(waypoint_times, "waypoint_times")
    angles = _floats(waypoint_angles, "waypoint_angles")
    preset = preset or "rest_move"
    if preset != "waypoints" and (times or angles):
        raise TrajectoryError(f"preset '{preset}' takes no waypoint_times/waypoint_angles")
    if preset == "rest_move":
        if not params:
            traj = default_rest_move(dt)
        else:
            if len(params) < 3 or len(params) % 2 == 0:
                raise TrajectoryError(
                    "rest_move parameters are [move_time, hold_0, angle_0, hold_1, angle_1, "
                    f"...] (an odd count >= 3), got {len(params)} values")
            pairs = list(zip(params[1::2], params[2::2], strict=True))
            traj = rest_move(pairs, params[0], dt)
    elif preset == "sine":
        if not params:
            params = list(DEFAULT_SINE)
        if len(params) not in (3, 4):
            raise TrajectoryError("sine parameters are [amplitude, frequency, cycles] or "
                                  f"[amplitude, frequency, cycles, offset], got {len(params)} "
                                  "values")
        offset = params[3] if len(params) == 4 else 0.0
        traj = sine(params[0], params[1], params[2], offset, dt)
    elif preset == "waypoints":
        if len(params) > 2:
            raise TrajectoryError("waypoints parameters are [], [move_time] or "
                                  f"[move_time, final_hold], got {len(params)} values")
        if not times:
            raise TrajectoryError("waypoints preset: waypoint_times is empty")
        traj = waypoints(times, angles, dt, move_time=params[0] if params else None,
                         final_hold=params[1] if len(params) == 2 else 0.5)
    else:
        raise TrajectoryError(f"unknown preset '{preset}' (known: rest_move, sine, waypoints)")
    validate(traj, profile, max_duration)
    return traj
