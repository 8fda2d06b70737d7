"""Robot realtime loop timing: the six-joint robot's plant loop and its controller's answers.

As the realtime benchmark (:mod:`bench.realtime`), for one plant + controller pair serving
every joint of cobot6 (a robot of six joints); the baseline is the bare absolute-deadline 1 kHz
loop, alone before each of three rounds and beside the robot.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench.benchmark import Benchmark, Goal
from bench.realtime import (
    ROUNDS,
    _stats,
    _window_stats,
    stack_timing,
    timing_rounds,
)
from bench.robot_stack import robot_stack
from pneumatic_joint_bringup.stack import StackClient
from pneumatic_joint_runtime.realtime_loop import LATE_FACTOR

ROBOT = "cobot6"
MIN_SECONDS = 30.0  # s: the shortest measurement, whatever --seconds says
NODES = ("plant", "controller")


def robot_windows(context, seconds: float, log_dir: Path):
    """Loop timing of the realtime robot and of a bare loop beside it, for ``seconds``.

    Returns:
        What :func:`bench.realtime.stack_timing` returns.
    """
    stack = robot_stack(ROBOT, "realtime", log_dir)
    client = StackClient(context)
    try:
        return stack_timing(stack, client, seconds)
    finally:
        client.destroy()
        stack.stop()


def run(seconds: float) -> dict:
    measure = max(seconds, MIN_SECONDS)
    measured = timing_rounds(measure, robot_windows)
    windows, rounds = measured["windows"], measured["rounds"]
    base, near = _stats(measured["bare"]), _stats(measured["beside"])
    controller = _window_stats([w for w in windows if w.loop == "controller"])
    plant = _window_stats([w for w in windows if w.loop == "plant"])
    cpu = {name: round(float(np.mean([r["cpu_share_per_process"][name] for r in rounds])), 3)
           for name in NODES}
    rows = [("cobot6 realtime 1 kHz loop", "p50 ms", "p99 ms", "max ms", "late", "p99 / bare",
             "CPU share")]
    for name, f, share in (("bare loop, alone (baseline)", base, ""),
                           ("bare loop, beside the robot", near, ""),
                           ("controller, 6 joints (plant running)", controller,
                            cpu["controller"]),
                           ("plant, 6 joints (controller running)", plant, cpu["plant"])):
        rows.append((name, f["p50_ms"], f["p99_ms"], f["max_ms"], f["late_fraction"],
                     round(f["p99_ms"] / base["p99_ms"], 2), share))
    per_round = [("round", "p99 ms: bare alone", "beside", "controller", "controller / alone",
                  "late commands", "CPU: plant", "controller", "others' busy", "steal")]
    for i, r in enumerate(rounds, 1):
        per_round.append((i, r["bare_p99_ms"], r["beside_p99_ms"], r["controller"]["p99_ms"],
                          round(r["controller"]["p99_ms"] / r["bare_p99_ms"], 2),
                          r["late_command_fraction"],
                          r["cpu_share_per_process"]["plant"],
                          r["cpu_share_per_process"]["controller"],
                          r["cpu_shares_bare_alone"]["busy"], r["cpu_shares_stack"]["steal"]))
    return {"robot": ROBOT, "measure_s": measure, "bare_loop": base,
            "bare_loop_beside_robot": near, "controller_loop": controller, "plant_loop": plant,
            "rounds": rounds, "p99_ratio": round(controller["p99_ms"] / base["p99_ms"], 3),
            "p99_ratio_to_beside": round(controller["p99_ms"] / near["p99_ms"], 3),
            # each round's robot counts from its own start: the mean of the rounds
            "late_command_fraction": round(float(np.mean(
                [r["late_command_fraction"] for r in rounds])), 5),
            "cpu_share_per_process": cpu, "tables": [rows, per_round]}


BENCHMARK = Benchmark(
    run=run,
    measures=f"The six-joint robot ({ROBOT}) in realtime at 1 kHz, no learning: one "
    "plant + controller pair serving all its joints (every thread SCHED_FIFO if the machine "
    f"allows) runs a sine on every joint, in {ROUNDS} rounds of `--seconds` / {ROUNDS} each, "
    f"at least {MIN_SECONDS:.0f} s in all. As in the realtime benchmark: the loop periods are read "
    "from the nodes' 1 s `loop_timing` windows (p99: the median over the windows of each "
    f"window's p99; late: a period longer than {LATE_FACTOR} × the 1 ms one), and late "
    "commands are the share of the plant's steps integrated with an older command than the "
    "one due (the mean of the rounds). CPU share: each node process's user + system CPU time "
    "over the wall time of the measurement (/proc/<pid>/stat; 1.0 is one CPU), the mean of "
    "the rounds.",
    baseline="The realtime benchmark's: a bare absolute-deadline 1 kHz loop (the stack's own "
    "`RealtimeLoop` with an empty cycle) in a process of its own, scheduled as the nodes are, "
    "alone before each round and beside the robot during it; the ratio is a loop's p99 over "
    "the bare loop's alone.",
    goals=(Goal("plant late commands ≤ 0.5 %", ("late_command_fraction",), 0.005,
                percent=True),
           Goal("controller p99 ≤ 1.2 × the bare loop alone", ("p99_ratio",), 1.2)))
