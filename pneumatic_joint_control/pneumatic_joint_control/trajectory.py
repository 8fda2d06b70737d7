"""Reference trajectories phi_d(t) with their first three derivatives, sampled at dt.

The controller needs the angle, velocity and acceleration of the reference (PI, velocity term,
feedforward J phi_dd_d) and the jerk for the pressure-rate feedforward ([NH] eq. 9 needs
pdot_d, and pdot_d follows tau_dot, which contains J phi_ddd_d). A ``Trajectory`` therefore
carries all four; the generators (``trajectory_generators``) make them C³, and ``validate``
checks that a trajectory starts and ends at rest, so a trial can be repeated back to back,
and stays within the joint's limits.

Sampling: a trajectory of duration ``T`` has ``N = round(T/dt) + 1`` samples at
``t_k = k dt``, ``k = 0..N-1``; sample ``k`` is the reference of control step ``k`` of a trial.
"""

from __future__ import annotations

import hashlib
import math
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
#: so that a request is refused at once instead of tying the controller up. The generators
#: cost O(points + samples): the largest trajectory builds in well under a second.
MAX_POINTS = 10_000
#: Speed and acceleration tolerance of the "starts and ends at rest" check, rad/s and rad/s².
REST_TOLERANCE = 1e-3


class TrajectoryError(ValueError):
    """A trajectory request is malformed or the trajectory violates the joint's limits."""


def check_dt(dt: float) -> float:
    """``dt`` as a float: a sample period must be a finite number > 0, s."""
    if not (isinstance(dt, (int, float)) and not isinstance(dt, bool)
            and math.isfinite(dt) and dt > 0):
        raise TrajectoryError(f"sample period dt must be a finite number > 0, got {dt!r}")
    return float(dt)


def finite_number(value, what: str) -> float:
    """``value`` as a float: a finite number (not a bool); ``what`` names it in the error."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TrajectoryError(f"{what} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise TrajectoryError(f"{what} must be finite, got {value}")
    return value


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
        check_dt(self.dt)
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


def check_extent(duration: float, dt: float, max_duration: float, what: str) -> None:
    """Refuse a trajectory of ``duration`` s at ``dt`` before it is built.

    Raises:
        TrajectoryError: it would last longer than ``max_duration`` (s) or have more than
            ``MAX_SAMPLES`` samples; ``what`` names it.
    """
    if duration > max_duration + 0.5 * dt:
        raise TrajectoryError(f"{what} lasts {duration:.6g} s, longer than the allowed "
                              f"{max_duration:g} s")
    if round(duration / dt) + 1 > MAX_SAMPLES:
        raise TrajectoryError(f"{what} of {duration:.6g} s at dt = {dt:g} s has more than the "
                              f"cap of {MAX_SAMPLES} samples")


def validate(traj: Trajectory, profile: JointProfile, max_duration: float) -> None:
    """Check that ``traj`` is safe and sensible for ``profile``.

    Args:
        traj: The trajectory.
        profile: Joint it is for (reachable angle, velocity and acceleration limits).
        max_duration: Longest allowed duration, s.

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
    check_extent(traj.duration, traj.dt, max_duration, f"trajectory '{traj.name}'")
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
