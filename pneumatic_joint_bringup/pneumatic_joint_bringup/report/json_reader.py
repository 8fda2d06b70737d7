"""The trials of an ``experiment`` JSON report: per joint its table, no time series."""

from __future__ import annotations

import json
import math
from pathlib import Path

from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.trials import Trial, TrialData


def load_trials_from_json(path: Path | str, joint: int | None = None) -> TrialData:
    """The per-trial table of joint ``joint`` (robot order) of an ``experiment`` JSON report.

    ``joint`` None: the one joint of a run of one (a report of more is refused). No time
    series: a report holds the trials' figures only.
    """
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
    joints = joint_trial_data(document, str(path))
    if joint is None and len(joints) > 1:
        raise ReportError(f"{path} has {len(joints)} joints: choose a joint (--joint)")
    index = 0 if joint is None else joint
    if not 0 <= index < len(joints):
        raise ReportError(f"no joint {index} in {path}: it has {len(joints)} (0-based)")
    return joints[index][1]


def joint_trial_data(document, where: str) -> list[tuple[str, TrialData]]:
    """Per joint (robot order) its name and trials, from a report's contents.

    Raises:
        ReportError: not a report (no ``joints`` list of entries with a ``name`` and
            ``trials``), or a bad trial row.
    """
    joints = document.get("joints") if isinstance(document, dict) else None
    if not isinstance(joints, list) or not joints or not all(
            isinstance(j, dict) and isinstance(j.get("trials"), list) and "name" in j
            for j in joints):
        raise ReportError(f"not an experiment report (no 'joints' list with each joint's "
                          f"'name' and 'trials'): {where}")
    info = {key: document[key] for key in ("mode", "law") if key in document}
    data = []
    for joint in joints:
        trajectory_id = str(joint.get("trajectory_id", ""))
        more = {key: joint[key] for key in ("profile", "convergence_bound") if key in joint}
        data.append((str(joint["name"]), TrialData(
            trials=trials_of_entries(joint["trials"], trajectory_id,
                                     f"{where}, joint {joint['name']}"),
            source=where, kind="json", trajectory_id=trajectory_id, info={**info, **more})))
    return data


def trials_of_entries(entries, trajectory_id: str, where: str) -> list[Trial]:
    """The trials of a report's ``trials`` rows (errors in degrees), sorted by number."""
    trials = []
    for i, entry in enumerate(entries):
        try:
            trials.append(Trial(
                trial=int(entry["trial"]), e_max=math.radians(float(entry["e_max_deg"])),
                e_rms=math.radians(float(entry["e_rms_deg"])),
                complete=_as_bool(entry.get("complete", True)),
                trajectory_id=trajectory_id,
                abort_reason=str(entry.get("abort_reason", "")),
                table_source=str(entry.get("table_source", "")),
                start_angle_error=None if entry.get("start_error_deg") is None
                else math.radians(float(entry["start_error_deg"]))))
        except (TypeError, KeyError, ValueError) as exc:
            raise ReportError(f"bad trial entry {i} in {where}: {type(exc).__name__} "
                              f"{exc}") from None
    if not trials:
        raise ReportError(f"no trials in JSON report {where}")
    trials.sort(key=lambda t: t.trial)
    return trials


def _as_bool(value) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.lower() in ("true", "false"):
        return value.lower() == "true"
    if isinstance(value, int | float):
        return bool(value)
    raise ValueError(f"'complete' is not a boolean: {value!r}")

