"""The convergence report of a run: a Markdown table and the paper's Fig. 7a–c as PNG files.

    report --bag DIR [--namespace /wrist] [--run N] [--sample-period S] --output OUT
    report --json FILE --output OUT

Sources:

- a rosbag2 bag (MCAP, as the ``recorder`` writes it) with ``trial_result`` and
  ``trial_sample`` of one joint stack, in the root namespace or under ``--namespace``. Read with
  ``rosbags`` (our interfaces come from the bag's own schemas, or from the installed
  ``pneumatic_joint_msgs`` when a bag has none). A bag may hold several runs (a run starts with a
  ``run_event`` "started", a new trajectory id, or trial numbers starting over); the report shows
  the last one unless ``--run`` picks another (1-based, negative counts from the end). The
  sample period, needed for the time axis, comes from ``--sample-period``, else the run's
  ``run_event`` or ``feedforward_table``, else the controller's default 1 ms (said in the report).
- an ``experiment`` JSON report: the per-trial table only (no time series), so only Fig. 7c.

Output in ``OUT/``: ``report.md`` (trial | e_max_deg | e_rms_deg | complete | table; a summary
with e_max and e_rms of the first and last complete trial and their reduction factor; links to
the figures) and, drawn headless with Agg:

- ``fig7a_tracking.png``: reference φ_d and angle φ in degrees over the trial time in s, first
  and last trial, with a zoom on the instant of the first trial's largest error;
- ``fig7b_error.png``: tracking error e = φ_d − φ in degrees over time, trials 1, 5 and 20 (those
  in the run; the last trial is added when only one of them is there);
- ``fig7c_convergence.png``: e_max and e_rms in degrees per trial, logarithmic ordinate.

Errors (missing or corrupt bag or JSON, no trial topics) exit with status 2 and one line.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

DEFAULT_SAMPLE_PERIOD = 1e-3  # s, the controller's 1 kHz rate
DEFAULT_TITLE = "Pneumatic joint ILC: convergence report"
ERROR_TRIALS = (1, 5, 20)  # the trials of the paper's Fig. 7b
MSG_PACKAGE = "pneumatic_joint_msgs"
TRIAL_SAMPLE = f"{MSG_PACKAGE}/msg/TrialSample"
TRIAL_RESULT = f"{MSG_PACKAGE}/msg/TrialResult"
RUN_EVENT = f"{MSG_PACKAGE}/msg/RunEvent"
FEEDFORWARD_TABLE = f"{MSG_PACKAGE}/msg/FeedforwardTable"
TOPICS = {"trial_sample": TRIAL_SAMPLE, "trial_result": TRIAL_RESULT, "run_event": RUN_EVENT,
          "feedforward_table": FEEDFORWARD_TABLE}
FIGURES = {"fig7a": "fig7a_tracking.png", "fig7b": "fig7b_error.png",
           "fig7c": "fig7c_convergence.png"}
TABLE_HEADER = ("trial", "e_max_deg", "e_rms_deg", "start_error_deg", "complete", "table")
SERIES_FIELDS = ("reference", "angle", "error", "feedforward_torque", "feedback_torque")

# Figure style: one colour per role, the same in every figure.
_DPI = 150
_FIGSIZE = (8.0, 4.6)  # in
_REFERENCE_STYLE = {"color": "black", "linestyle": "--", "linewidth": 1.2}
_TRIAL_COLORS = ("#d62728", "#ff7f0e", "#2ca02c", "#1f77b4", "#9467bd")  # first … last


class ReportError(RuntimeError):
    """The report cannot be made (missing or unreadable input, nothing to report)."""


# --- data --------------------------------------------------------------------------------------
@dataclass
class TrialSeries:
    """The samples of one trial as recorded, sorted by k (angles in rad, torques in N m)."""

    k: np.ndarray
    reference: np.ndarray
    angle: np.ndarray
    error: np.ndarray
    feedforward_torque: np.ndarray
    feedback_torque: np.ndarray

    def __len__(self) -> int:
        return int(self.k.size)

    def time(self, sample_period: float) -> np.ndarray:
        """Trial time t[k] = k·T_s, s."""
        return self.k * float(sample_period)


@dataclass
class Trial:
    """One trial: its TrialResult (errors in rad) and, from a bag, its samples."""

    trial: int
    e_max: float  # rad
    e_rms: float  # rad
    complete: bool
    trajectory_id: str = ""
    learning: bool | None = None
    samples: int | None = None
    expected_samples: int | None = None
    abort_reason: str = ""
    table_trial: int | None = None
    table_source: str = ""
    has_result: bool = True  # False: no trial_result recorded, figures computed from samples
    series: TrialSeries | None = None
    start_angle_error: float | None = None  # rad, phi_d[0] - phi[0]; None: not known

    @property
    def e_max_deg(self) -> float:
        return math.degrees(self.e_max)

    @property
    def e_rms_deg(self) -> float:
        return math.degrees(self.e_rms)

    @property
    def label(self) -> str:
        return f"trial {self.trial}" + ("" if self.complete else " (incomplete)")


@dataclass
class TrialData:
    """The trials of one run, in trial order, and where they come from."""

    trials: list[Trial]
    source: str = ""
    kind: str = ""  # "bag" or "json"
    trajectory_id: str = ""
    namespace: str = ""
    sample_period: float | None = None  # s; None: no time series
    sample_period_source: str = ""
    info: dict = field(default_factory=dict)  # law, profile, mode, convergence bound …
    notes: list[str] = field(default_factory=list)

    @property
    def has_series(self) -> bool:
        return any(t.series is not None and len(t.series) for t in self.trials)

    def trial(self, number: int) -> Trial | None:
        return next((t for t in self.trials if t.trial == number), None)

    def with_series(self) -> list[Trial]:
        return [t for t in self.trials if t.series is not None and len(t.series)]


# --- JSON --------------------------------------------------------------------------------------
def load_trials_from_json(path: Path | str) -> TrialData:
    """The per-trial table of an ``experiment`` JSON report (no time series)."""
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReportError(f"no such JSON report: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ReportError(f"cannot read JSON report {path}: {exc}") from None
    except json.JSONDecodeError as exc:
        raise ReportError(f"not valid JSON: {path} (line {exc.lineno}, column {exc.colno}: "
                          f"{exc.msg})") from None
    if not isinstance(document, dict) or not isinstance(document.get("trials"), list):
        raise ReportError(f"not an experiment report (no 'trials' list): {path}")
    trials = []
    for i, entry in enumerate(document["trials"]):
        try:
            trials.append(Trial(
                trial=int(entry["trial"]), e_max=math.radians(float(entry["e_max_deg"])),
                e_rms=math.radians(float(entry["e_rms_deg"])),
                complete=_as_bool(entry.get("complete", True)),
                trajectory_id=str(document.get("trajectory_id", "")),
                abort_reason=str(entry.get("abort_reason", "")),
                table_source=str(entry.get("table_source", "")),
                start_angle_error=None if entry.get("start_error_deg") is None
                else math.radians(float(entry["start_error_deg"]))))
        except (TypeError, KeyError, ValueError) as exc:
            raise ReportError(f"bad trial entry {i} in {path}: {type(exc).__name__} "
                              f"{exc}") from None
    if not trials:
        raise ReportError(f"no trials in JSON report {path}")
    trials.sort(key=lambda t: t.trial)
    info = {key: document[key] for key in ("mode", "law", "profile", "convergence_bound")
            if key in document}
    return TrialData(trials=trials, source=str(path), kind="json",
                     trajectory_id=str(document.get("trajectory_id", "")), info=info)


def _as_bool(value) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.lower() in ("true", "false"):
        return value.lower() == "true"
    if isinstance(value, int | float):
        return bool(value)
    raise ValueError(f"'complete' is not a boolean: {value!r}")


# --- bag ---------------------------------------------------------------------------------------
def _normalize_namespace(namespace: str) -> str:
    namespace = (namespace or "").strip().strip("/")
    return f"/{namespace}" if namespace else ""


def _typestore():
    """ROS 2 Jazzy's types plus ours from the installed .msg files (when they are installed).

    A bag written by the recorder or by rosbag2 carries its schemas, which ``AnyReader``
    prefers; this store is the fallback for bags without them.
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory(MSG_PACKAGE)) / "msg"
        types = {}
        for msg in sorted(share.glob("*.msg")):
            type_name = f"{MSG_PACKAGE}/msg/{msg.stem}"
            types.update(get_types_from_msg(msg.read_text(encoding="utf-8"), type_name))
        store.register(types)
    except Exception:  # not installed here: the bag's schemas must do
        pass
    return store


