"""Trial sequencer: runs a trajectory trial after trial and applies the learned tables.

The controller node and the offline (ROS-free) experiment both drive the joint through this
class, so both produce the same numbers for the same plant.

A run (``start``) is::

    [approach] rest | trial 1 | rest | trial 2 | ... | trial R | done

- approach: a septic move from where the joint is to the trajectory's start angle, at a
  quarter of the joint's velocity/acceleration limits (at least ``MIN_APPROACH_TIME``), only
  when the two differ by more than ``APPROACH_TOLERANCE`` (``trial_cycle``).
- rest: ``rest_time`` holding the start angle, so every trial starts from rest; after a
  trial the feedforward holds the last value of its table (the torque the cycle's end
  learned), so it does not jump while the joint rests.
- trial: sample k = 0..N-1 of the trial cycle per step (the trajectory, and for one that ends
  elsewhere than it starts the learned way back to the start: ``trial_cycle``), plus
  tau_ILC[k] of the table in use. The controller's state is reset at k = 0, so every trial
  starts with the same controller state. Each step emits a ``TrialSampleData``; the last one
  also the ``TrialResultData``, with the start-state error of the trial (angle error and
  velocity at k = 0).
- done (after the last trial): the controller keeps holding the final reference, so the joint
  stays where the run left it, under load too, until the next start.
- idle (before a run, after ``stop`` / ``abort``): zero valve flow. Both valves closed seal the
  chambers, the safe state of the valves.

``phase`` (a ``Phase``) is the phase of the step executed last: it turns ``TRIAL`` in the step
that plays k = 0 (the table is chosen there, so a table may still arrive until then) and
leaves it in the step that plays k = N-1. Transitions (approach, rest) advance one sample per
step (in realtime too; their length does not matter); trials either so too (lockstep), or by
the measured trial time (realtime, ``now`` or ``trial_time``).

Tables (learning runs only): ``offer_table`` stores a table for (trajectory id, trial). When
trial j starts it uses the table offered for exactly j ("matched"), else the valid table with
the highest trial number below j ("previous"), else none. Tables belong to one run: ``start``
forgets them (a table persisted by the ILC must be offered again, e.g. for trial 1, before
trial 1 starts). ``waiting_for_table`` lets a lockstep node hold the plant until the ILC has
delivered the table of the next trial.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from pneumatic_joint_control.joint_controller import JointController, Measurement, Reference
from pneumatic_joint_control.trajectory import Trajectory
from pneumatic_joint_control.trial_cycle import (
    DEFAULT_RETURN_HOLD,
    hold_to,
    transition,
    trial_cycle,
)

# A trial with more of its samples played late (caught up) than this is not complete: under a
# load burst the trial is not the repeating one the next should learn from.
CATCH_UP_BUDGET = 0.01
#: Which table a trial ran on (TrialResult.table_source; its constants are these strings): none,
#: the one offered for exactly this trial, or the latest older one of the run.
TABLE_NONE, TABLE_MATCHED, TABLE_PREVIOUS = "none", "matched", "previous"


class Phase(Enum):
    """The phase of a run; the values are the phase names of the module docstring."""

    IDLE = "idle"
    APPROACH = "approach"
    REST = "rest"
    TRIAL = "trial"
    DONE = "done"

    @property
    def running(self) -> bool:
        """A run is in progress: approach, rest or trial (not idle, not done)."""
        return self in (Phase.APPROACH, Phase.REST, Phase.TRIAL)


@dataclass(frozen=True, slots=True)
class TrialSampleData:
    """One sample of a running trial (of a TrialSample message, a chunk of them).

    Attributes:
        trial: Trial number within the run, 1-based.
        k: Sample index, 0..N-1.
        trajectory_id: Id of the tracked trajectory.
        reference: phi_d[k], rad.
        angle: Measured phi[k], rad.
        error: e[k] = phi_d[k] - phi[k], rad.
        feedforward_torque: tau_ILC[k] applied, N m.
        feedback_torque: PI + velocity term (without J phi_dd_d), N m.
    """

    trial: int
    k: int
    trajectory_id: str
    reference: float
    angle: float
    error: float
    feedforward_torque: float
    feedback_torque: float


@dataclass(frozen=True, slots=True)
class TrialResultData:
    """Summary of a finished or interrupted trial (message TrialResult).

    Attributes:
        trial: Trial number, 1-based.
        trajectory_id: Id of the tracked trajectory.
        samples: Samples run in this trial.
        expected_samples: N of the trial cycle.
        complete: All N samples ran, in order, none skipped, no stop or abort.
        abort_reason: Why not complete; "" when complete.
        e_max: max |e| over the samples run of the requested trajectory (the cycle's first
            ``tracked_samples``), rad.
        e_rms: RMS of e over the same samples, rad.
        table_trial: Trial of the table applied; 0 = none.
        table_source: "none", "matched" or "previous".
        caught_up: Samples played late (realtime): passed by a step that came more than one
            sample after the one before (plant states lost in a stall) and run in it, with its
            measurement, instead of being skipped (see ``TrialSequencer``).
        start_angle_error: phi_d[0] - phi[0] of the trial, rad: how far from the start angle
            it started.
        start_velocity: phi_dot[0], rad/s: how far from rest it started.
    """

    trial: int
    trajectory_id: str
    samples: int
    expected_samples: int
    complete: bool
    abort_reason: str
    e_max: float
    e_rms: float
    table_trial: int
    table_source: str
    caught_up: int = 0
    start_angle_error: float = 0.0
    start_velocity: float = 0.0


@dataclass(frozen=True, slots=True)
class StepOutput:
    """Result of one sequencer step: valve commands (kg/s) and what to publish.

    ``caught_up``: samples passed since the previous step (realtime: plant states lost in a
    stall), played in this step before ``sample`` (in order; empty unless ``catch_up_limit``
    > 0).
    """

    mass_flow_1: float
    mass_flow_2: float
    sample: TrialSampleData | None
    result: TrialResultData | None
    caught_up: tuple[TrialSampleData, ...] = ()


_SAFE = StepOutput(0.0, 0.0, None, None)


class TrialSequencer:
    """Runs trials of one trajectory with a ``JointController``.

    Parameters:
        controller: The joint controller (its profile gives the approach limits).
        dt: Nominal sample period, s; trajectories must be sampled at it.
        rest_time: Rest before each trial, s.
        catch_up_limit: Realtime: most samples a late step may play at once (see ``step``).
        return_hold: Hold at the start angle that ends a trial cycle with a return, s.
    """

    def __init__(self, controller: JointController, dt: float, rest_time: float = 0.5,
                 catch_up_limit: int = 0, return_hold: float = DEFAULT_RETURN_HOLD) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if not (math.isfinite(rest_time) and rest_time >= 0):
            raise ValueError(f"rest_time must be >= 0, got {rest_time!r}")
        if isinstance(catch_up_limit, bool) or not isinstance(catch_up_limit, int) \
                or catch_up_limit < 0:
            raise ValueError(f"catch_up_limit must be an integer >= 0, got {catch_up_limit!r}")
        self.controller = controller
        self.dt = float(dt)
        self.rest_time = float(rest_time)
        self.catch_up_limit = catch_up_limit
        if not (math.isfinite(return_hold) and return_hold >= 0):
            raise ValueError(f"return_hold must be >= 0, got {return_hold!r}")
        self.return_hold = float(return_hold)
        self._rest_torque = 0.0
        self.phase = Phase.IDLE
        self._trajectory: Trajectory | None = None
        self._repetitions = 0
        self._learning = False
        self._trial = 0
        self._tables: dict[int, tuple[list[float], list[float]]] = {}
        self._proceed = False
        # transition (approach + rest) before the next trial
        self._transition: Trajectory | None = None
        self._transition_k = 0
        self._move_steps = 0
        self._hold = Reference(0.0, 0.0, 0.0, 0.0)
        # running trial
        self._table: tuple[list[float], list[float]] | None = None
        self._table_trial = 0
        self._table_source = TABLE_NONE
        self._k_next = 0
        self._trial_start: float | None = None
        self._samples = 0
        self._caught_up = 0
        self._e_max = 0.0
        self._e_sq = 0.0
        self._tracked_played = 0
        self._start_state = (0.0, 0.0)

    # --- run control ------------------------------------------------------------------
    @property
    def trial(self) -> int:
        """Number of the running (or last started) trial, 1-based; 0 before the first."""
        return self._trial

    @property
    def repetitions(self) -> int:
        """Trials in the current run."""
        return self._repetitions

    @property
    def trajectory(self) -> Trajectory | None:
        """Trial cycle of the current (or last) run (``trial_cycle``).

        It is what a trial plays and what its table covers; its id is the id a table belongs to.
        """
        return self._trajectory

    @property
    def learning(self) -> bool:
        """Whether the current run applies learned tables."""
        return self._learning

    def start(self, trajectory: Trajectory, repetitions: int, learning: bool,
              current_angle: float, cycle_samples: int | None = None,
              approach_move: float | None = None) -> None:
        """Begin a run of the trial cycle of ``trajectory``; forgets all tables.

        A trial still running is dropped without a result: call ``stop`` first to get it.

        Parameters:
            trajectory: Validated trajectory sampled at ``dt``.
            repetitions: Number of trials, >= 1.
            learning: Apply offered tables.
            current_angle: Measured joint angle now, rad (start of the approach).
            cycle_samples: A robot's joints share one time base: the trial cycle is held at
                its end (``hold_to``) to this many samples. None: the cycle's own length.
            approach_move: Likewise, the approach move takes this long, s (``transition``'s
                ``common_move``). None: the joint's own time.
        """
        if abs(trajectory.dt - self.dt) > 1e-12 * self.dt:
            raise ValueError(f"trajectory is sampled at {trajectory.dt} s, the sequencer "
                             f"runs at {self.dt} s")
        if isinstance(repetitions, bool) or int(repetitions) != repetitions or repetitions < 1:
            raise ValueError(f"repetitions must be an integer >= 1, got {repetitions!r}")
        if not math.isfinite(current_angle):
            raise ValueError(f"current angle must be finite, got {current_angle!r}")
        cycle = trial_cycle(trajectory, self.controller.profile, self.return_hold)
        # A robot's joints: every joint's figures cover the common requested motion.
        self._trajectory = cycle if cycle_samples is None else hold_to(
            cycle, cycle_samples, tracked_samples=trajectory.samples)
        self._repetitions = int(repetitions)
        self._learning = bool(learning)
        self._trial = 0
        self._tables.clear()
        self._table = None
        self._rest_torque = 0.0
        self.controller.reset()
        self._begin_transition(float(current_angle), approach_move)

    def stop(self, reason: str = "stopped") -> TrialResultData | None:
        """End the run now; zero valve flow from the next step on.

        Returns:
            The (incomplete) result of the running trial, or None if no trial was running.
        """
        result = self._result(reason or "stopped") if self.phase is Phase.TRIAL else None
        self.phase = Phase.IDLE
        self._table = None
        return result

    def abort(self, reason: str) -> TrialResultData | None:
        """Like ``stop``, for a watchdog or a fault; ``reason`` goes into the result."""
        return self.stop(reason)

    # --- tables -----------------------------------------------------------------------
    def offer_table(self, trajectory_id: str, trial: int, torque: np.ndarray) -> str | None:
        """Store the feedforward table tau_ILC[k] of ``trial``.

        Parameters:
            trajectory_id: Trajectory the table was learned on.
            trial: Trial it is computed for, >= 1.
            torque: tau_ILC[k], N m, shape (N,).

        Returns:
            None if stored, else why it was ignored (:meth:`table_problem`).
        """
        problem = self.table_problem(trajectory_id, trial, torque)
        if problem is None:
            self.store_table(trial, torque)
        return problem

    def table_problem(self, trajectory_id: str, trial: int, torque: np.ndarray) -> str | None:
        """Why ``offer_table`` would ignore this table, or None if it would store it.

        No run, learning off, another trajectory, a bad trial number, shape or value, a torque
        beyond the drive's, or a trial other than the next one (or the running one).
        """
        traj = self._trajectory
        if traj is None or not self.phase.running:
            return "no run in progress"
        if not self._learning:
            return "learning is off in this run"
        if trajectory_id != traj.trajectory_id:
            return (f"table is for trajectory {trajectory_id!r}, the run tracks "
                    f"{traj.trajectory_id!r}")
        if isinstance(trial, bool) or int(trial) != trial or trial < 1:
            return f"table trial must be an integer >= 1, got {trial!r}"
        table = np.asarray(torque, dtype=np.float64)
        if table.ndim != 1 or table.shape[0] != traj.samples:
            return f"table has shape {table.shape}, the trajectory has {traj.samples} samples"
        bad = ~np.isfinite(table)
        if bad.any():
            return f"table has non-finite values (first at sample {int(np.flatnonzero(bad)[0])})"
        peak, drive = float(np.max(np.abs(table))), self.controller.profile.max_torque
        if peak > drive:
            return f"table reaches {peak:.4g} N m, more than the drive's {drive:.4g} N m"
        if trial > min(self._trial + 1, self._repetitions):
            # Only the next trial's table is kept: a store that others could fill at will
            # would not be bounded.
            return (f"table for trial {trial}: the run is at trial {self._trial} of "
                    f"{self._repetitions}, only the next trial's table is taken")
        return None

    def store_table(self, trial: int, torque: np.ndarray) -> None:
        """Store a table that :meth:`table_problem` found nothing wrong with."""
        table = np.asarray(torque, dtype=np.float64)
        # Central differences inside, one-sided at the ends: the pressure-rate feedforward.
        rate = np.gradient(table, self._trajectory.dt)
        self._tables[int(trial)] = (table.tolist(), rate.tolist())

    def waiting_for_table(self) -> bool:
        """True when the next trial of a learning run could start but has no table.

        The rest before it is over and no table for exactly that trial was offered. A lockstep
        node holds the plant until the table arrives or it gives up (``proceed_without_table``);
        a ``step`` meanwhile keeps holding the start angle.
        """
        if self.phase not in (Phase.APPROACH, Phase.REST) or not self._learning or self._proceed:
            return False
        nxt = self._trial + 1
        # Trial 1 waits too: the ILC answers a run's start with the persisted table (or
        # zeros), and in lockstep that must not depend on how fast it answers.
        return (self._transition_k >= self._transition.samples - 1
                and nxt not in self._tables)

    def proceed_without_table(self) -> None:
        """Start the next trial without waiting: it uses the last valid table, or none."""
        self._proceed = True

    # --- the step ---------------------------------------------------------------------
    def step(self, meas: Measurement, dt: float | None = None,
             trial_time: float | None = None, now: float | None = None,
             hold: bool = False) -> StepOutput:
        """One control step.

        Parameters:
            meas: Measurement of this step.
            dt: Measured time since the previous step, s (realtime); None = nominal.
            trial_time: Realtime only: measured time since the step that emitted k = 0 of the
                running trial, s; the trial plays sample k = round(trial_time/dt), never one
                already played and at most N-1 (so the result always comes). None (lockstep):
                k advances by one per step.
            now: Realtime alternative to ``trial_time``: the time of this step on a clock
                that never runs backwards (the controller node: the plant's step × period),
                s. The sequencer remembers ``now`` of the step that emitted k = 0 and
                uses ``trial_time = now - that``. Ignored when ``trial_time`` is given.
            hold: Keep holding the start angle before the next trial even though this
                joint's table is there: a robot's joints start a trial together, when every
                joint has its table (``RobotSequencer``).

        Returns:
            Valve commands, plus the trial sample and, at the end of a trial, its result.
        """
        phase = self.phase
        if phase is Phase.IDLE:
            return _SAFE
        if phase is Phase.DONE:
            out = self.controller.step(meas, self._hold, dt=dt)
            return StepOutput(out.mass_flow_1, out.mass_flow_2, None, None)
        if phase is not Phase.TRIAL:
            transition = self._transition
            k = self._transition_k
            if k < transition.samples - 1 or hold or self.waiting_for_table():
                if k < transition.samples - 1:
                    self._transition_k = k + 1
                    if k + 1 >= self._move_steps:
                        self.phase = Phase.REST
                out = self.controller.step(meas, transition.reference(k), self._rest_torque,
                                           dt=dt)
                return StepOutput(out.mass_flow_1, out.mass_flow_2, None, None)
            self._begin_trial()
        return self._trial_step(meas, dt, trial_time, now)

    # --- internals --------------------------------------------------------------------
    def _begin_transition(self, from_angle: float, common_move: float | None = None) -> None:
        self._transition, self._move_steps = transition(
            from_angle, self._trajectory.start_angle, self.rest_time, self.controller.profile,
            self.dt, "approach", common_move)
        self.phase = Phase.APPROACH if self._move_steps else Phase.REST
        self._transition_k = 0
        self._proceed = False

    def _begin_trial(self) -> None:
        self._trial += 1
        j = self._trial
        self._table, self._table_trial, self._table_source = None, 0, TABLE_NONE
        if self._learning:
            if j in self._tables:
                self._table_trial, self._table_source = j, TABLE_MATCHED
            else:
                older = [t for t in self._tables if t < j]
                if older:
                    self._table_trial, self._table_source = max(older), TABLE_PREVIOUS
            if self._table_trial:
                self._table = self._tables[self._table_trial]
                # Older tables can never be chosen again.
                for t in [t for t in self._tables if t < self._table_trial]:
                    del self._tables[t]
        self._k_next = 0
        self._samples = 0
        self._caught_up = 0
        self._e_max = 0.0
        self._e_sq = 0.0
        self._tracked_played = 0
        # Every trial starts with the same controller state (the table holds what the
        # integrator had built up before).
        self.controller.reset()
        self.phase = Phase.TRIAL

    def _trial_step(self, meas: Measurement, dt: float | None, trial_time: float | None,
                    now: float | None) -> StepOutput:
        traj = self._trajectory
        last = traj.samples - 1
        k = self._k_next
        if k == 0:
            self._trial_start = now
        else:
            if trial_time is None and now is not None and self._trial_start is not None:
                trial_time = now - self._trial_start
            if trial_time is not None:
                k = min(last, max(k, round(trial_time / self.dt)))
        caught_up: tuple[TrialSampleData, ...] = ()
        passed = k - self._k_next
        if 0 < passed <= self.catch_up_limit:
            # This step came `passed` samples late (in realtime: plant states were lost in a
            # stall). Play them now, with this measurement and the step's time split evenly,
            # so the trial keeps every sample (and can teach) instead of losing them; a longer
            # stall is skipped and leaves the trial incomplete.
            if dt is not None:
                dt /= passed + 1
            caught_up = tuple(self._play(j, meas, dt)[1] for j in range(self._k_next, k))
            self._caught_up += passed
        out, sample = self._play(k, meas, dt)
        result = None
        if k == last:
            missed = traj.samples - self._samples
            reason = f"{missed} of {traj.samples} samples skipped (late cycles)" if missed else ""
            if not reason and self._caught_up > CATCH_UP_BUDGET * traj.samples:
                reason = (f"{self._caught_up} of {traj.samples} samples played late (more "
                          f"than {CATCH_UP_BUDGET:.0%})")
            result = self._result(reason)
            # The rest after the cycle holds the torque its end learned: the feedforward does
            # not jump while the joint rests at the start angle.
            self._rest_torque = self._table[0][last] if self._table is not None else 0.0
            if self._trial < self._repetitions:
                self._begin_transition(traj.end_angle)
            else:
                self._hold = Reference(traj.end_angle, 0.0, 0.0, 0.0)
                self.phase = Phase.DONE
        return StepOutput(out.mass_flow_1, out.mass_flow_2, sample, result, caught_up)

    def _play(self, k: int, meas: Measurement, dt: float | None):
        """Control step of trial sample k: the controller's output and the sample."""
        traj = self._trajectory
        ref = traj.reference(k)
        table = self._table
        if table is None:
            ilc = ilc_rate = 0.0
        else:
            ilc = table[0][k]
            ilc_rate = table[1][k]
        out = self.controller.step(meas, ref, ilc, ilc_rate, dt)
        error = ref.angle - meas.angle
        self._samples += 1
        if k < traj.tracked:
            if abs(error) > self._e_max:
                self._e_max = abs(error)
            self._e_sq += error * error
            self._tracked_played += 1
        if k == 0:
            self._start_state = (error, meas.velocity)
        self._k_next = k + 1
        return out, TrialSampleData(self._trial, k, traj.trajectory_id, ref.angle, meas.angle,
                                    error, ilc, out.tau_feedback)

    def _result(self, abort_reason: str) -> TrialResultData:
        traj = self._trajectory
        n = self._tracked_played
        return TrialResultData(
            trial=self._trial, trajectory_id=traj.trajectory_id, samples=self._samples,
            expected_samples=traj.samples, complete=not abort_reason, abort_reason=abort_reason,
            e_max=self._e_max, e_rms=math.sqrt(self._e_sq / n) if n else 0.0,
            table_trial=self._table_trial, table_source=self._table_source,
            caught_up=self._caught_up, start_angle_error=self._start_state[0],
            start_velocity=self._start_state[1])
