"""Time and peak memory of one ILC update per law and trial length, with growth exponents."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np

from bench.benchmark import Benchmark, Goal
from pneumatic_joint_control.joint_controller import ControllerGains
from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_ilc.learner import build_learning

SIZES = (1_000, 10_000, 100_000)
LAWS = ("p", "pd", "feedback", "norm_optimal")


def run(_seconds: float) -> dict:
    profile, gains = default_profile(), ControllerGains()
    rng = np.random.default_rng(0)
    rows, figures = [("law", "N", "ms (best of 3)", "peak MiB", "ms / FFT")], {"laws": {}}
    baseline = []
    for n in SIZES:  # baseline: an FFT of the trial zero-padded to twice its length
        x = rng.standard_normal(n)
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            np.fft.rfft(x, 2 * n)
            best = min(best, time.perf_counter() - t0)
        baseline.append(best * 1e3)
        rows.append(("FFT of 2N points (baseline)", n, round(best * 1e3, 3), "", 1.0))
    figures["baseline_fft_ms"] = dict(zip(map(str, SIZES), baseline, strict=True))
    for name in LAWS:
        law, _, _ = build_learning(profile, gains, 1e-3, name, {})
        times, peaks = [], []
        for n, fft_ms in zip(SIZES, baseline, strict=True):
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
            rows.append((name, n, round(best * 1e3, 2), round(peak / 2**20, 2),
                         round(best * 1e3 / fft_ms, 1)))
        logn = np.log(SIZES)
        figures["laws"][name] = {
            "ms": dict(zip(map(str, SIZES), times, strict=True)),
            "peak_mib": dict(zip(map(str, SIZES), peaks, strict=True)),
            "time_exponent": round(float(np.polyfit(logn[1:], np.log(times[1:]), 1)[0]), 2),
            "memory_exponent": round(float(np.polyfit(logn, np.log(peaks), 1)[0]), 2)}
    exponents = [("law", "time exponent", "memory exponent")]
    for name in LAWS:
        f = figures["laws"][name]
        exponents.append((name, f["time_exponent"], f["memory_exponent"]))
    figures["tables"] = [rows, exponents]
    return figures


# The slope of N log N on log-log axes between N = 1e4 and 1e5: 1 + log10(ln 1e5 / ln 1e4).
N_LOG_N_EXPONENT = 1.1

BENCHMARK = Benchmark(
    run=run,
    measures="The time (best of 3) and the peak memory (tracemalloc) of one update of each "
    "learning law (1 ms samples) on trials of N = "
    + ", ".join(f"{n:,}" for n in SIZES) + " samples of random input, error and feedback; "
    "the growth exponents are the slopes of log time (N = 10,000 to 100,000, where fixed "
    "costs no longer count) and log memory (all N) over log N.",
    baseline="An FFT of the trial zero-padded to 2N points (numpy, best of 3), the operation "
    "the lifted model's convolutions are built on; the ratio is an update's time over it.",
    goals=(Goal("P-type update at N = 10,000 ≤ 20 ms", ("laws", "p", "ms", "10000"), 20),
           *(Goal(f"{law} time exponent ≤ {N_LOG_N_EXPONENT} (N log N)",
                  ("laws", law, "time_exponent"), N_LOG_N_EXPONENT) for law in LAWS),
           *(Goal(f"{law} memory exponent ≤ 1 (N)", ("laws", law, "memory_exponent"), 1.0)
             for law in LAWS)))