@dataclass
class _Run:
    """One run found in a bag while reading it."""

    trajectory_id: str = ""
    results: dict[int, object] = field(default_factory=dict)
    samples: dict[int, list[tuple]] = field(default_factory=dict)
    last_k: dict[int, int] = field(default_factory=dict)
    max_trial: int = 0
    sample_period: float | None = None
    sample_period_source: str = ""
    table_period: float | None = None
    convergence_bound: float | None = None
    law: str = ""
    events: list[tuple[str, str]] = field(default_factory=list)  # (event, message)

    @property
    def empty(self) -> bool:
        return not self.results and not self.samples

    def trial_numbers(self) -> list[int]:
        return sorted(set(self.results) | set(self.samples))


class _RunSplitter:
    """Assigns the trial messages of a bag (in log-time order) to runs.

    A new run starts with a run_event "started", a message of another trajectory, a trial number
    more than one below the highest seen (one is allowed: a result may be received just after the
    next trial's first sample), a second result for a trial, or a sample of a finished trial
    that starts over (k below the last k seen for it). Without run_event, a run that repeats
    the previous one's trajectory from trial 1 after its trial 1 or 2 is told apart by the
    latter two rules.
    """

    def __init__(self) -> None:
        self.runs: list[_Run] = [_Run()]

    @property
    def current(self) -> _Run:
        return self.runs[-1]

    def _new_run(self) -> None:
        if not self.current.empty:
            self.runs.append(_Run())

    def _enter(self, trajectory_id: str, trial: int) -> _Run:
        run = self.current
        if not run.empty and (trajectory_id != run.trajectory_id or trial < run.max_trial - 1):
            self._new_run()
            run = self.current
        if run.empty:
            run.trajectory_id = trajectory_id  # the data's, also over what run_event announced
        run.max_trial = max(run.max_trial, trial)
        return run

    def event(self, msg) -> None:
        if msg.event == "started":
            self._new_run()
            run = self.current
            run.trajectory_id = msg.trajectory_id
            if msg.sample_period > 0:
                run.sample_period = float(msg.sample_period)
                run.sample_period_source = "run_event"
        self.current.events.append((msg.event, msg.message))

    def table(self, msg) -> None:
        run = self.current
        if run.trajectory_id in ("", msg.trajectory_id):
            if msg.sample_period > 0:
                run.table_period = float(msg.sample_period)
            run.convergence_bound = float(msg.convergence_bound)
            run.law = msg.law

    def sample(self, msg) -> None:
        trial, k = int(msg.trial), int(msg.k)
        run = self.current
        if trial in run.results and k < run.last_k.get(trial, -1):
            self._new_run()  # a finished trial starts over: a new run of the same trajectory
        run = self._enter(msg.trajectory_id, trial)
        run.samples.setdefault(trial, []).append(
            (k, msg.reference, msg.angle, msg.error, msg.feedforward_torque,
             msg.feedback_torque))
        run.last_k[trial] = k

    def result(self, msg) -> None:
        trial = int(msg.trial)
        if trial in self.current.results:
            self._new_run()
        run = self._enter(msg.trajectory_id, trial)
        run.results[trial] = msg


