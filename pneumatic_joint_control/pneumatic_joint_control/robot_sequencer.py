"""A robot's trials: one :class:`TrialSequencer` per joint, all on one time base.

Every joint of a robot runs its own trajectory with its own controller and its own tables,
but a trial is one trial of the whole robot: it starts and ends at the same step for every
joint. So the joints' trial cycles are held at their ends to the longest cycle, and the
approach moves of all joints take as long as the slowest (a joint at its start already holds
it). From there on the joints' sequencers change phase at the same steps, and this class
keeps them together: one step takes every joint's measurement and gives every joint's
command; a lockstep node waits for the tables of all joints; the result of a trial is the
results of all joints.

For a robot of one joint the common time base is the joint's own: its cycle is its own, its
approach takes its own time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from pneumatic_joint_control.joint_controller import Measurement
from pneumatic_joint_control.robot_trajectory import RobotTrajectory
from pneumatic_joint_control.sequencer import (
    Phase,
    TrialResultData,
    TrialSampleData,
    TrialSequencer,
)
from pneumatic_joint_control.trial_cycle import move_time, trial_cycle


@dataclass(frozen=True, slots=True)
class RobotStepOutput:
    """One robot step: per joint (robot order) the valve flows (kg/s) and what to publish.

    ``samples`` and ``results`` are per joint or None (no trial sample, no trial end in this
    step); ``caught_up`` is per caught-up sample the joints' samples (realtime).
    """

    flows: tuple[tuple[float, float], ...]
    samples: tuple[TrialSampleData, ...] | None
    results: tuple[TrialResultData, ...] | None
    caught_up: tuple[tuple[TrialSampleData, ...], ...] = ()


class RobotSequencer:
    """Runs trials of one robot trajectory, a :class:`TrialSequencer` per joint.

    Args:
        sequencers: One per joint, in the robot's joint order, all at one ``dt``.
    """

    def __init__(self, sequencers: Sequence[TrialSequencer]) -> None:
        if not sequencers:
            raise ValueError("a robot has at least one joint")
        if len({s.dt for s in sequencers}) != 1:
            raise ValueError("the joints' sequencers must run at one sample period")
        self.joints = tuple(sequencers)
        self.dt = self.joints[0].dt
        self._trajectory: RobotTrajectory | None = None

    # --- the run, as the first joint's (the joints move in step) ----------------------------
    @property
    def phase(self) -> Phase:
        return self.joints[0].phase

    @property
    def trial(self) -> int:
        return self.joints[0].trial

    @property
    def repetitions(self) -> int:
        return self.joints[0].repetitions

    @property
    def learning(self) -> bool:
        return self.joints[0].learning

    @property
    def trajectory(self) -> RobotTrajectory | None:
        """The joints' trial cycles of the current (or last) run, on the common time base.

        Its id is the robot's tables' key; joint i's cycle's id is joint i's table's key.
        """
        return self._trajectory

    def start(self, trajectory: RobotTrajectory, repetitions: int, learning: bool,
              current_angles: Sequence[float]) -> None:
        """Begin a run: joint i plays the trial cycle of ``trajectory.joints[i]``.

        Args:
            trajectory: Per joint validated trajectories sampled at ``dt``, one time base.
            repetitions: Trials, >= 1.
            learning: Apply offered tables.
            current_angles: The joints' measured angles now, rad.
        """
        trajectories = trajectory.joints
        if len(trajectories) != len(self.joints) or len(current_angles) != len(self.joints):
            raise ValueError(f"{len(trajectories)} trajectories and {len(current_angles)} "
                             f"angles for a robot of {len(self.joints)} joints")
        cycles = [trial_cycle(t, s.controller.profile, s.return_hold)
                  for t, s in zip(trajectories, self.joints, strict=True)]
        samples = max(cycle.samples for cycle in cycles)
        approach = max(move_time(angle, t.start_angle, s.controller.profile)
                       for angle, t, s in zip(current_angles, trajectories, self.joints,
                                              strict=True))
        for s, t, angle in zip(self.joints, trajectories, current_angles, strict=True):
            s.start(t, repetitions, learning, angle, cycle_samples=samples,
                    approach_move=approach)
        self._trajectory = RobotTrajectory(trajectory.name, trajectory.joint_names,
                                           tuple(s.trajectory for s in self.joints))

    def stop(self, reason: str = "stopped") -> tuple[TrialResultData, ...] | None:
        """End the run now (zero flow from the next step); the cut trial's results or None."""
        results = [s.stop(reason) for s in self.joints]
        return None if results[0] is None else tuple(results)

    def abort(self, reason: str) -> tuple[TrialResultData, ...] | None:
        """Like ``stop``, for a watchdog or a fault."""
        return self.stop(reason)

    # --- tables -----------------------------------------------------------------------------
    def offer_table(self, trajectory_id: str, trial: int, torques) -> str | None:
        """Offer joint i the table ``torques[i]`` of ``trial`` of the robot's trajectory.

        Args:
            trajectory_id: The robot trajectory the tables were learned on (``trajectory``).
            trial: The trial they are computed for.
            torques: tau_ILC[i][k], N m, one row per joint.

        Returns:
            None if every joint took its table, else the first refusal, with the joint's name;
            then no joint takes its table (as one joint's table is taken whole or not at all).
        """
        traj = self._trajectory
        if traj is None:
            return "no run in progress"
        if trajectory_id != traj.trajectory_id:
            return (f"tables are for trajectory {trajectory_id!r}, the run tracks "
                    f"{traj.trajectory_id!r}")
        if len(torques) != len(self.joints):
            return f"{len(torques)} tables for a robot of {len(self.joints)} joints"
        for name, s, cycle, torque in zip(traj.joint_names, self.joints, traj.joints, torques,
                                          strict=True):
            problem = s.table_problem(cycle.trajectory_id, trial, torque)
            if problem is not None:
                return f"joint {name}: {problem}"
        for s, torque in zip(self.joints, torques, strict=True):
            s.store_table(trial, torque)
        return None

    def waiting_for_table(self) -> bool:
        """True while any joint's next trial waits for its table."""
        return any(s.waiting_for_table() for s in self.joints)

    def proceed_without_table(self) -> None:
        """Start the next trial without waiting, on every joint."""
        for s in self.joints:
            s.proceed_without_table()

    # --- the step ---------------------------------------------------------------------------
    def step(self, measurements: Sequence[Measurement], dt: float | None = None,
             now: float | None = None) -> RobotStepOutput:
        """One control step of every joint (``TrialSequencer.step``'s ``dt`` and ``now``)."""
        # A joint that has its table would start its trial while another waits for its
        # own: the joints wait for the last table together (realtime; lockstep does not step
        # then).
        hold = self.waiting_for_table()
        outs = [s.step(m, dt=dt, now=now, hold=hold)
                for s, m in zip(self.joints, measurements, strict=True)]
        first = outs[0]
        return RobotStepOutput(
            tuple((o.mass_flow_1, o.mass_flow_2) for o in outs),
            None if first.sample is None else tuple(o.sample for o in outs),
            None if first.result is None else tuple(o.result for o in outs),
            tuple(zip(*(o.caught_up for o in outs), strict=True)) if first.caught_up else ())
