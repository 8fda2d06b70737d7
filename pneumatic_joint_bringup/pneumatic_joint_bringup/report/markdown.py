"""The report's Markdown, ``report.md``: the run, a summary, the table of trials, the figures.

The table has one row per trial (trial | e_max_deg | e_rms_deg | start_error_deg | complete |
table); the summary gives e_max and e_rms of the first and last complete trial and their
reduction factor; the figures (``figures``) are written next to it and linked.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.figures import (
    FIGURES,
    figure_convergence,
    figure_error,
    figure_tracking,
    save_figure,
)
from pneumatic_joint_bringup.report.trials import (
    Trial,
    TrialData,
    convergence_summary,
    trial_ranges,
)

DEFAULT_TITLE = "Pneumatic joint ILC: convergence report"
TABLE_HEADER = ("trial", "e_max_deg", "e_rms_deg", "start_error_deg", "complete", "table")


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
    """The lines of the table of ``trials``, one row each (errors in degrees)."""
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


def _summary_lines(data: TrialData) -> list[str]:
    s = convergence_summary(data)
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
        lines += ["", "Incomplete trials (not used by the learning): "
                      f"{trial_ranges(incomplete)}."]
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
    rows.append(("trials",
                 f"{len(data.trials)} ({trial_ranges([t.trial for t in data.trials])})"))
    if data.sample_period is not None and data.has_series:
        rows.append(("sample period", f"{data.sample_period * 1e3:.4g} ms "
                                      f"({data.sample_period_source})"))
    return ["| | |", "|:---|:---|", *(f"| {_cell(a)} | {_cell(b)} |" for a, b in rows)]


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
        save_figure(fig, out / FIGURES[key])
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