def _series(rows: list[tuple]) -> TrialSeries:
    table = np.array(rows, dtype=float).reshape(-1, 6)
    k = table[:, 0].astype(np.int64)
    # Sorted by k; a k received twice keeps its last value.
    order = np.argsort(k, kind="stable")
    k, table = k[order], table[order]
    last = np.r_[k[1:] != k[:-1], True] if k.size else np.zeros(0, dtype=bool)
    k, table = k[last], table[last]
    return TrialSeries(k, *(table[:, i].copy() for i in range(1, 6)))


def _trials_of(run: _Run, notes: list[str]) -> list[Trial]:
    trials = []
    for number in run.trial_numbers():
        r = run.results.get(number)
        rows = run.samples.get(number)
        series = _series(rows) if rows else None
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
            elif len(series) < trial.samples:
                notes.append(f"trial {number}: {len(series)} of its {trial.samples} samples "
                             "are in the bag")
        else:
            error = series.error
            trial = Trial(trial=number, e_max=float(np.max(np.abs(error))),
                          e_rms=float(np.sqrt(np.mean(error ** 2))), complete=False,
                          start_angle_error=float(error[0]) if series.k[0] == 0 else None,
                          trajectory_id=run.trajectory_id, samples=len(series),
                          abort_reason="no trial_result in the bag", has_result=False,
                          series=series)
            notes.append(f"trial {number}: no trial_result in the bag; e_max and e_rms are "
                         f"computed from its {len(series)} recorded samples")
        trials.append(trial)
    return trials


def _read_bag(bag: Path, namespace: str) -> _RunSplitter:
    from rosbags.highlevel import AnyReader

    splitter = _RunSplitter()
    handlers = {"trial_sample": splitter.sample, "trial_result": splitter.result,
                "run_event": splitter.event, "feedforward_table": splitter.table}
    try:
        with AnyReader([bag], default_typestore=_typestore()) as reader:
            wanted = {f"{namespace}/{name}": name for name in TOPICS}
            present = {c.topic for c in reader.connections}
            if not {f"{namespace}/trial_result", f"{namespace}/trial_sample"} & present:
                raise ReportError(_missing_topics_message(bag, namespace, present))
            connections = []
            for c in reader.connections:
                name = wanted.get(c.topic)
                if name is None:
                    continue
                if c.msgtype != TOPICS[name]:
                    raise ReportError(f"{c.topic} in {bag} is {c.msgtype}, expected "
                                      f"{TOPICS[name]}")
                connections.append(c)
            for connection, _time, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, connection.msgtype)
                handlers[wanted[connection.topic]](msg)
    except ReportError:
        raise
    except Exception as exc:  # whatever the readers raise: the bag is unreadable
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise ReportError(f"cannot read bag {bag}: {detail}") from None
    return splitter


