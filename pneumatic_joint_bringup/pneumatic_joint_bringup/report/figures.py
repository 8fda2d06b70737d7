"""The report's figures, the paper's Fig. 7a–c, drawn headless with Agg.

- Fig. 7a: reference φ_d and angle φ in degrees over the trial time in s, first and last
  trial, with a zoom on the instant of the first trial's largest error;
- Fig. 7b: tracking error e = φ_d − φ in degrees over time, trials 1, 5 and 20 (those in the
  run) and always the first and the last trial;
- Fig. 7c: e_max and e_rms in degrees per trial, logarithmic ordinate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.trials import DEFAULT_SAMPLE_PERIOD, Trial, TrialData

ERROR_TRIALS = (1, 5, 20)  # the trials of the paper's Fig. 7b
# The figures' file names in the report directory.
FIGURES = {"fig7a": "fig7a_tracking.png", "fig7b": "fig7b_error.png",
           "fig7c": "fig7c_convergence.png"}

# Figure style: one colour per role, the same in every figure.
_DPI = 150
_FIGSIZE = (8.0, 4.6)  # in
_REFERENCE_STYLE = {"color": "black", "linestyle": "--", "linewidth": 1.2}
_TRIAL_COLORS = ("#d62728", "#ff7f0e", "#2ca02c", "#1f77b4", "#9467bd")  # first … last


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
    """Fig. 7b's trials: those of ``wanted`` with samples, and the first and the last."""
    have = data.with_series()
    chosen = [t for i, t in enumerate(have) if t.trial in wanted or i in (0, len(have) - 1)]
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
    reference stays in it (at most a tenth of the trial); the inset goes where no data is (see
    :func:`_free_place`).
    """
    from matplotlib.ticker import MaxNLocator

    first = trials[0].series
    if first.samples < 20:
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
    curves = [(t.series.time(dt), np.degrees(t.series.angle)) for t in trials]
    curves.append((time_ref, ref))
    place = _free_place(ax, curves, (lo, center - half_y, hi, center + half_y))
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    inset = ax.inset_axes(place)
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


#: The inset's largest and smallest size, in axes fractions (width, height).
INSET_SIZE, INSET_MIN_SIZE = (0.36, 0.38), (0.24, 0.26)


def _free_place(ax, curves, zoom_box) -> list[float]:
    """Where in ``ax`` an inset covers none of ``curves`` nor the ``zoom_box`` (data units).

    Returns [x, y, width, height] in axes fractions: the largest inset (down to
    ``INSET_MIN_SIZE``) at the first free place on a grid over the axes, room left above it
    for its title. Where no place is free, the ordinate is extended upwards by a free band that
    takes the inset.
    """
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    # At most ~2,000 points a curve: a thousandth of the axes apart, closer than the margin.
    points = [((t[::stride] - x0) / (x1 - x0), (y[::stride] - y0) / (y1 - y0))
              for t, y in curves for stride in [max(1, t.size // 2000)]]
    bx0, by0, bx1, by1 = zoom_box
    box = ((bx0 - x0) / (x1 - x0), (by0 - y0) / (y1 - y0),
           (bx1 - x0) / (x1 - x0), (by1 - y0) / (y1 - y0))
    margin, title = 0.02, 0.07

    def free(x: float, y: float, w: float, h: float) -> bool:
        if not (box[2] < x - margin or box[0] > x + w + margin or box[3] < y - margin
                or box[1] > y + h + title):
            return False
        return not any(np.any((px > x - margin) & (px < x + w + margin)
                              & (py > y - margin) & (py < y + h + title))
                       for px, py in points)

    w, h = INSET_SIZE
    while w >= INSET_MIN_SIZE[0] - 1e-9:
        for y in np.arange(0.03, 1.0 - h - title + 1e-9, 0.03):
            for x in np.arange(0.03, 1.0 - w - 0.02 + 1e-9, 0.03):
                if free(x, y, w, h):
                    return [float(x), float(y), w, h]
        w, h = 0.85 * w, 0.85 * h
    # No room: a band above the data, as high as the inset and its title, takes it.
    w, h = INSET_SIZE
    share = h + title + 2 * margin  # of the new ordinate's span
    ax.set_ylim(y0, y1 + (y1 - y0) * share / (1.0 - share))
    return [1.0 - w - 0.02, 1.0 - h - title, w, h]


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


def figure_robot_convergence(joints: Sequence[tuple[str, TrialData]]):
    """e_max (deg) per trial of every joint of a robot, one curve per joint (log ordinate)."""
    if not joints:
        return None
    fig = _figure()
    ax = fig.add_subplot()
    for name, data in joints:
        number = [t.trial for t in data.trials if t.e_max_deg > 0]
        value = [t.e_max_deg for t in data.trials if t.e_max_deg > 0]
        ax.plot(number, value, linewidth=1.2, marker="o", markersize=3.5, label=name)
    from matplotlib.ticker import MaxNLocator

    ax.set_yscale("log")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    _style(ax, "trial j", "max tracking error e_max [deg]",
           "Convergence of every joint: e_max per trial (log scale)")
    _legend(fig, ax)
    return fig


def save_figure(fig, path: Path) -> None:
    """Write ``fig`` as a PNG file at ``path``."""
    try:
        fig.savefig(path, dpi=_DPI)
    except OSError as exc:
        raise ReportError(f"cannot write {path}: {exc}") from None
