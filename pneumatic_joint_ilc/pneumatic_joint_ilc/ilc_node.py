"""ROS 2 ILC node: a thin adapter around a :class:`Learner`, one learner per joint of a robot.

Subscribes ``run_event`` (RunEvent), ``trial_sample`` (TrialSample) and ``trial_result``
(TrialResult); publishes ``feedforward_table`` (FeedforwardTable: every joint's table for the
next trial, reliable + transient local) and ``/diagnostics`` (the learning, the table store).
Each joint of the robot (``robot``: a description, or one joint of the per-joint parameters)
learns from its own error with the law built for its own loop; its tables persist in
``table_dir/<joint name>`` (the one joint of an empty ``robot``: in ``table_dir``), keyed by
the trajectory's id. Service ``forget_table`` (ForgetTable) drops one trajectory's tables and
history of every joint. Parameters: ``ilc_parameters`` (docs/parameters.md): the controller's
gains (the loop it models until a run says which it is: a robot's joints those of
``gains_file`` for their profiles) and the law's, which may change at run time (the law is
rebuilt, or the change refused).

The loop a run is learned with is the controller's: its "started" event carries the gains it
runs with (``run_loop``). Gains other than the modelled ones rebuild the laws on their loop
(warned about); a run whose gains cannot be read, or on whose loop the law does not converge,
is not learned from (every trial answered with a zero table, the reason logged; the tables
learned so far are kept).

Per trial j of a run with learning on: the samples (``TrialSample`` chunks) are assembled by k
(gaps, duplicates and out-of-order samples are detected; a malformed chunk is refused, logged,
and its trial not learned from); a complete trial gives the table of trial j+1,
``u_{j+1} = Q(u_j + L e_j)`` ([NH] eq. 18-19) with u_j the feedforward the controller actually
applied. An incomplete or aborted trial teaches nothing, nor does a complete one that a
disturbance hit (its RMS error a multiple of the last learned trial's, ``disturbance_ratio``):
the previous table is published again for trial j+1 and the reason logged. Tables are kept per
trajectory id, persisted (atomically) with their learning history, and reloaded on start; a
"started" run event is answered with the table for trial 1 (the persisted one, or zeros), so a
new run continues where the last stopped. Only messages with the stack's MAC are learned from
(``member_topics``); the controller whose runs are followed is the one the plant follows (another
refuses to run).
The sample chunks (up to one per control step: ``sample_chunk`` 1) are taken on a thread of
their own (``message_loop``), the rest by the executor; both under one lock.

A lifecycle node: configure loads the robot, the gains and the tables and refuses a learning
law that does not converge; activate subscribes to the runs; deactivate stops following them.
"""

from __future__ import annotations

import math
import os
import re
import sys
import threading
import time
from pathlib import Path

import numpy as np

from pneumatic_joint_control.gain_parameters import GAIN_NAMES, node_gains, profile_gains
from pneumatic_joint_control.joint_controller import GainsError
from pneumatic_joint_control.trajectory import MAX_SAMPLES
from pneumatic_joint_description.bounded_input import shortened
from pneumatic_joint_description.profile import ProfileError
from pneumatic_joint_description.robot_node_parameters import node_robot
from pneumatic_joint_ilc.convergence import ConvergenceError
from pneumatic_joint_ilc.ilc_parameters import LAW_PARAMETERS, ilc_parameters
from pneumatic_joint_ilc.learner import IterativeLearner, build_learning
from pneumatic_joint_ilc.learning import Assembler, Learner
from pneumatic_joint_ilc.run_loop import differing_gains, run_gains
from pneumatic_joint_ilc.table_store import TableStore, TableStoreError
from pneumatic_joint_msgs.msg import FeedforwardTable, RunEvent, TrialResult, TrialSample
from pneumatic_joint_msgs.srv import ForgetTable
from pneumatic_joint_runtime.diagnostics import ERROR, OK, WARN, Diagnostics, Status
from pneumatic_joint_runtime.managed_node import ManagedNode
from pneumatic_joint_runtime.member_topics import StackMembership
from pneumatic_joint_runtime.message_loop import MessageLoop
from pneumatic_joint_runtime.message_source import MessageSource
from pneumatic_joint_runtime.node_main import run_node
from pneumatic_joint_runtime.package_files import resolve_path
from pneumatic_joint_runtime.ros_parameters import declare_parameters
from pneumatic_joint_runtime.steady_timer import steady_timer
from pneumatic_joint_runtime.topic_qos import (
    LATCHED_QOS,
    LATCHED_SUBSCRIPTION_QOS,
    SERVICE_QOS,
    TRIAL_QOS,
)