def _missing_topics_message(bag: Path, namespace: str, present: Iterable[str]) -> str:
    others = sorted({t.rsplit("/", 1)[0] or "/ (the root namespace)" for t in present
                     if t.rsplit("/", 1)[-1] in ("trial_result", "trial_sample")})
    where = f"namespace {namespace}" if namespace else "the root namespace"
    message = f"no trial_result or trial_sample topic in {where} of bag {bag}"
    if others:
        message += f"; the bag has them under {', '.join(others)} (use --namespace)"
    return message


def load_trials_from_bag(bag_dir: Path | str, namespace: str = "", *,
                         run: int = -1, sample_period: float | None = None) -> TrialData:
    """The trials of one run recorded in a rosbag2 bag (results and time series).

    Parameters:
        bag_dir: The bag directory (with metadata.yaml and the .mcap files).
        namespace: The joint stack's namespace ("/wrist"); "" for the root namespace.
        run: Which run of the bag, 1-based; negative counts from the end (-1: the last).
        sample_period: Overrides the sample period from the bag, s.
    """
    bag = Path(bag_dir)
    if not bag.exists():
        raise ReportError(f"no such bag: {bag}")
    if bag.is_file() and bag.suffix == ".mcap" and (bag.parent / "metadata.yaml").is_file():
        bag = bag.parent  # the bag's .mcap file was given: read the whole bag
    if not bag.is_dir():
        raise ReportError(f"not a bag directory: {bag}")
    if not (bag / "metadata.yaml").is_file():
        raise ReportError(f"not a rosbag2 bag (no metadata.yaml; an interrupted recording? "
                          f"'ros2 bag reindex' rebuilds it): {bag}")
    namespace = _normalize_namespace(namespace)
    splitter = _read_bag(bag, namespace)
    runs = [r for r in splitter.runs if not r.empty]
    if not runs:
        raise ReportError(f"no trial messages in bag {bag}")
    if not (-len(runs) <= run < 0 or 1 <= run <= len(runs)):
        raise ReportError(f"run {run} not in bag {bag}: it holds {len(runs)} run(s)")
    index = run - 1 if run > 0 else len(runs) + run
    chosen = runs[index]
    notes: list[str] = []
    if len(runs) > 1:
        listing = "; ".join(f"{i}: trajectory {r.trajectory_id}, trials "
                            f"{_ranges(r.trial_numbers())}" for i, r in enumerate(runs, 1))
        notes.append(f"the bag holds {len(runs)} runs ({listing}); this report shows run "
                     f"{index + 1} (choose another with --run)")
    trials = _trials_of(chosen, notes)
    for event, message in chosen.events:
        if event in ("stopped", "aborted"):
            notes.append(f"the run was {event}" + (f": {message}" if message else ""))
    if sample_period is not None:
        if not sample_period > 0:
            raise ReportError(f"sample period must be > 0, got {sample_period}")
        period, period_source = float(sample_period), "given"
    elif chosen.sample_period:
        period, period_source = chosen.sample_period, "run_event"
    elif chosen.table_period:
        period, period_source = chosen.table_period, "feedforward_table"
    else:
        period, period_source = DEFAULT_SAMPLE_PERIOD, "default (no run_event or " \
            "feedforward_table in the bag)"
    info: dict = {}
    if chosen.law:
        info["law"] = chosen.law
    if chosen.convergence_bound is not None:
        info["convergence_bound"] = chosen.convergence_bound
    learning = {t.learning for t in trials if t.learning is not None}
    if len(learning) == 1:
        info["learning"] = learning.pop()
    return TrialData(trials=trials, source=str(bag), kind="bag",
                     trajectory_id=chosen.trajectory_id, namespace=namespace or "/",
                     sample_period=period, sample_period_source=period_source, info=info,
                     notes=notes)


def _ranges(numbers: Sequence[int]) -> str:
    """1, 2, 3, 5 -> '1–3, 5'."""
    parts, start, prev = [], None, None
    for n in [*numbers, None]:
        if start is not None and (n is None or n != prev + 1):
            parts.append(str(start) if start == prev else f"{start}–{prev}")
            start = None
        if n is not None and start is None:
            start = n
        prev = n
    return ", ".join(parts)


# --- figures -----------------------------------------------------------------------------------
def _figure(**kwargs):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=_FIGSIZE, dpi=_DPI, layout="constrained", **kwargs)
    FigureCanvasAgg(fig)
    return fig


def _style(ax, xlabel: str, ylabel: str, title: str) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="major", color="0.82", linewidth=0.7)
    ax.minorticks_on()
    ax.grid(True, which="minor", color="0.92", linewidth=0.5)
    ax.tick_params(which="both", direction="in", top=True, right=True)


def _legend(fig, ax, last: Sequence[str] = ()) -> None:
    """The legend in a row below the axes: it never hides a curve. ``last``: labels put last."""
    pairs = list(zip(*ax.get_legend_handles_labels(), strict=True))
    pairs.sort(key=lambda pair: pair[1] in last)
    handles, labels = [h for h, _ in pairs], [lab for _, lab in pairs]
    fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4),
               frameon=False)


