"""The trials of one run recorded in a rosbag2 bag (MCAP, as the ``recorder`` writes it).

The bag holds ``trial_result`` and ``trial_sample`` of one stack, in the root namespace or
under a namespace; the report is of one joint (of a robot of several: the one chosen). Read
with ``rosbags`` (our interfaces come from the bag's own schemas, or from the installed
``pneumatic_joint_msgs`` when a bag has none). A bag may hold several runs
(``run_splitter``); the report shows the last one unless another is chosen. The sample period,
needed for the time axis, comes from the caller, else the run's ``run_event`` or
``feedforward_table``, else the controller's default 1 ms (said in the report).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from types import SimpleNamespace

from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.run_splitter import RunSplitter, trials_of
from pneumatic_joint_bringup.report.trials import DEFAULT_SAMPLE_PERIOD, TrialData, trial_ranges
from pneumatic_joint_msgs.msg import RunEvent

MSG_PACKAGE = "pneumatic_joint_msgs"
TRIAL_SAMPLE = f"{MSG_PACKAGE}/msg/TrialSample"
TRIAL_RESULT = f"{MSG_PACKAGE}/msg/TrialResult"
RUN_EVENT = f"{MSG_PACKAGE}/msg/RunEvent"
FEEDFORWARD_TABLE = f"{MSG_PACKAGE}/msg/FeedforwardTable"
TOPICS = {"trial_sample": TRIAL_SAMPLE, "trial_result": TRIAL_RESULT, "run_event": RUN_EVENT,
          "feedforward_table": FEEDFORWARD_TABLE}
#: The fields of the messages that hold one value per joint (a TrialSample's: per sample).
PER_JOINT_FIELDS = frozenset((
    "reference", "angle", "error", "feedforward_torque", "feedback_torque", "e_max", "e_rms",
    "table_trial", "table_source", "start_angle_error", "start_velocity", "convergence_bound",
    "delay"))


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


def _joint_view(msg, joint: int | None):
    """A message as the message of its joint ``joint``: its per-joint fields indexed.

    A TrialSample chunk's per-joint fields become the joint's values of its ``count`` samples
    (they are sample-major: sample i of joint j at ``[i * joints + j]``).
    ``joint`` None: the one joint of a robot of one (a message of more is refused).
    """
    fields = {name: getattr(msg, name) for name in msg.__dataclass_fields__}
    samples = int(fields.get("count", 1))  # a TrialSample's samples; other messages' one
    for name in PER_JOINT_FIELDS & fields.keys():
        values = fields[name]
        if samples < 1 or len(values) % samples:
            raise ReportError(f"a trial_sample has {len(values)} values of '{name}' for "
                              f"{samples} samples: not count × joints")
        joints = len(values) // samples
        if joint is None and joints > 1:
            raise ReportError(f"it is a robot's bag ({joints} values of '{name}'): "
                              "choose a joint (--joint)")
        index = 0 if joint is None else joint
        if index >= joints:
            raise ReportError(f"a message has {joints} values of '{name}', no joint "
                              f"{index}")
        fields[name] = values[index::joints] if "count" in fields else values[index]
    return SimpleNamespace(**fields)


def _read_bag(bag: Path, namespace: str, joint: int | None = None) -> RunSplitter:
    from rosbags.highlevel import AnyReader

    splitter = RunSplitter()
    roles = dict(zip(TOPICS, (splitter.sample, splitter.result, splitter.event, splitter.table),
                     strict=True))
    handlers = {name: (lambda msg, handle=handle: handle(_joint_view(msg, joint)))
                for name, handle in roles.items()}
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
                         run: int = -1, sample_period: float | None = None,
                         joint: int | None = None) -> TrialData:
    """The trials of one run recorded in a rosbag2 bag (results and time series).

    Parameters:
        bag_dir: The bag directory (with metadata.yaml and the .mcap files).
        namespace: The joint stack's namespace ("/wrist"); "" for the root namespace.
        run: Which run of the bag, 1-based; negative counts from the end (-1: the last).
        sample_period: Overrides the sample period from the bag, s.
        joint: The trials of the joint of this index, in the robot's order. None: the one
            joint of a robot of one (a bag of a robot of more is refused, naming ``--joint``).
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
    splitter = _read_bag(bag, namespace, joint)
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
                            f"{trial_ranges(r.trial_numbers())}" for i, r in enumerate(runs, 1))
        notes.append(f"the bag holds {len(runs)} runs ({listing}); this report shows run "
                     f"{index + 1} (choose another with --run)")
    trials = trials_of(chosen, notes)
    for event, message in chosen.events:
        if event in (RunEvent.STOPPED, RunEvent.ABORTED):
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

