"""The learning state of an ILC: one law, and one table per trajectory, optionally persisted.

ROS-free, so the ILC node and the offline experiment learn with the same code and give the
same tables for the same trials. A table belongs to one trajectory id and is never applied to
another; only complete trials are learned from, and not those a disturbance hit
(:meth:`IterativeLearner.screen_trial`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pneumatic_joint_control.joint_controller import ControllerGains
from pneumatic_joint_description.profile import JointProfile
from pneumatic_joint_ilc.convergence import check_convergence
from pneumatic_joint_ilc.law_config import LAW_DEFAULTS, make_law
from pneumatic_joint_ilc.law_tuning import joint_law_defaults
from pneumatic_joint_ilc.laws import LearningLaw
from pneumatic_joint_ilc.models import ClosedLoopModel
from pneumatic_joint_ilc.table_store import TableRecord, TableStore, TableStoreError


def build_learning(profile: JointProfile, gains: ControllerGains, dt: float, law: str,
                   law_params: dict, tuning_file: str | Path | None = None,
                   ) -> tuple[LearningLaw, float, str | None]:
    """The law ``law`` for the closed loop of ``gains`` on ``profile``, with its bound.

    Parameters not in ``law_params`` (or set to their ``UNSET`` value) take the joint's tuning
    from ``tuning_file`` (``law_tuning``; None: none), else the law's defaults. The table is
    limited to the torque the drive can produce unless ``law_params`` says otherwise.

    Returns:
        The law, its bound, and None or the warning of a marginal bound (``check_convergence``).

    Raises:
        ValueError: an unknown law or parameter, or a bad value (TuningError for the file).
        ConvergenceError: the configuration violates the convergence bound ([NH] eq. 20a).
    """
    model = ClosedLoopModel.from_gains(profile, gains.kp, gains.ki, gains.kd,
                                       gains.pressure_gain, dt,
                                       integral_deadband=gains.integral_deadband)
    tuning = joint_law_defaults(profile.name, law, tuning_file) if law in LAW_DEFAULTS else {}
    built = make_law(law, {"torque_limit": profile.max_torque, **law_params}, model, dt,
                     tuning=tuning)
    return (built, *check_convergence(built, model))


#: A complete trial whose RMS error exceeds this multiple of the last learned trial's is taken
#: as disturbed (0: learn from every complete trial). Converging learning lowers the error from
#: trial to trial, sensor noise moves it by ~10 %; a doubling is something that does not repeat.
DEFAULT_DISTURBANCE_RATIO = 2.0
#: At most this many disturbed trials in a row are skipped; the next one is learned from.
DEFAULT_DISTURBANCE_LIMIT = 2


class IterativeLearner:
    """Tables per trajectory id, learned trial after trial with ``law``.

    Parameters:
        law: The learning law (u_{j+1} = Q(u_j + L e_j)).
        bound: Its convergence bound on the closed-loop model (reported in the history).
        dt: Sample period of the trials, s.
        store: Where tables persist; None keeps them in memory only.
        disturbance_ratio: See :meth:`screen_trial` (> 1; 0 turns the rule off).
        disturbance_limit: See :meth:`screen_trial` (>= 1).
    """

    def __init__(self, law: LearningLaw, bound: float, dt: float,
                 store: TableStore | None = None,
                 disturbance_ratio: float = DEFAULT_DISTURBANCE_RATIO,
                 disturbance_limit: int = DEFAULT_DISTURBANCE_LIMIT) -> None:
        if not (disturbance_ratio == 0 or (math.isfinite(disturbance_ratio)
                                            and disturbance_ratio > 1)):
            # at or below 1 a converging run would skip most of its trials
            raise ValueError(f"disturbance_ratio must be 0 (off) or > 1, got "
                             f"{disturbance_ratio!r}")
        if isinstance(disturbance_limit, bool) or not isinstance(disturbance_limit, int) \
                or disturbance_limit < 1:
            raise ValueError(f"disturbance_limit must be an integer >= 1, got "
                             f"{disturbance_limit!r}")
        self.law, self.bound, self.dt, self.store = law, bound, dt, store
        self.disturbance_ratio = float(disturbance_ratio)
        self.disturbance_limit = disturbance_limit
        self._skipped: dict[str, int] = {}  # disturbed trials skipped in a row, per trajectory
        self.tables: dict[str, TableRecord] = {}
        self.problems: list[str] = []
        if store is not None:
            self.tables, self.problems = store.load_all()

    def set_law(self, law: LearningLaw, bound: float) -> None:
        self.law, self.bound = law, bound

    def first_table(self, trajectory_id: str, samples: int) -> np.ndarray:
        """Table for trial 1 of a new run: the learned one of this trajectory, or zeros."""
        record = self.tables.get(trajectory_id)
        if record is not None and record.torque.size == samples:
            return record.torque
        return np.zeros(samples)

    def new_run(self, trajectory_id: str) -> None:
        """A run of ``trajectory_id`` starts: forget the disturbed trials of earlier runs.

        No disturbed trial of an earlier run counts towards ``disturbance_limit``.
        """
        self._skipped.pop(trajectory_id, None)

    def screen_trial(self, trajectory_id: str, e_rms: float) -> str | None:
        """Check a complete trial with RMS error ``e_rms`` (rad) before learning from it.

        Returns None (learn from it), or the reason it is taken as disturbed and skipped: the
        next trial should run on the same table (:meth:`first_table`).

        A trial whose RMS error exceeds ``disturbance_ratio`` times that of the last trial
        learned from was hit by something that does not repeat (in realtime on a shared
        machine: a stall that held commands stale through a breakaway). Learning from it would
        teach the next trials a correction for that, and several trials after it would pay.
        At most ``disturbance_limit`` trials in a row are skipped: an error that stays up means
        the plant has changed, and the next trial is learned from. The skipped trial's table
        is kept, not the one before it: going back a table makes good and bad trials alternate.
        """
        record = self.tables.get(trajectory_id)
        if self.disturbance_ratio == 0 or record is None or not record.history:
            return None
        reference = record.history[-1]
        skipped = self._skipped.get(trajectory_id, 0)
        # NaN (a stored history without the figure) compares false: learned from
        if not e_rms > self.disturbance_ratio * reference["e_rms"] \
                or skipped >= self.disturbance_limit:
            return None
        self._skipped[trajectory_id] = skipped + 1
        return (f"disturbed: e_rms {math.degrees(e_rms):.4f} deg > {self.disturbance_ratio:g} x "
                f"{math.degrees(reference['e_rms']):.4f} deg of trial {reference['trial']} "
                f"(skipped {skipped + 1} of at most {self.disturbance_limit} in a row)")

    def learn(self, trajectory_id: str, trial: int, u: np.ndarray, e: np.ndarray,
              feedback: np.ndarray, e_max: float, e_rms: float) -> tuple[TableRecord, str | None]:
        """Learn from complete trial ``trial``: the table for trial + 1.

        Parameters:
            u: Feedforward torque applied in the trial, N m, shape (N,).
            e: Error e[k] = phi_d[k] - phi[k] of the trial, rad, shape (N,).
            feedback: Feedback torque of the trial (PI and velocity terms), N m, shape (N,).
            e_max, e_rms: The trial's figures, rad (kept in the history).

        Returns:
            The new record, and None or the reason it could not be persisted (it is kept in
            memory either way).

        Raises:
            ValueError: the trial's length is not that of the trajectory's table: a table
                never changes its length (a trajectory id names one sample count).
        """
        previous = self.tables.get(trajectory_id)
        if previous is not None and len(previous.torque) != len(u):
            raise ValueError(f"a trial of {len(u)} samples for trajectory {trajectory_id}, "
                             f"whose table has {len(previous.torque)}: not learned from")
        history = previous.history if previous is not None else []
        torque = self.law.update(u, e, feedback, trials_learned=len(history),
                                 e_max_history=[*(h["e_max"] for h in history), e_max])
        history = [*history, {
            "trial": int(trial), "e_max": float(e_max), "e_rms": float(e_rms),
            "convergence_bound": float(self.bound)}]
        record = TableRecord(trajectory_id=trajectory_id, trial=int(trial) + 1,
                             sample_period=self.dt, delay=self.law.delay, law=self.law.name,
                             torque=torque, history=history)
        self.tables[trajectory_id] = record
        self._skipped.pop(trajectory_id, None)
        return record, self._persist(record)

    def forget(self, trajectory_id: str) -> bool:
        """Drop a trajectory's table and history (memory and disk); True if there was one."""
        existed = self.tables.pop(trajectory_id, None) is not None
        self._skipped.pop(trajectory_id, None)
        if self.store is not None:
            existed = self.store.forget(trajectory_id) or existed
        return existed

    def _persist(self, record: TableRecord) -> str | None:
        if self.store is None:
            return None
        try:
            self.store.save(record)
        except TableStoreError as exc:
            return str(exc)
        return None