def _color(index: int, count: int) -> str:
    if count <= 1:
        return _TRIAL_COLORS[0]
    if count == 2:
        return (_TRIAL_COLORS[0], _TRIAL_COLORS[3])[index]
    if count == 3:
        return (_TRIAL_COLORS[0], _TRIAL_COLORS[1], _TRIAL_COLORS[3])[index]
    return _TRIAL_COLORS[min(index, len(_TRIAL_COLORS) - 1)]


def _subtitle(data: TrialData) -> str:
    parts = []
    if data.trajectory_id:
        parts.append(f"trajectory {data.trajectory_id}")
    if data.namespace and data.namespace != "/":
        parts.append(data.namespace)
    if data.info.get("law"):
        parts.append(f"law {data.info['law']}")
    return ", ".join(parts)


def tracking_trials(data: TrialData) -> list[Trial]:
    """Fig. 7a's trials: the first and the last with samples."""
    trials = data.with_series()
    return [] if not trials else [trials[0]] if len(trials) == 1 else [trials[0], trials[-1]]


def error_trials(data: TrialData, wanted: Sequence[int] = ERROR_TRIALS) -> list[Trial]:
    """Fig. 7b's trials: those of ``wanted`` with samples; the last one added when only one."""
    have = data.with_series()
    chosen = [t for t in have if t.trial in wanted]
    if len(chosen) < 2 and have and have[-1] not in chosen:
        chosen.append(have[-1])
    if not chosen and have:
        chosen = [have[0]]
    return sorted(chosen, key=lambda t: t.trial)


def figure_tracking(data: TrialData):
    """Fig. 7a: reference and angle (deg) over the trial time (s), first and last trial."""
    trials = tracking_trials(data)
    if not trials:
        return None
    dt = data.sample_period or DEFAULT_SAMPLE_PERIOD
    fig = _figure()
    ax = fig.add_subplot()
    reference = trials[-1].series
    ax.plot(reference.time(dt), np.degrees(reference.reference), label=r"reference $\varphi_d$",
            zorder=3, **_REFERENCE_STYLE)
    for i, t in enumerate(trials):
        ax.plot(t.series.time(dt), np.degrees(t.series.angle), color=_color(i, len(trials)),
                linewidth=1.3, label=rf"angle $\varphi$, {t.label}", zorder=2)
    names = " and ".join(str(t.trial) for t in trials)
    _style(ax, "time t [s]", "angle [deg]",
           f"Fig. 7a: tracking, trial{'s' if len(trials) > 1 else ''} {names}")
    _add_tracking_zoom(ax, trials, dt)
    _legend(fig, ax)
    if _subtitle(data):
        fig.suptitle(_subtitle(data), fontsize="small", color="0.35", x=0.99, ha="right")
    return fig