#: s wall: how long the followed controller may be silent before another's run start is
#: taken while both publish: longer than its pauses within a run (a rest, the wait for a
#: table: table_wait_timeout's default).
CONTROLLER_SILENCE = 5.0
# s wall: how long a result waits for further samples of its trial. Counted from the latest
# of them, not from the result: under load the samples (another topic, or through a relay)
# can lag the result by seconds, and they are complete all the same.
RESULT_GRACE = 1.0
#: s wall: the trial samples are taken in batches of what queued in this time (a table is
#: then published at most this much later; TRIAL_QOS's queue holds far more).
SAMPLE_BATCH_PERIOD = 0.01
#: A trajectory id: the first 16 hex digits of a SHA-256 (``Trajectory.trajectory_id``).
TRAJECTORY_ID = re.compile(r"[0-9a-f]{16}")


def default_table_dir() -> Path:
    ros_home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return Path(ros_home) / "pneumatic_joint_ilc" / "tables"


class IlcNode(ManagedNode):
    CONFIG_ERRORS = (ProfileError, GainsError, ConvergenceError, TableStoreError, ValueError)

    def __init__(self) -> None:
        super().__init__("ilc")
        self.schema = ilc_parameters()
        self.param_listener = declare_parameters(self, self.schema.without(GAIN_NAMES),
                                                 on_set=self._on_set_law_parameters)
        self.learner: Learner | None = None  # configured

    # --- lifecycle ---------------------------------------------------------------------------
    def configure(self) -> None:
        """Load the robot, the gains and the tables; refuse a non-convergent law."""
        p = self.param_listener.params
        self.learning_file = resolve_path(p.learning_file) if p.learning_file else None
        self.dt = 1.0 / p.rate_hz
        learner = self._build_learner(p, Path(p.table_dir or default_table_dir()))
        for problem in learner.problems:
            self.get_logger().error(f"table store: {problem}")
        # The sample loop's thread and the executor (events, results, timer, services,
        # parameters) share the assembler and the learner.
        self._lock = threading.Lock()
        self.assembler = Assembler(len(self.names))
        self.run: RunEvent | None = None
        self._started: RunEvent | None = None  # the last run seen to start (results of it count)
        self._pending_result: TrialResult | None = None
        self._pending_since = 0.0
        self._grace_over = False
        # The one controller whose runs are followed: by the source id of its messages.
        self.controllers = MessageSource(lambda: CONTROLLER_SILENCE,
                                         lambda: self.count_publishers("run_event") > 1,
                                         "controller message", self.get_logger())
        self._candidate: RunEvent | None = None  # another controller's start, not yet taken
        # The stream messages carry the stack's MAC (member_topics): nothing without it is
        # learned from.
        self.membership = StackMembership.of_parameters(p, self.get_logger())
        self.table_pub = self.membership.publisher(self, FeedforwardTable, "feedforward_table",
                                                   LATCHED_QOS)
        self.create_service(ForgetTable, "forget_table", self._on_forget, qos_profile=SERVICE_QOS)
        self._store_problem: str | None = None  # the last persistence failure, until a success
        self._last_trial: tuple[int, float, str | None] | None = None  # trial, e_max, not why
        self._not_learned = 0  # trials of this run not learned from
        self._first_e_max: float | None = None  # of the run's first trial learned from
        self._refusal: str | None = None  # why the run in progress is not learned from
        diagnostics = Diagnostics(self, self.hardware_id)
        diagnostics.add("learning", self._learning_status)
        diagnostics.add("membership", self.membership.status)
        self.learner = learner

    def _build_learner(self, p, table_dir: Path) -> Learner:
        """Every joint's learner, its tables loaded from ``table_dir/<joint>``.

        The one joint of an empty ``robot`` keeps its tables in ``table_dir`` itself. Sets
        ``robot``, ``names``, ``profiles`` and ``loop_gains`` too: every joint's profile and the
        gains of the loop its law models (the declared ones, until a run's start event carries
        others).
        """
        self.robot = robot = node_robot(p)
        self.hardware_id = robot.name if p.robot else p.joint_name
        self.names = robot.joint_names
        self.profiles = [joint.profile for joint in robot.joints]
        if p.robot:
            self.loop_gains = [profile_gains(p.gains_file, profile.name)
                               for profile in self.profiles]
        else:
            self.loop_gains = [node_gains(self, self.schema, p.gains_file,
                                          self.profiles[0].name)]
        laws = self._build_laws(self._law_values())
        learner = Learner([
            IterativeLearner(law, bound, self.dt,
                             TableStore(table_dir / name if p.robot else table_dir),
                             disturbance_ratio=p.disturbance_ratio,
                             disturbance_limit=p.disturbance_limit)
            for name, (law, bound) in zip(self.names, laws, strict=True)])
        law = learner.law
        self.get_logger().info(
            f"ilc for {self.hardware_id!r} ({len(self.names)} joint(s)): law {law.name}, delay "
            f"{law.delay}, convergence bound(s) {', '.join(f'{b:.6f}' for _, b in laws)}, "
            f"{len(learner.tables)} table(s) from {table_dir}")
        return learner

    def activate(self) -> None:
        """Follow the runs: subscribe to the run events, the samples and the results."""
        steady_timer(self, 0.1, self._check_pending)
        member = self.membership
        member.subscription(self, RunEvent, "run_event", self._on_run_event,
                            LATCHED_SUBSCRIPTION_QOS, "run event")
        # Up to 1 kHz (a controller's sample_chunk of 1): taken on a thread of its own, not by
        # the executor (see message_loop), in batches: the samples are learned from after the
        # trial, not answered one by one.
        self.sample_loop = MessageLoop(self, TrialSample, "trial_sample", TRIAL_QOS,
                                       self._on_sample,
                                       receive=member.receiver(TrialSample, "trial sample"),
                                       batch_period=SAMPLE_BATCH_PERIOD)
        member.subscription(self, TrialResult, "trial_result", self._on_result, TRIAL_QOS,
                            "trial result")
        self.sample_loop.start()

    def deactivate(self) -> None:
        """Stop following (what was learned is persisted already)."""
        self.sample_loop.stop()
        with self._lock:
            self.run = None
            self._pending_result = None

    def cleanup(self) -> None:
        self.learner = None

    # --- the law -----------------------------------------------------------------------------
    def _law_values(self) -> dict:
        """The law parameters' values, by name."""
        params = self.param_listener.params
        return {name: getattr(params, name) for name in LAW_PARAMETERS}

    def _on_set_law_parameters(self, changes: dict) -> str | None:
        """Rebuild the law with the changed law parameters of a valid set at run time.

        Before configure nothing is built: configure checks the values then.

        Returns:
            The reason if the law cannot be rebuilt (the set is then refused), else None.
        """
        changed = {name: value for name, value in changes.items() if name in LAW_PARAMETERS}
        if not changed or self.learner is None:
            return None
        try:
            laws = self._build_laws({**self._law_values(), **changed})
        except (ConvergenceError, ValueError) as exc:
            return str(exc)
        with self._lock:
            self.learner.set_laws(laws)
        law = laws[0][0]
        self.get_logger().info(f"law now {law.name}, delay {law.delay}, bound "
                               f"{max(bound for _, bound in laws):.6f}")
        return None

    def _build_laws(self, values: dict, gains=None) -> list[tuple]:
        """Every joint's (law, bound) for the law parameters ``values``; notes are logged.

        Each joint's law models the loop of its ``gains`` (default: ``loop_gains``).
        """
        params = {k: v for k, v in values.items() if k in LAW_PARAMETERS and k != "law"}
        laws = []
        for i, (profile, joint_gains) in enumerate(zip(
                self.profiles, self.loop_gains if gains is None else gains, strict=True)):
            law, bound, note = build_learning(profile, joint_gains, self.dt, values["law"],
                                              params, self.learning_file)
            if note is not None:
                self.get_logger().warning(f"{self._joint_label(i)}{note}")
            laws.append((law, bound))
        return laws

    def _take_run_loop(self, msg: RunEvent) -> str | None:
        """Model the loop of the gains a run's start ``msg`` carries; why not, or None.

        Other gains than the modelled ones rebuild every joint's law on their loop; when that
        fails (the law does not converge there) the model stays as it was (lock held).
        """
        try:
            gains = run_gains(msg, len(self.learner.joints))
        except GainsError as exc:
            return f"its gains cannot be used: {exc}"
        differing = differing_gains(gains, self.loop_gains)
        if not differing:
            return None
        try:
            laws = self._build_laws(self._law_values(), gains)
        except (ConvergenceError, ValueError) as exc:
            return f"the law cannot learn on the loop of its gains: {exc}"
        self.learner.set_laws(laws)
        self.loop_gains = gains
        self.get_logger().warning(
            f"the run's gains differ from the modelled ones in {', '.join(differing)}: the "
            "loop model takes the controller's (convergence bound "
            f"{max(bound for _, bound in laws):.6f})")
        return None

    # --- runs and trials ---------------------------------------------------------------------
    def _on_run_event(self, msg: RunEvent) -> None:
        with self._lock:
            now, started = time.monotonic(), msg.event == RunEvent.STARTED
            # Only a run's start makes a controller followed.
            if not (self.controllers.accept(msg.source, now) if started
                    else self.controllers.follows(msg.source, now)):
                # Another controller's: its start is taken once the followed one is gone.
                if started and self._run_problem(msg) is None:
                    self._candidate = msg
                return
            self._candidate = None
            self._follow_run_event(msg)

    def _follow_run_event(self, msg: RunEvent) -> None:
        """A run event of the followed controller (lock held)."""
        if msg.event != RunEvent.STARTED:
            if self.run is not None and msg.trajectory_id == self.run.trajectory_id:
                self.run = None  # the run ended; an end of another run changes nothing
            return
        problem = self._run_problem(msg)
        if problem is not None:
            self.get_logger().warning(f"run event ignored: {problem}")
            return
        self.run = self._started = msg
        self.assembler = Assembler(len(self.names))
        self._pending_result = None
        if not msg.learning:
            return
        self._last_trial, self._not_learned, self._first_e_max = None, 0, None
        self._refusal = self._take_run_loop(msg)
        if self._refusal is not None:
            self.get_logger().error(f"run of {msg.trajectory_id} not learned from: "
                                    f"{self._refusal}")
            self._publish(msg.trajectory_id, 1, self._zero_tables(msg.samples))
            return
        self.learner.new_run(msg.trajectory_id)
        record = self.learner.tables.get(msg.trajectory_id)
        if record is not None:
            self.get_logger().info(f"continuing the learned table of {msg.trajectory_id} "
                                   f"({len(record.history)} trials learned)")
        self._publish(msg.trajectory_id, 1, list(self.learner.first_table(msg.trajectory_id,
                                                                          msg.samples)))

    def _on_sample(self, msg: TrialSample) -> None:
        with self._lock:
            if not self.controllers.follows(msg.source, time.monotonic()):
                return  # not the followed controller's
            pending = self._pending_result
            if pending is not None:
                if (msg.trial, msg.trajectory_id) != (pending.trial, pending.trajectory_id):
                    self._finish(pending)  # the next trial began: the result's samples are all in
                else:
                    self._pending_since = time.monotonic()  # they are still coming in
            # The run's trial length bounds a chunk's samples (the largest one before a run).
            run = self._started
            problem = self.assembler.add_chunk(
                msg.trial, msg.k_first, msg.count, msg.trajectory_id, msg.reference, msg.angle,
                msg.error, msg.feedforward_torque, msg.feedback_torque,
                MAX_SAMPLES if run is None else run.samples)
            if problem is not None:
                self.get_logger().warning(
                    f"trial sample chunk of trial {msg.trial} (k from {msg.k_first}) refused: "
                    f"{problem}; nothing is learned from the trial", throttle_duration_sec=1.0)
            pending = self._pending_result
            if pending is not None and self.assembler.samples >= pending.expected_samples:
                self._finish(pending)

    def _run_problem(self, msg: RunEvent) -> str | None:
        """Why a "started" event cannot be a run of this stack's controller, or None."""
        if not TRAJECTORY_ID.fullmatch(msg.trajectory_id):
            return f"trajectory id {shortened(repr(msg.trajectory_id), 80)} is not 16 hex digits"
        if not 1 <= msg.samples <= MAX_SAMPLES:
            return f"{msg.samples} samples per trial, outside 1..{MAX_SAMPLES}"
        if not 1 <= msg.tracked_samples <= msg.samples:
            return f"{msg.tracked_samples} tracked samples, outside 1..{msg.samples}"
        if not math.isclose(msg.sample_period, self.dt, rel_tol=1e-9):
            return f"sample period {msg.sample_period} s, this ILC learns at {self.dt} s"
        return None

    def _result_problem(self, msg: TrialResult) -> str | None:
        """Why a result is not one of the run this ILC saw start, or None."""
        run = self._started
        if run is None:
            return "no run was seen to start"
        n = len(self.names)
        if list(msg.name) != self.names or len(msg.e_max) != n or len(msg.e_rms) != n:
            return (f"it is for joints {list(msg.name)} with {len(msg.e_max)} figures, this "
                    f"robot's are {self.names}")
        if (msg.trajectory_id, msg.expected_samples) != (run.trajectory_id, run.samples):
            return (f"it is for trajectory {shortened(repr(msg.trajectory_id), 80)} of "
                    f"{msg.expected_samples} samples, the run is {run.trajectory_id!r} of "
                    f"{run.samples}")
        if not 1 <= msg.trial <= run.repetitions:
            return f"trial {msg.trial} is outside the run's 1..{run.repetitions}"
        if not all(map(math.isfinite, (*msg.e_max, *msg.e_rms))):
            return f"non-finite figures (e_max {msg.e_max}, e_rms {msg.e_rms})"
        return None

    def _on_result(self, msg: TrialResult) -> None:
        with self._lock:
            if not self.controllers.follows(msg.source, time.monotonic()):
                return  # not the followed controller's (counted and logged)
            problem = self._result_problem(msg)
            if problem is not None:
                self.get_logger().warning(f"trial result {msg.trial} ignored: {problem}")
                return
            if not msg.learning:
                self.assembler = Assembler(len(self.names))
                return
            # Samples and results are different topics: DDS keeps no order between them, so the
            # last samples of a trial may still be queued when its result arrives. Learn once the
            # samples are complete, or when the next trial starts or no sample of this trial came
            # for RESULT_GRACE.
            if self._pending_result is not None:
                self._finish(self._pending_result)
            if self.assembler.samples >= msg.expected_samples or not msg.complete:
                self._finish(msg)
            else:
                self._pending_result = msg
                self._pending_since = time.monotonic()
                self._grace_over = False

    def _check_pending(self) -> None:
        with self._lock:
            candidate = self._candidate
            if candidate is not None and self.controllers.accept(candidate.source,
                                                                 time.monotonic()):
                self._candidate = None  # the followed controller is gone: follow this one
                self._follow_run_event(candidate)
            if self._pending_result is None:
                return
            if time.monotonic() - self._pending_since <= RESULT_GRACE:
                self._grace_over = False
            elif self._grace_over:  # and no sample of the trial came since the last check
                self._finish(self._pending_result)
            else:
                # Finish at the next check: after a pause of this process (load) its timers run
                # before the samples that were queued meanwhile.
                self._grace_over = True

    def _zero_tables(self, samples: int) -> list[np.ndarray]:
        """Every joint's zero table: a run not learned from runs without feedforward."""
        return list(np.zeros((len(self.learner.joints), samples)))

    def _finish(self, msg: TrialResult) -> None:
        self._pending_result = None
        records = self.assembler.finish(msg.trial, msg.trajectory_id, msg.expected_samples,
                                        msg.complete, msg.abort_reason)
        self.assembler = Assembler(len(self.names))
        if self._refusal is not None:  # answered, learned from nothing
            self._last_trial = (msg.trial, max(msg.e_max), self._refusal)
            self._not_learned += 1
            self.get_logger().warning(f"trial {msg.trial} not learned from: {self._refusal}")
            self._publish(msg.trajectory_id, msg.trial + 1,
                          self._zero_tables(msg.expected_samples))
            return
        # The figures of the samples this node received count, not the ones the result says.
        decision = self.learner.decide(
            msg.trajectory_id, msg.trial, records,
            [self._started.tracked_samples] * len(records), msg.expected_samples,
            reported=list(zip(msg.e_max, msg.e_rms, strict=True)))
        for i, (joint, reported) in enumerate(zip(decision.joints, zip(
                msg.e_max, msg.e_rms, strict=True), strict=True)):
            self._log_decision(self._joint_label(i), msg.trial, joint, reported)
        if decision.learned:  # a table was learned and persisted
            self._store_problem = decision.store_problem
        reason = decision.reason
        self._last_trial = (msg.trial, decision.e_max, reason)
        if self._first_e_max is None and reason is None:
            self._first_e_max = decision.e_max
        self._not_learned += reason is not None
        # Always answer: a joint not learned from runs the next trial on the table this one
        # had (the learned one, or zeros before anything was learned). A realtime controller
        # waits for it.
        self._publish(msg.trajectory_id, msg.trial + 1, decision.tables)

    def _log_decision(self, who: str, trial: int, joint, reported) -> None:
        """Log one joint's decision (``learning.JointDecision``) on trial ``trial``."""
        if joint.reported_differs:
            self.get_logger().warning(
                f"{who}trial {trial}: the result's e_max {float(reported[0])!r}, e_rms "
                f"{float(reported[1])!r} rad are not those of its samples ({joint.e_max!r}, "
                f"{joint.e_rms!r}); the samples' count")
        if joint.reason is not None:
            self.get_logger().warning(f"{who}trial {trial} not learned from: {joint.reason}")
            return
        if joint.store_problem is not None:
            self.get_logger().error(f"{who}table kept in memory only: {joint.store_problem}")
        self.get_logger().info(
            f"{who}trial {trial}: e_max {math.degrees(joint.e_max):.4f} deg -> table for trial "
            f"{trial + 1} (max |u| {np.max(np.abs(joint.table)):.3f} N m)")

    def _joint_label(self, index: int) -> str:
        """How the log names joint ``index`` (a robot's; "" for the one joint of parameters)."""
        return f"joint {self.names[index]}: " if self.param_listener.params.robot else ""

    def _publish(self, trajectory_id: str, trial: int, tables) -> None:
        """Publish the table of every joint (``tables``, robot order) for ``trial``."""
        torque = np.stack([np.asarray(table, dtype=float) for table in tables])
        table = FeedforwardTable(
            trajectory_id=trajectory_id, trial=trial, sample_period=self.dt,
            law=self.learner.law.name, name=self.names,
            delay=[learner.law.delay for learner in self.learner.joints],
            convergence_bound=[learner.bound for learner in self.learner.joints],
            samples=torque.shape[1], torque=torque.ravel())
        table.header.stamp = self.get_clock().now().to_msg()
        self.table_pub.publish(table)
        # The controller may have waited for these tables, silent: its silence counts from now.
        self.controllers.follows(self.controllers.source, time.monotonic())
        self.get_logger().debug(f"published the tables for trial {trial} of {trajectory_id} "
                                f"({torque.shape[1]} samples)")

    def _learning_status(self) -> Status:
        """The diagnostics of the learning: ERROR for the store, WARN for a trial not learned."""
        with self._lock:
            run, last = self.run, self._last_trial
            values = {"tables": len(self.learner.tables), "law": self.learner.law.name,
                      "convergence_bound": self.learner.bound,
                      "run": run.trajectory_id if run is not None else "",
                      "trials_not_learned_from": self._not_learned}
            if last is not None:
                values.update(last_trial=last[0], last_e_max_deg=math.degrees(last[1]))
            if last is not None and self._first_e_max is not None:
                values.update(first_e_max_deg=math.degrees(self._first_e_max),
                              converging=last[1] < self._first_e_max)
            problems = [*self.learner.problems] + (
                [self._store_problem] if self._store_problem else [])
        if problems:
            return Status(ERROR, f"table store: {problems[-1]}", values)
        if last is not None and last[2] is not None:
            return Status(WARN, f"trial {last[0]} not learned from: {last[2]}", values)
        if last is not None:
            return Status(OK, f"learned from trial {last[0]}: e_max "
                              f"{math.degrees(last[1]):.4f} deg", values)
        return Status(OK, "following the runs" if self.active else "inactive", values)

    def _on_forget(self, request: ForgetTable.Request, response: ForgetTable.Response):
        with self._lock:
            in_use = self.run is not None and self.run.trajectory_id == request.trajectory_id
        if in_use:
            response.success = False
            response.message = (f"the table of {request.trajectory_id} is in use by the run in "
                                "progress: stop the run first")
            return response
        try:
            with self._lock:
                existed = self.learner.forget(request.trajectory_id)
        except (TableStoreError, ValueError) as exc:
            response.success, response.message = False, str(exc)
            return response
        response.success = True
        response.message = (f"forgot the table of {request.trajectory_id}" if existed
                            else f"no table for {request.trajectory_id}")
        self.get_logger().info(response.message)
        return response


def main(args=None) -> int:
    return run_node(IlcNode, "ilc", args)


if __name__ == "__main__":
    sys.exit(main())
