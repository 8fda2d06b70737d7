"""The report of a robot run: per joint the single joint's report, and the robot's summary.

A robot report JSON (``experiment_config.robot_report``) has per joint its trial rows, and a
robot's bag every joint's samples (``bag_reader``, ``joint=``); each joint gets the report of a
single joint in ``<out>/<joint>/`` (its table and Fig. 7a-c; 7c only from the JSON), and
``<out>/report.md`` sums them up: a row per joint (first and last trial's e_max, the ratio)
and the convergence of all joints in one figure.
"""

from __future__ import annotations

from pathlib import Path

from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.figures import figure_robot_convergence, save_figure
from pneumatic_joint_bringup.report.json_reader import trials_of_entries
from pneumatic_joint_bringup.report.markdown import write_report
from pneumatic_joint_bringup.report.trials import TrialData

ROBOT_FIGURE = "robot_convergence.png"


def joint_trial_data(document: dict, where: str = "robot report") -> list[tuple[str, TrialData]]:
    """Per joint (robot order) its name and trials, from a robot report's contents."""
    joints = document.get("joints") if isinstance(document, dict) else None
    if not isinstance(joints, list) or not joints:
        raise ReportError(f"not a robot report (no 'joints' list): {where}")
    info = {key: document[key] for key in ("mode", "law") if key in document}
    return [(str(joint["name"]), TrialData(
        trials=trials_of_entries(joint["trials"], str(joint.get("trajectory_id", "")),
                                 f"{where}, joint {joint['name']}"),
        source=where, kind="json", trajectory_id=str(joint.get("trajectory_id", "")),
        info={**info, "profile": joint.get("profile", "")}))
        for joint in joints]


def write_robot_report(document: dict, out_dir: Path | str, title: str,
                       joints: list[tuple[str, TrialData]] | None = None) -> Path:
    """Write every joint's report and the robot's ``report.md``; returns report.md.

    Args:
        document: The robot report (its joints' profiles and loads, and their trials).
        out_dir: Where the reports go.
        title: The reports' title.
        joints: Per joint its name and trials (from the run's bag, with time series); None:
            the document's trials.
    """
    out = Path(out_dir)
    if joints is None:
        joints = joint_trial_data(document, str(out))
    for name, data in joints:
        write_report(data, out / name, title=f"{title}: joint {name}")
    fig = figure_robot_convergence(joints)
    save_figure(fig, out / ROBOT_FIGURE)
    profiles = {j["name"]: j for j in document["joints"]}
    lines = [f"# {title}", "", f"Robot `{document.get('robot', '')}`, law "
             f"`{document.get('law', '')}`, {document.get('mode', '')} mode. Errors in degrees; "
             "e_max = max |e| over a trial; ratio = first trial's e_max / last trial's.", "",
             "| joint | profile | load peak [N m] | e_max trial 1 | e_max last | ratio | "
             "complete |", "|---|---|---:|---:|---:|---:|---:|"]
    for name, data in joints:
        first, last = data.trials[0], data.trials[-1]
        ratio = first.e_max / last.e_max if last.e_max > 0 else float("inf")
        lines.append(
            f"| [{name}]({name}/report.md) | {profiles[name].get('profile', '')} | "
            f"{profiles[name].get('load_peak_nm', 0.0):.2f} | {first.e_max_deg:.4f} | "
            f"{last.e_max_deg:.4f} (trial {last.trial}) | {ratio:.1f}x | "
            f"{sum(t.complete for t in data.trials)}/{len(data.trials)} |")
    lines += ["", f"![Convergence of every joint]({ROBOT_FIGURE})", ""]
    path = out / "report.md"
    try:
        path.write_text("\n".join(lines))
    except OSError as exc:
        raise ReportError(f"cannot write {path}: {exc}") from None
    return path