def _add_tracking_zoom(ax, trials: list[Trial], dt: float) -> None:
    """An inset around the first trial's largest error, where the curves separate.

    The zoom box is a few e_max high around the reference at that instant and as long as the
    reference stays in it (at most a tenth of the trial); the inset goes into the corner of the
    axes with the fewest data points.
    """
    from matplotlib.ticker import MaxNLocator

    first = trials[0].series
    if len(first) < 20:
        return
    error = np.degrees(first.error)
    i = int(np.argmax(np.abs(error)))
    e_peak = abs(float(error[i]))
    reference = trials[-1].series
    time_ref, ref = reference.time(dt), np.degrees(reference.reference)
    full = float(np.ptp(ref))
    if e_peak <= 0 or full <= 0 or e_peak > 0.05 * full:
        return  # nothing to zoom into, or the difference is visible without a zoom
    t_peak = float(first.k[i] * dt)
    center = float(np.interp(t_peak, time_ref, ref))
    half_y = 2.5 * e_peak
    duration = float(time_ref[-1] - time_ref[0])
    inside = np.abs(ref - center) <= half_y
    j = int(np.clip(np.searchsorted(time_ref, t_peak), 0, time_ref.size - 1))
    lo_i, hi_i = j, j
    while lo_i > 0 and inside[lo_i - 1]:
        lo_i -= 1
    while hi_i < time_ref.size - 1 and inside[hi_i + 1]:
        hi_i += 1
    half_x = 1.3 * max(t_peak - time_ref[lo_i], time_ref[hi_i] - t_peak, 10 * dt)
    half_x = min(half_x, 0.05 * duration)
    lo, hi = t_peak - half_x, t_peak + half_x

    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    points = [((t.series.time(dt) - x0) / (x1 - x0),
               (np.degrees(t.series.angle) - y0) / (y1 - y0)) for t in trials]
    points.append(((time_ref - x0) / (x1 - x0), (ref - y0) / (y1 - y0)))
    box = ((lo - x0) / (x1 - x0), (center - half_y - y0) / (y1 - y0),
           (hi - x0) / (x1 - x0), (center + half_y - y0) / (y1 - y0))
    width, height = 0.36, 0.38
    corners = [(0.62, 0.05), (0.62, 0.53), (0.03, 0.05), (0.03, 0.53)]  # room for its title

    def crowding(corner) -> float:
        cx, cy = corner
        margin = 0.03
        count = sum(int(np.count_nonzero((px > cx - margin) & (px < cx + width + margin)
                                         & (py > cy - margin) & (py < cy + height + margin)))
                    for px, py in points)
        overlaps_box = not (box[2] < cx or box[0] > cx + width or box[3] < cy
                            or box[1] > cy + height)
        return count + (1e9 if overlaps_box else 0)

    cx, cy = min(corners, key=crowding)
    inset = ax.inset_axes([cx, cy, width, height])
    inset.plot(time_ref, ref, **_REFERENCE_STYLE)
    for n, t in enumerate(trials):
        inset.plot(t.series.time(dt), np.degrees(t.series.angle),
                   color=_color(n, len(trials)), linewidth=1.3)
    inset.set_xlim(lo, hi)
    inset.set_ylim(center - half_y, center + half_y)
    inset.grid(True, color="0.85", linewidth=0.6)
    inset.tick_params(labelsize="x-small", direction="in")
    inset.xaxis.set_major_locator(MaxNLocator(4))
    inset.yaxis.set_major_locator(MaxNLocator(4))
    inset.set_title(f"zoom: max |e| of trial {trials[0].trial} ({e_peak:.3g}°) at "
                    f"t = {t_peak:.2f} s", fontsize="x-small")
    ax.indicate_inset_zoom(inset, edgecolor="0.35")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def figure_error(data: TrialData, wanted: Sequence[int] = ERROR_TRIALS):
    """Fig. 7b: tracking error (deg) over the trial time (s) for trials 1, 5 and 20."""
    trials = error_trials(data, wanted)
    if not trials:
        return None
    dt = data.sample_period or DEFAULT_SAMPLE_PERIOD
    fig = _figure()
    ax = fig.add_subplot()
    ax.axhline(0.0, color="black", linewidth=0.8)
    for i, t in enumerate(trials):
        ax.plot(t.series.time(dt), np.degrees(t.series.error), color=_color(i, len(trials)),
                linewidth=1.2, label=rf"{t.label}: $e_{{max}}$ = {t.e_max_deg:.3g}°")
    names = ", ".join(str(t.trial) for t in trials)
    _style(ax, "time t [s]", r"tracking error $e = \varphi_d - \varphi$ [deg]",
           f"Fig. 7b: tracking error, trials {names}")
    _legend(fig, ax)
    if _subtitle(data):
        fig.suptitle(_subtitle(data), fontsize="small", color="0.35", x=0.99, ha="right")
    return fig


def figure_convergence(data: TrialData):
    """Fig. 7c: e_max and e_rms (deg) per trial on a logarithmic ordinate."""
    from matplotlib.ticker import (
        FuncFormatter,
        LogFormatterSciNotation,
        LogLocator,
        MaxNLocator,
        MultipleLocator,
    )

    if not data.trials:
        return None
    fig = _figure()
    ax = fig.add_subplot()
    number = np.array([t.trial for t in data.trials])
    complete = np.array([t.complete for t in data.trials])
    values = []
    incomplete_label = "incomplete trial"
    for name, attr, marker, color in ((r"$e_{max}$ = max |e|", "e_max_deg", "o",
                                       _TRIAL_COLORS[0]),
                                      (r"$e_{rms}$ = RMS of e", "e_rms_deg", "s",
                                       _TRIAL_COLORS[3])):
        value = np.array([getattr(t, attr) for t in data.trials])
        positive = value > 0  # a zero has no place on a log axis
        values.append(value[positive])
        ax.plot(number[positive], value[positive], color=color, linewidth=1.2, marker=marker,
                markersize=4.5, label=name)
        hollow = positive & ~complete
        if hollow.any():
            ax.plot(number[hollow], value[hollow], linestyle="none", marker=marker,
                    markersize=9, markerfacecolor="none", markeredgecolor="black",
                    markeredgewidth=1.0, label=incomplete_label)
            incomplete_label = "_nolegend_"  # once in the legend
    ax.set_yscale("log")
    _style(ax, "trial j", "tracking error [deg]",
           "Fig. 7c: max and RMS tracking error per trial (log scale)")
    positive = np.concatenate(values) if values else np.zeros(0)
    decades = np.log10(positive.max() / positive.min()) if positive.size else 0.0
    if positive.size and positive.min() >= 1e-3 and positive.max() <= 1e4:
        ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _pos: f"{y:g}"))  # 0.01, 0.1, 1
    else:
        ax.yaxis.set_major_formatter(LogFormatterSciNotation())  # 10^-5 …
    ax.yaxis.set_minor_locator(LogLocator(base=10, subs=np.arange(2, 10)))
    # Few decades have few major ticks: label minor ones too (all below one decade, else 2, 5).
    labelled = range(2, 10) if decades < 1.0 else (2, 5) if decades < 2.0 else ()
    ax.yaxis.set_minor_formatter(FuncFormatter(
        lambda y, _pos: f"{y:g}" if y > 0 and round(y / 10 ** math.floor(math.log10(y)))
        in labelled else ""))
    span = int(number.max() - number.min()) if number.size else 0
    if span <= 25:
        ax.xaxis.set_major_locator(MultipleLocator(1 if span <= 12 else 2))
        ax.xaxis.set_minor_locator(MultipleLocator(1))
    else:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlim(number.min() - 0.5, number.max() + 0.5)
    _legend(fig, ax, last=("incomplete trial",))
    if _subtitle(data):
        fig.suptitle(_subtitle(data), fontsize="small", color="0.35", x=0.99, ha="right")
    return fig


