"""The report of a run: per joint its report, and the run's summary.

A run's JSON report (``experiment_config.report``) has per joint its trial rows, and the
run's bag every joint's samples (``bag_reader``, ``joint=``); each joint gets its report
(``markdown``) in ``<out>/<joint>/`` (its table and Fig. 7a-c; 7c only from the JSON), and
``<out>/report.md`` sums them up: a row per joint (first and last trial's e_max, the ratio)
and the convergence of all joints in one figure.
"""

from __future__ import annotations

from pathlib import Path

from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.figures import figure_robot_convergence, save_figure
from pneumatic_joint_bringup.report.json_reader import joint_trial_data
from pneumatic_joint_bringup.report.markdown import write_report as write_joint_report
from pneumatic_joint_bringup.report.trials import TrialData

CONVERGENCE_FIGURE = "convergence.png"


def write_report(document: dict, out_dir: Path | str, title: str,
                 joints: list[tuple[str, TrialData]] | None = None) -> Path:
    """Write every joint's report and the run's ``report.md``; returns report.md.

    Args:
        document: The run's report (its joints' profiles and loads, and their trials).
        out_dir: Where the reports go.
        title: The reports' title.
        joints: Per joint its name and trials (from the run's bag, with time series); None:
            the document's trials.
    """
    out = Path(out_dir)
    if joints is None:
        joints = joint_trial_data(document, str(out))
    for name, data in joints:
        write_joint_report(data, out / name, title=f"{title}: joint {name}")
    fig = figure_robot_convergence(joints)
    save_figure(fig, out / CONVERGENCE_FIGURE)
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
    lines += ["", f"![Convergence of every joint]({CONVERGENCE_FIGURE})", ""]
    path = out / "report.md"
    try:
        path.write_text("\n".join(lines))
    except OSError as exc:
        raise ReportError(f"cannot write {path}: {exc}") from None
    return path
