"""The runs in a bag's trial messages, and the trials of one run.

A bag may hold several runs of one joint stack; ``RunSplitter`` takes its messages in log-time
order and tells the runs apart, ``trials_of`` makes the report's trials of one of them. The
samples of each trial are assembled as the ILC assembles them (``TrialAssembler``), here
keeping all that the bag holds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pneumatic_joint_bringup.report.trials import Trial
from pneumatic_joint_ilc.trial_record import TrialAssembler
from pneumatic_joint_msgs.msg import RunEvent


@dataclass
class BagRun:
    """One run found in a bag while reading it."""

    trajectory_id: str = ""
    results: dict[int, object] = field(default_factory=dict)
    assemblers: dict[int, TrialAssembler] = field(default_factory=dict)  # by trial
    last_k: dict[int, int] = field(default_factory=dict)
    max_trial: int = 0
    sample_period: float | None = None
    sample_period_source: str = ""
    table_period: float | None = None
    convergence_bound: float | None = None
    law: str = ""
    events: list[tuple[str, str]] = field(default_factory=list)  # (event, message)
    # The run's controller, from its "started" event (None: the bag has none of the run);
    # the messages of another controller that were left out.
    source: int | None = None
    foreign: int = 0

    @property
    def empty(self) -> bool:
        return not self.results and not self.assemblers

    def trial_numbers(self) -> list[int]:
        return sorted(set(self.results) | set(self.assemblers))


class RunSplitter:
    """Assigns the trial messages of a bag (in log-time order) to runs.

    A new run starts with a run_event "started", a message of another trajectory, a trial number
    more than one below the highest seen (one is allowed: a result may be received just after the
    next trial's first sample), a second result for a trial, or a sample of a finished trial
    that starts over (a chunk's first k below the last k seen for it). Without run_event, a
    run that repeats the previous one's trajectory from trial 1 after its trial 1 or 2 is told
    apart by the latter two rules. A run that the bag saw start holds the messages of the
    controller that started it only (its ``source``): another controller's samples, results and
    events, of a second controller on the stack's topics, are counted and left out.
    """

    def __init__(self) -> None:
        self.runs: list[BagRun] = [BagRun()]

    @property
    def current(self) -> BagRun:
        return self.runs[-1]

    def _new_run(self) -> None:
        if not self.current.empty:
            self.runs.append(BagRun())

    def _enter(self, trajectory_id: str, trial: int) -> BagRun:
        run = self.current
        if not run.empty and (trajectory_id != run.trajectory_id or trial < run.max_trial - 1):
            self._new_run()
            run = self.current
        if run.empty:
            run.trajectory_id = trajectory_id  # the data's, also over what run_event announced
        run.max_trial = max(run.max_trial, trial)
        return run

    def _other(self, msg) -> bool:
        """Whether ``msg`` is another controller's than the current run's (counted)."""
        run = self.current
        if run.source is None or msg.source == run.source:
            return False
        run.foreign += 1
        return True

    def event(self, msg) -> None:
        if msg.event == RunEvent.STARTED:
            self._new_run()
            run = self.current
            run.trajectory_id, run.source = msg.trajectory_id, int(msg.source)
            if msg.sample_period > 0:
                run.sample_period = float(msg.sample_period)
                run.sample_period_source = "run_event"
        elif self._other(msg):
            return
        self.current.events.append((msg.event, msg.message))

    def table(self, msg) -> None:
        run = self.current
        if run.trajectory_id in ("", msg.trajectory_id):
            if msg.sample_period > 0:
                run.table_period = float(msg.sample_period)
            run.convergence_bound = float(msg.convergence_bound)
            run.law = msg.law

    def sample(self, msg) -> None:
        """A TrialSample chunk, its per-joint arrays one joint's values (``_joint_view``)."""
        if self._other(msg):
            return
        trial, k = int(msg.trial), int(msg.k_first)
        run = self.current
        if trial in run.results and k < run.last_k.get(trial, -1):
            self._new_run()  # a finished trial starts over: a new run of the same trajectory
        run = self._enter(msg.trajectory_id, trial)
        if trial not in run.assemblers:
            # A bag may lack samples or hold them twice or out of order: show all it holds.
            run.assemblers[trial] = TrialAssembler(keep_defective=True)
        run.assemblers[trial].add_chunk(trial, k, msg.trajectory_id, msg.reference, msg.angle,
                                        msg.error, msg.feedforward_torque, msg.feedback_torque)
        run.last_k[trial] = k + int(msg.count) - 1

    def result(self, msg) -> None:
        if self._other(msg):
            return
        trial = int(msg.trial)
        if trial in self.current.results:
            self._new_run()
        run = self._enter(msg.trajectory_id, trial)
        run.results[trial] = msg


def trials_of(run: BagRun, notes: list[str]) -> list[Trial]:
    """The report's trials of ``run``, in trial order; what the bag lacks goes to ``notes``.

    Closes the run's trials (their assemblers): call it once per run.
    """
    trials = []
    if run.foreign:
        notes.append(f"{run.foreign} messages of another controller than the run's "
                     f"({run.source:016x}) left out")
    for number in run.trial_numbers():
        r = run.results.get(number)
        assembler = run.assemblers.get(number)
        if assembler is None:
            series = None
        elif r is not None:
            series = assembler.finish(number, r.trajectory_id, int(r.expected_samples),
                                      bool(r.complete), r.abort_reason)
        else:
            series = assembler.abandon("no trial_result in the bag")
        if r is not None:
            trial = Trial(trial=number, e_max=float(r.e_max), e_rms=float(r.e_rms),
                          complete=bool(r.complete), trajectory_id=r.trajectory_id,
                          learning=bool(r.learning), samples=int(r.samples),
                          expected_samples=int(r.expected_samples),
                          abort_reason=r.abort_reason, table_trial=int(r.table_trial),
                          table_source=r.table_source, series=series,
                          start_angle_error=float(r.start_angle_error))
            if series is None:
                notes.append(f"trial {number}: no trial_sample messages in the bag")
            elif series.samples < trial.samples:
                notes.append(f"trial {number}: {series.samples} of its {trial.samples} samples "
                             "are in the bag")
        else:
            start_error = float(series.error[0]) if series.k[0] == 0 else None
            trial = Trial(trial=number, e_max=series.e_max, e_rms=series.e_rms, complete=False,
                          start_angle_error=start_error,
                          trajectory_id=run.trajectory_id, samples=series.samples,
                          abort_reason="no trial_result in the bag", has_result=False,
                          series=series)
            notes.append(f"trial {number}: no trial_result in the bag; e_max and e_rms are "
                         f"computed from its {series.samples} recorded samples")
        trials.append(trial)
    return trials