# --- Markdown ----------------------------------------------------------------------------------
def _number(value: float) -> str:
    """Degrees with four decimals; small values (below 0.01°) in scientific notation."""
    if value == 0 or abs(value) >= 0.01 or not math.isfinite(value):
        return f"{value:.4f}"
    return f"{value:.3e}"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _table_cell(t: Trial) -> str:
    if not t.table_source:
        return "—"
    if t.table_trial:
        return f"{t.table_source} (trial {t.table_trial})"
    return t.table_source


def _complete_cell(t: Trial) -> str:
    if t.complete:
        return "yes"
    return f"no ({t.abort_reason})" if t.abort_reason else "no"


def markdown_table(trials: Iterable[Trial]) -> list[str]:
    lines = ["| " + " | ".join(TABLE_HEADER) + " |", "|---:|---:|---:|---:|:---|:---|"]
    for t in trials:
        start = "—" if t.start_angle_error is None else _number(math.degrees(t.start_angle_error))
        cells = (str(t.trial), _number(t.e_max_deg), _number(t.e_rms_deg), start,
                 _complete_cell(t), _table_cell(t))
        lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return lines


def _factor(first: float, last: float) -> str:
    if last > 0:
        return f"{first / last:.3g}×"
    return "∞" if first > 0 else "—"


def summary(data: TrialData) -> dict:
    """First and last (complete) trial's e_max and e_rms in degrees and the reduction factors."""
    pool = [t for t in data.trials if t.complete] or data.trials
    first, last = pool[0], pool[-1]
    return {"first": first.trial, "last": last.trial, "complete_only": pool is not data.trials,
            "e_max_first_deg": first.e_max_deg, "e_max_last_deg": last.e_max_deg,
            "e_max_reduction": first.e_max / last.e_max if last.e_max > 0 else math.inf,
            "e_rms_first_deg": first.e_rms_deg, "e_rms_last_deg": last.e_rms_deg,
            "e_rms_reduction": first.e_rms / last.e_rms if last.e_rms > 0 else math.inf}


def _summary_lines(data: TrialData) -> list[str]:
    s = summary(data)
    first, last = s["first"], s["last"]
    which = "complete trial" if s["complete_only"] else "trial"
    lines = [f"First {which}: {first}; last {which}: {last}.", "",
             f"| | e(trial {first}) [deg] | e(trial {last}) [deg] | reduction "
             f"e({first}) / e({last}) |", "|:---|---:|---:|---:|"]
    for name in ("e_max", "e_rms"):
        f, la = s[f"{name}_first_deg"], s[f"{name}_last_deg"]
        lines.append(f"| {name} | {_number(f)} | {_number(la)} | {_factor(f, la)} |")
    best = min([t for t in data.trials if t.complete] or data.trials, key=lambda t: t.e_max)
    lines += ["", f"Smallest e_max: {_number(best.e_max_deg)}° in {which} {best.trial}."]
    incomplete = [t.trial for t in data.trials if not t.complete]
    if incomplete:
        lines += ["", f"Incomplete trials (not used by the learning): {_ranges(incomplete)}."]
    return lines


def _run_lines(data: TrialData) -> list[str]:
    rows = [("source", f"{data.kind} `{data.source}`" if data.kind else data.source)]
    if data.namespace:
        rows.append(("namespace", f"`{data.namespace}`"))
    if data.trajectory_id:
        rows.append(("trajectory id", f"`{data.trajectory_id}`"))
    for key in ("mode", "profile", "law", "learning"):
        if key in data.info:
            value = data.info[key]
            rows.append((key, ("on" if value else "off") if isinstance(value, bool)
                         else str(value)))
    if "convergence_bound" in data.info:
        rows.append(("convergence bound sup|Q(1 − L G e^{jωv})|",
                     f"{float(data.info['convergence_bound']):.4g}"))
    rows.append(("trials", f"{len(data.trials)} ({_ranges([t.trial for t in data.trials])})"))
    if data.sample_period is not None and data.has_series:
        rows.append(("sample period", f"{data.sample_period * 1e3:.4g} ms "
                                      f"({data.sample_period_source})"))
    return ["| | |", "|:---|:---|", *(f"| {_cell(a)} | {_cell(b)} |" for a, b in rows)]


