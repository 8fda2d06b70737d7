"""The learning state of an ILC: one law, and one table per trajectory, optionally persisted.

ROS-free, so the ILC node and the offline experiment learn with the same code and give the
same tables for the same trials. A table belongs to one trajectory id and is never applied to
another; only complete trials are learned from.
"""

from __future__ import annotations

import numpy as np

from pneumatic_joint_control.joint_controller import ControllerGains
from pneumatic_joint_ilc.law_tuning import joint_law_defaults
from pneumatic_joint_ilc.laws import LAW_DEFAULTS, LearningLaw, check_convergence, make_law
from pneumatic_joint_ilc.models import ClosedLoopModel
from pneumatic_joint_ilc.table_store import TableRecord, TableStore, TableStoreError
from pneumatic_joint_sim.profile import JointProfile


def build_learning(profile: JointProfile, gains: ControllerGains, dt: float, law: str,
                   law_params: dict) -> tuple[LearningLaw, float]:
    """The law ``law`` for the closed loop of ``gains`` on ``profile``, and its bound.

    Parameters not in ``law_params`` (or set to their ``UNSET`` value) take the joint's tuning
    (``config/learning.yaml``), else the law's defaults. The table is limited to the torque
    the drive can produce unless ``law_params`` says otherwise.

    Raises:
        ValueError: an unknown law or parameter, or a bad value (TuningError for the file).
        ConvergenceError: the configuration violates the convergence bound (eq. 20a).
    """
    model = ClosedLoopModel.from_gains(profile, gains.kp, gains.ki, gains.kd,
                                       gains.pressure_gain, dt)
    tuning = joint_law_defaults(profile.name, law) if law in LAW_DEFAULTS else {}
    built = make_law(law, {"torque_limit": profile.max_torque, **law_params}, model, dt,
                     tuning=tuning)
    return built, check_convergence(built, model)


class IterativeLearner:
    """Tables per trajectory id, learned trial after trial with ``law``.

    Parameters:
        law: The learning law (u_{j+1} = Q(u_j + L e_j)).
        bound: Its convergence bound on the closed-loop model (reported in the history).
        dt: Sample period of the trials, s.
        store: Where tables persist; None keeps them in memory only.
    """

    def __init__(self, law: LearningLaw, bound: float, dt: float,
                 store: TableStore | None = None) -> None:
        self.law, self.bound, self.dt, self.store = law, bound, dt, store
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
        """
        torque = self.law.update(u, e, feedback)
        previous = self.tables.get(trajectory_id)
        history = [*(previous.history if previous is not None else []), {
            "trial": int(trial), "e_max": float(e_max), "e_rms": float(e_rms),
            "convergence_bound": float(self.bound)}]
        record = TableRecord(trajectory_id=trajectory_id, trial=int(trial) + 1,
                             sample_period=self.dt, delay=self.law.delay, law=self.law.name,
                             torque=torque, history=history)
        self.tables[trajectory_id] = record
        return record, self._persist(record)

    def forget(self, trajectory_id: str) -> bool:
        """Drop a trajectory's table and history (memory and disk); True if there was one."""
        existed = self.tables.pop(trajectory_id, None) is not None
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
