"""The trials of an ``experiment`` JSON report: its per-trial table, no time series."""

from __future__ import annotations

import json
import math
from pathlib import Path

from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.trials import Trial, TrialData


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
    trials = trials_of_entries(document["trials"], str(document.get("trajectory_id", "")),
                               str(path))
    info = {key: document[key] for key in ("mode", "law", "profile", "convergence_bound")
            if key in document}
    return TrialData(trials=trials, source=str(path), kind="json",
                     trajectory_id=str(document.get("trajectory_id", "")), info=info)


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