def _save(fig, path: Path) -> None:
    try:
        fig.savefig(path, dpi=_DPI)
    except OSError as exc:
        raise ReportError(f"cannot write {path}: {exc}") from None


def write_report(data: TrialData, out_dir: Path | str, title: str = DEFAULT_TITLE) -> Path:
    """Write ``report.md`` and the figures into ``out_dir`` (created); returns report.md."""
    if not data.trials:
        raise ReportError("no trials to report")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f"cannot create output directory {out}: {exc}") from None
    figures = {}
    if data.has_series:
        figures["fig7a"] = (figure_tracking(data),
                            "Fig. 7a: reference and angle, first and last trial")
        figures["fig7b"] = (figure_error(data), "Fig. 7b: tracking error over time")
    figures["fig7c"] = (figure_convergence(data), "Fig. 7c: e_max and e_rms per trial (log)")
    written = {}
    for key, (fig, caption) in figures.items():
        if fig is None:
            continue
        _save(fig, out / FIGURES[key])
        written[key] = caption

    lines = [f"# {title}", "", "## Run", "", *_run_lines(data), "", "## Summary", "",
             *_summary_lines(data), "", "## Trials", "",
             "Errors in degrees; e_max = max |e|, e_rms = RMS of e over the trial "
             "(e = φ_d − φ). Table: the ILC feedforward table applied.", "",
             *markdown_table(data.trials), "", "## Figures", ""]
    for key, caption in written.items():
        lines += [f"### {caption}", "", f"![{caption}]({FIGURES[key]})", "",
                  f"File: [{FIGURES[key]}]({FIGURES[key]})", ""]
    if not data.has_series:
        lines += ["Figures 7a and 7b need the time series of a bag (trial_sample); "
                  "this source has none.", ""]
    if data.notes:
        lines += ["## Notes", "", *(f"- {_cell(n)}" for n in data.notes), ""]
    path = out / "report.md"
    try:
        path.write_text("\n".join(lines), encoding="utf-8")
    except OSError as exc:
        raise ReportError(f"cannot write {path}: {exc}") from None
    return path


def parse_markdown_table(text: str) -> list[dict]:
    """The trial rows of a report.md as dicts of strings (the inverse of the table writer)."""
    lines = text.splitlines()
    header = "| " + " | ".join(TABLE_HEADER) + " |"
    try:
        start = lines.index(header) + 2
    except ValueError:
        return []
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        cells = [c.strip().replace("\\|", "|")
                 for c in _split_row(line.strip().strip("|"))]
        rows.append(dict(zip(TABLE_HEADER, cells, strict=True)))
    return rows


def _split_row(row: str) -> list[str]:
    cells, current, escaped = [], "", False
    for ch in row:
        if ch == "|" and not escaped:
            cells.append(current)
            current = ""
        else:
            current += ch
        escaped = ch == "\\" and not escaped
    cells.append(current)
    return cells


# --- command line ------------------------------------------------------------------------------
def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="report", description="Convergence report (table and Fig. 7a–c) of a run, from a "
        "rosbag2 bag of the recorder or an experiment JSON report.")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--bag", type=Path, metavar="DIR", help="rosbag2 bag directory")
    source.add_argument("--json", type=Path, metavar="FILE", help="experiment JSON report")
    parser.add_argument("--output", type=Path, required=True, metavar="DIR",
                        help="directory for report.md and the PNG figures (created)")
    parser.add_argument("--namespace", default="",
                        help="namespace of the joint stack in the bag, e.g. /wrist")
    parser.add_argument("--run", type=int, default=-1,
                        help="run of the bag, 1-based; negative from the end (default: last)")
    parser.add_argument("--sample-period", type=float, metavar="S",
                        help="sample period in s (default: from the bag, else 0.001)")
    parser.add_argument("--title", default=DEFAULT_TITLE, help="title of report.md")
    args = parser.parse_args(argv)
    if args.json is not None and (args.namespace or args.run != -1
                                  or args.sample_period is not None):
        parser.error("--namespace, --run and --sample-period apply to --bag only")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        if args.bag is not None:
            data = load_trials_from_bag(args.bag, args.namespace, run=args.run,
                                        sample_period=args.sample_period)
        else:
            data = load_trials_from_json(args.json)
        path = write_report(data, args.output, title=args.title)
    except ReportError as exc:
        print(f"report: error: {exc}", file=sys.stderr)
        return 2
    s = summary(data)
    print(f"report: {len(data.trials)} trials; e_max {s['e_max_first_deg']:.4g}° (trial "
          f"{s['first']}) -> {s['e_max_last_deg']:.4g}° (trial {s['last']}); {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
