"""Time and peak memory of one ILC update per law and trial length, with growth exponents."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np

from pneumatic_joint_control.joint_controller import ControllerGains
from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_ilc.learner import build_learning

SIZES = (1_000, 10_000, 100_000)
LAWS = ("p", "pd", "feedback", "norm_optimal")


def run(_seconds: float) -> dict:
    profile, gains = default_profile(), ControllerGains()
    rng = np.random.default_rng(0)
    rows, figures = [("law", "N", "ms (best of 3)", "peak MiB")], {"laws": {}}
    baseline = []
    for n in SIZES:  # baseline: one FFT of the same length
        x = rng.standard_normal(n)
        t0 = time.perf_counter()
        np.fft.rfft(x, 2 * n)
        baseline.append((time.perf_counter() - t0) * 1e3)
    figures["baseline_fft_ms"] = dict(zip(map(str, SIZES), baseline, strict=True))
    for name in LAWS:
        law, _, _ = build_learning(profile, gains, 1e-3, name, {})
        times, peaks = [], []
        for n in SIZES:
            u, e, fb = (rng.standard_normal(n) * s for s in (0.1, 1e-3, 0.1))
            best = np.inf
            for _ in range(3):
                t0 = time.perf_counter()
                law.update(u, e, fb)
                best = min(best, time.perf_counter() - t0)
            tracemalloc.start()
            law.update(u, e, fb)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            times.append(best * 1e3)
            peaks.append(peak / 2**20)
            rows.append((name, n, round(best * 1e3, 2), round(peak / 2**20, 2)))
        logn = np.log(SIZES)
        figures["laws"][name] = {
            "ms": dict(zip(map(str, SIZES), times, strict=True)),
            "peak_mib": dict(zip(map(str, SIZES), peaks, strict=True)),
            "time_exponent": round(float(np.polyfit(logn[1:], np.log(times[1:]), 1)[0]), 2),
            "memory_exponent": round(float(np.polyfit(logn, np.log(peaks), 1)[0]), 2)}
    rows.append(("exponents (time, memory)", "", "", ""))
    for name in LAWS:
        f = figures["laws"][name]
        rows.append((name, "", f["time_exponent"], f["memory_exponent"]))
    figures["goals"] = {"p_type_ms_at_10000": 20, "time_exponent_max": "N log N (~1.1)",
                        "memory_exponent_max": 1.0}
    figures["table"] = rows
    return figures
