"""The trial cycle: what one trial plays, so that every trial starts from the same state.

Iterative learning assumes that every trial starts from the same state. A joint with static
friction does not give that for free: moved back to the start on feedback alone it sticks a
little off the start angle, each time somewhere else, and an integrator carried over from the
previous trial makes the next trial differ again. A real joint cannot be teleported back either
(the plant's ``reset`` service is a simulation convenience). So the way back is part of the
trial, and it is learned like the rest:

    cycle = trajectory | return move to the start angle | hold (``return_hold``)

for a trajectory that ends elsewhere than it starts; a trajectory that ends where it starts is
its own cycle. The learned table covers the whole cycle, so as the error of the cycle
converges the joint arrives at the start angle, at rest, the same way in every trial. The
controller's state is made the same by construction: the sequencer resets it at the first
sample of every trial (the table learns what the integrator held there).

The trial's figures (e_max, e_rms) are those of the requested trajectory, the first
``tracked_samples`` samples of the cycle; the ILC learns from all of them.
"""

from __future__ import annotations

import math

import numpy as np

from pneumatic_joint_control.trajectory import Trajectory
from pneumatic_joint_control.trajectory_generators import rest_move, septic_move_time
from pneumatic_joint_description.profile import JointProfile

#: Start-angle mismatch (rad) below which two angles count as the same (no move needed).
APPROACH_TOLERANCE = 1e-3
#: Fraction of the joint's velocity/acceleration limits an approach or return move may use.
APPROACH_LIMIT_FRACTION = 0.25
#: Shortest approach or return move, s.
MIN_APPROACH_TIME = 0.5
#: Default hold at the start angle at the end of a return, s.
DEFAULT_RETURN_HOLD = 0.5


def move_time(from_angle: float, to_angle: float, profile: JointProfile) -> float:
    """How long an approach or return move from ``from_angle`` to ``to_angle`` takes, s.

    ``APPROACH_LIMIT_FRACTION`` of the joint's limits, at least ``MIN_APPROACH_TIME``; 0 when
    the angles are within ``APPROACH_TOLERANCE`` (no move).
    """
    distance = to_angle - from_angle
    if abs(distance) <= APPROACH_TOLERANCE:
        return 0.0
    lim = profile.limits
    return max(MIN_APPROACH_TIME, septic_move_time(
        distance, APPROACH_LIMIT_FRACTION * lim.max_velocity,
        APPROACH_LIMIT_FRACTION * lim.max_acceleration))


def transition(from_angle: float, to_angle: float, hold: float, profile: JointProfile,
               dt: float, name: str, common_move: float | None = None) -> tuple[Trajectory, int]:
    """A septic move from rest at ``from_angle`` to rest at ``to_angle``, then ``hold`` s.

    The move takes :func:`move_time` (none when that is 0), or ``common_move`` s when given:
    the joints of a robot move together, every joint's move as long as the slowest one's (a
    joint already at its target holds it as long). ``name`` names the trajectory, ``dt`` is
    its sample period, s.

    Returns:
        The trajectory and the number of its samples that belong to the move (0 without one).
    """
    move = move_time(from_angle, to_angle, profile) if common_move is None else common_move
    if move <= 0.0:
        return rest_move([(hold, to_angle)], [], dt, name=name), 0
    return (rest_move([(0.0, from_angle), (hold, to_angle)], move, dt, name=name),
            round(move / dt))


def hold_to(trajectory: Trajectory, samples: int,
            tracked_samples: int | None = None) -> Trajectory:
    """``trajectory`` held at rest at its end angle until it has ``samples`` samples.

    The joints of a robot share one time base: a shorter motion waits for the longest.
    ``tracked_samples`` of the result: given, or the trajectory's (the hold comes after the
    tracked part). A trajectory already ``samples`` long is returned itself, so its id does not
    change.
    """
    extra = samples - trajectory.samples
    if extra < 0:
        raise ValueError(f"{trajectory.name} has {trajectory.samples} samples, more than "
                         f"{samples}")
    if extra == 0:
        return trajectory
    arrays = [np.concatenate([trajectory.angle, np.full(extra, trajectory.end_angle)])] + [
        np.concatenate([getattr(trajectory, key), np.zeros(extra)])
        for key in ("velocity", "acceleration", "jerk")]
    return Trajectory(trajectory.name, trajectory.dt, *arrays,
                      tracked_samples=trajectory.tracked_samples if tracked_samples is None
                      else tracked_samples)


def trial_cycle(trajectory: Trajectory, profile: JointProfile,
                return_hold: float = DEFAULT_RETURN_HOLD) -> Trajectory:
    """The cycle one trial of ``trajectory`` plays (module docstring).

    Parameters:
        trajectory: The validated trajectory, starting and ending at rest.
        profile: The joint (the return move's limits).
        return_hold: Hold at the start angle after the return, s (>= 0).

    Returns:
        ``trajectory`` itself when it ends where it starts, else the cycle, whose
        ``tracked_samples`` is the trajectory's sample count.
    """
    if not (math.isfinite(return_hold) and return_hold >= 0):
        raise ValueError(f"return_hold must be >= 0 s, got {return_hold!r}")
    if abs(trajectory.end_angle - trajectory.start_angle) <= APPROACH_TOLERANCE:
        return trajectory
    back, _ = transition(trajectory.end_angle, trajectory.start_angle, return_hold, profile,
                         trajectory.dt, "return")
    # The return starts at rest at the trajectory's last sample: its own first sample repeats it.
    arrays = [np.concatenate([getattr(trajectory, key), getattr(back, key)[1:]])
              for key in ("angle", "velocity", "acceleration", "jerk")]
    return Trajectory(f"{trajectory.name}+return", trajectory.dt, *arrays,
                      tracked_samples=trajectory.samples)
