"""Realtime loop timing: the plant's 1 kHz loop and the controller's answers to it.

The baseline is a bare absolute-deadline 1 kHz loop, run alone before each of three rounds and
beside the stack.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from bench.bare_loop import BareLoop
from bench.benchmark import Benchmark, Goal
from bench.machine import CpuShares, ProcessCpu
from bench.ros_session import ros_session, start_sine
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.msg import LoopTiming
from pneumatic_joint_runtime.realtime_loop import LATE_FACTOR

ROUNDS = 3  # bare loop, then the stack, three times: the load here changes by the minute


def _window_p99(periods: np.ndarray, window: int = 1000) -> float:
    """Median over 1 s windows of the window's p99, s.

    This is the estimator of the nodes' 1 s loop_timing reports, so that the baseline and the
    controller compare alike.
    """
    count = max(1, periods.size // window)
    return float(np.median([np.percentile(w, 99) for w in np.array_split(periods, count)]))


def _stats(periods: np.ndarray) -> dict:
    ms = periods * 1e3
    return {"cycles": int(ms.size), "p50_ms": round(float(np.percentile(ms, 50)), 3),
            "p99_ms": round(_window_p99(periods) * 1e3, 3),
            "p99_pooled_ms": round(float(np.percentile(ms, 99)), 3),
            "p999_ms": round(float(np.percentile(ms, 99.9)), 3),
            "max_ms": round(float(ms.max()), 3),
            "late_fraction": round(float(np.mean(periods > LATE_FACTOR * 1e-3)), 5)}


def _window_stats(windows: list[LoopTiming]) -> dict:
    cycles = sum(w.cycles for w in windows)
    return {"cycles": cycles, "windows": len(windows),
            "p50_ms": round(float(np.median([w.period_p50 for w in windows])) * 1e3, 3),
            "p99_ms": round(float(np.median([w.period_p99 for w in windows])) * 1e3, 3),
            "max_ms": round(max(w.period_max for w in windows) * 1e3, 3),
            "late_fraction": round(sum(w.late_cycles for w in windows) / cycles, 5)}


def stack_timing(stack, client: StackClient,
                 seconds: float) -> tuple[list[LoopTiming], np.ndarray, dict, dict]:
    """Loop timing of a started realtime stack running a sine, and of a bare loop beside it.

    Args:
        stack: The stack's node processes (``processes``, ``check_running``), just started.
        client: Its client (on the stack's topics).
        seconds: How long to measure, s.

    Returns:
        The loop_timing windows of the plant and the controller running a trial, the periods of
        the bare loop (run beside them in a process of its own), the machine's CPU shares
        meanwhile and the CPU share of each node process (by name).
    """
    windows: list[LoopTiming] = []
    client.node.create_subscription(LoopTiming, "loop_timing", windows.append, 100)
    start_sine(stack, client, False, repetitions=10)
    beside, cpu = BareLoop(seconds), CpuShares()
    nodes = ProcessCpu({p.name: p.pid for p in stack.processes})
    windows.clear()
    t0 = time.monotonic()
    client.spin_until(lambda: time.monotonic() - t0 > seconds, seconds + 30, "timing",
                      stack.check_running)
    node_shares = nodes.read()
    return [w for w in windows if w.cycles], beside.periods(), cpu.read(), node_shares


def realtime_windows(context, seconds: float,
                     log_dir: Path) -> tuple[list[LoopTiming], np.ndarray, dict, dict]:
    """Loop timing of a realtime plant + controller and of a bare loop beside them, for ``seconds``.

    Returns:
        What :func:`stack_timing` returns.
    """
    stack = JointStack(ExperimentConfig(mode="realtime"), log_dir, ilc=False)
    client = StackClient(context)
    try:
        return stack_timing(stack, client, seconds)
    finally:
        client.destroy()
        stack.stop()


def _late_command_fraction(windows: list[LoopTiming]) -> float:
    """Share of the plant's steps integrated with a late command over ``windows``.

    The plant counts them since its start.
    """
    plant = [w for w in windows if w.loop == "plant"]
    if len(plant) < 2:
        return float("nan")
    steps = sum(w.cycles for w in plant[1:])
    return round((plant[-1].late_commands - plant[0].late_commands) / steps, 5)


def timing_rounds(seconds: float, measure=realtime_windows) -> dict:
    """The bare loop alone, then a stack with the bare loop beside it, :data:`ROUNDS` times.

    Args:
        seconds: The whole measurement, s: ``seconds`` / ROUNDS a round (bare loop and stack
            alike).
        measure: Measures a stack: ``measure(context, seconds, log_dir)`` returns what
            :func:`stack_timing` returns.

    Returns:
        ``bare``, ``beside``: the bare loop's periods alone and beside the stack (the rounds'
        joined); ``windows``: every round's loop_timing windows; ``rounds``: per round its
        figures.
    """
    share = seconds / ROUNDS
    bare, beside, windows, rounds = [], [], [], []
    with ros_session() as (context, tmp):
        for _ in range(ROUNDS):
            cpu = CpuShares()
            bare.append(BareLoop(share).periods())
            cpu_bare = cpu.read()
            got, periods, cpu_stack, cpu_nodes = measure(context, share, tmp)
            beside.append(periods)
            windows += got
            ctl = [w for w in got if w.loop == "controller"]
            rounds.append({"bare_p99_ms": round(_window_p99(bare[-1]) * 1e3, 3),
                           "beside_p99_ms": round(_window_p99(periods) * 1e3, 3),
                           "controller": _window_stats(ctl),
                           "late_command_fraction": _late_command_fraction(got),
                           "cpu_shares_bare_alone": cpu_bare, "cpu_shares_stack": cpu_stack,
                           "cpu_share_per_process": cpu_nodes})
    return {"bare": np.concatenate(bare), "beside": np.concatenate(beside), "windows": windows,
            "rounds": rounds}


def run(seconds: float) -> dict:
    measured = timing_rounds(seconds)
    windows, rounds = measured["windows"], measured["rounds"]
    base, near = _stats(measured["bare"]), _stats(measured["beside"])
    controller = _window_stats([w for w in windows if w.loop == "controller"])
    plant = _window_stats([w for w in windows if w.loop == "plant"])
    rows = [("realtime 1 kHz loop", "p50 ms", "p99 ms", "max ms", "late", "p99 / bare")]
    for name, f in (("bare loop, alone (baseline)", base),
                    ("bare loop, beside the stack", near),
                    ("controller (plant running)", controller),
                    ("plant (controller running)", plant)):
        rows.append((name, f["p50_ms"], f["p99_ms"], f["max_ms"], f["late_fraction"],
                     round(f["p99_ms"] / base["p99_ms"], 2)))
    per_round = [("round", "p99 ms: bare alone", "beside", "controller", "controller late",
                  "controller / alone", "late commands", "CPU: plant", "controller",
                  "others' busy", "steal")]
    for i, r in enumerate(rounds, 1):
        per_round.append((i, r["bare_p99_ms"], r["beside_p99_ms"], r["controller"]["p99_ms"],
                          r["controller"]["late_fraction"],
                          round(r["controller"]["p99_ms"] / r["bare_p99_ms"], 2),
                          r["late_command_fraction"], r["cpu_share_per_process"]["plant"],
                          r["cpu_share_per_process"]["controller"],
                          r["cpu_shares_bare_alone"]["busy"], r["cpu_shares_stack"]["steal"]))
    return {"bare_loop": base, "bare_loop_beside_stack": near, "controller_loop": controller,
            "plant_loop": plant, "rounds": rounds,
            "p99_ratio": round(controller["p99_ms"] / base["p99_ms"], 3),
            "p99_ratio_to_beside": round(controller["p99_ms"] / near["p99_ms"], 3),
            # each round's stack counts from its own start: the mean of the rounds
            "late_command_fraction": round(float(np.mean(
                [r["late_command_fraction"] for r in rounds])), 5),
            "tables": [rows, per_round]}


BENCHMARK = Benchmark(
    run=run,
    measures=f"{ROUNDS} rounds of `--seconds` / {ROUNDS} each: a realtime "
    "stack (plant + controller, every thread SCHED_FIFO if the machine allows) runs a sine, "
    "and the loop periods are read from the nodes' 1 s `loop_timing` windows: the plant's "
    "wall-clock loop and, for the controller, the time between two states arriving (it has no "
    "clock of its own: the plant's period plus the delivery's jitter). p99 is the median over "
    "the 1 s windows of each window's p99, max and late are pooled; late: a period longer "
    f"than {LATE_FACTOR} × the 1 ms one. What the learning needs is measured by the plant: "
    "late commands, the share of its steps integrated with an older command than the one "
    "due. Per round, "
    "others' busy is the CPUs' busy share while the bare loop ran alone (other people's "
    "processes), steal the host's share while the stack ran.",
    baseline="A bare absolute-deadline 1 kHz loop (the stack's own `RealtimeLoop` with an empty "
    "cycle) in a process of its own, scheduled as the nodes are: alone before each round, and "
    "beside the stack during it (the same load, none of the stack's processes), p99 by the "
    "same windowed estimator; the ratio is a loop's p99 over the bare loop's alone.",
    goals=(Goal("controller p99 ≤ 1.2 × the bare loop alone", ("p99_ratio",), 1.2),
           Goal("controller late cycles ≤ 0.5 %", ("controller_loop", "late_fraction"),
                0.005, percent=True)))
