"""Node-level benchmarks: lockstep throughput and realtime loop timing, with baselines."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import UInt64

from bench.bare_loop import BareLoop
from bench.machine import CpuShares
from bench.pingpong import QOS
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient, own_domain
from pneumatic_joint_msgs.msg import LoopTiming
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_runtime.realtime_loop import LATE_FACTOR


@contextmanager
def ros_session():
    """A ROS domain of its own (in the environment, for the node processes), a temporary
    directory for their logs and an rclpy context on the domain: yields (context, path)."""
    with own_domain(), tempfile.TemporaryDirectory() as tmp:
        context = rclpy.Context()
        rclpy.init(context=context)
        try:
            yield context, Path(tmp)
        finally:
            rclpy.shutdown(context=context)


def start_sine(stack: JointStack, client: StackClient, ilc: bool, repetitions: int = 1) -> None:
    """Wait for the stack, then start a learning-free 100 s sine (longer than any measurement)."""
    client.wait_ready(ilc=ilc, timeout=120, check=stack.check_running)
    response = client.start_run(RunTrajectory.Request(
        preset="sine", parameters=[0.3, 0.2, 20.0], repetitions=repetitions, learning=False),
        check=stack.check_running)
    if not response.accepted:
        raise RuntimeError(f"run_trajectory rejected: {response.message}")


def ping_pong_rate(context, seconds: float) -> float:
    """Round trips per second between this process and a pong process."""
    pong = subprocess.Popen([sys.executable, "-m", "bench.pingpong"], env=os.environ.copy(),
                            cwd=Path(__file__).resolve().parents[1])
    node = rclpy.create_node("bench_ping", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    pub = node.create_publisher(UInt64, "ping", QOS)
    count = [0]

    def on_pong(msg: UInt64) -> None:
        count[0] += 1
        pub.publish(UInt64(data=msg.data + 1))

    node.create_subscription(UInt64, "pong", on_pong, QOS)
    try:
        while count[0] == 0:  # until matched both ways
            pub.publish(UInt64(data=0))
            executor.spin_once(timeout_sec=0.1)
        start, t0 = count[0], time.monotonic()
        while time.monotonic() - t0 < seconds:
            executor.spin_once(timeout_sec=0.1)
        return (count[0] - start) / (time.monotonic() - t0)
    finally:
        executor.shutdown()
        node.destroy_node()
        pong.send_signal(signal.SIGINT)
        pong.wait(10)


def lockstep_rate(context, seconds: float, ilc: bool, log_dir: Path) -> float:
    """Closed-loop steps per second of a lockstep stack running a long learning-free sine."""
    stack = JointStack(ExperimentConfig(mode="lockstep"), log_dir, ilc=ilc)
    client = StackClient(context)
    try:
        start_sine(stack, client, ilc)
        t_end = time.monotonic() + 1.0  # past the start of the run
        client.spin_until(lambda: time.monotonic() > t_end, 5, "the run to start")
        client.watch_states()  # the step counter (one more subscriber, as in any stack)
        client.spin_until(lambda: client.last_step > 0, 5, "states")
        s0, t0 = client.last_step, time.monotonic()
        client.spin_until(lambda: time.monotonic() - t0 > seconds, seconds + 30, "steps")
        return (client.last_step - s0) / (time.monotonic() - t0)
    finally:
        client.destroy()
        stack.stop()


def run_lockstep(seconds: float) -> dict:
    with ros_session() as (context, tmp):  # the baseline before and after: the load drifts
        pp_before = ping_pong_rate(context, min(seconds, 10.0))
        two = lockstep_rate(context, seconds, False, tmp)
        three = lockstep_rate(context, seconds, True, tmp)
        pp_after = ping_pong_rate(context, min(seconds, 10.0))
    pp = 0.5 * (pp_before + pp_after)
    return {"ping_pong_round_trips_per_s": round(pp),
            "ping_pong_before_after": [round(pp_before), round(pp_after)],
            "lockstep_steps_per_s": round(two),
            "lockstep_with_ilc_steps_per_s": round(three),
            "ratio_to_ping_pong": round(two / pp, 3),
            "ratio_with_ilc_to_ping_pong": round(three / pp, 3),
            "real_time_factor_with_ilc": round(three / 1000.0, 2),
            "goals": {"ratio_to_ping_pong_min": 0.5},
            "table": [("lockstep", "per s", "/ ping-pong", ""),
                      ("rclpy ping-pong (baseline)", round(pp), 1.0,
                       f"before {pp_before:.0f}, after {pp_after:.0f}"),
                      ("plant + controller", round(two), round(two / pp, 2), ""),
                      ("plant + controller + ilc", round(three), round(three / pp, 2), "")]}


REALTIME_ROUNDS = 3  # bare loop, then the stack, three times: the load here changes by the minute


def _window_p99(periods: np.ndarray, window: int = 1000) -> float:
    """Median over 1 s windows of the window's p99, s: the estimator of the nodes' 1 s
    loop_timing reports, so that the baseline and the controller compare alike."""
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


def realtime_windows(context, seconds: float,
                     log_dir: Path) -> tuple[list[LoopTiming], np.ndarray, dict]:
    """The loop_timing windows of a realtime plant + controller running a trial for
    ``seconds``, the periods of a bare loop run beside them in a process of its own, and the
    machine's CPU shares meanwhile."""
    windows: list[LoopTiming] = []
    stack = JointStack(ExperimentConfig(mode="realtime"), log_dir, ilc=False)
    client = StackClient(context)
    client.node.create_subscription(LoopTiming, "loop_timing", windows.append, 100)
    try:
        start_sine(stack, client, False, repetitions=10)
        beside, cpu = BareLoop(seconds), CpuShares()
        windows.clear()
        t0 = time.monotonic()
        client.spin_until(lambda: time.monotonic() - t0 > seconds, seconds + 30, "timing")
        return [w for w in windows if w.cycles], beside.periods(), cpu.read()
    finally:
        client.destroy()
        stack.stop()


def _late_command_fraction(windows: list[LoopTiming]) -> float:
    """Share of the plant's steps integrated with a late command over ``windows`` (the plant
    counts them since its start)."""
    plant = [w for w in windows if w.loop == "plant"]
    if len(plant) < 2:
        return float("nan")
    steps = sum(w.cycles for w in plant[1:])
    return round((plant[-1].late_commands - plant[0].late_commands) / steps, 5)


def run_realtime(seconds: float) -> dict:
    share = seconds / REALTIME_ROUNDS
    bare, beside, windows, rounds = [], [], [], []
    with ros_session() as (context, tmp):
        for _ in range(REALTIME_ROUNDS):
            cpu = CpuShares()
            bare.append(BareLoop(share).periods())
            cpu_bare = cpu.read()
            got, periods, cpu_stack = realtime_windows(context, share, tmp)
            beside.append(periods)
            windows += got
            ctl = [w for w in got if w.loop == "controller"]
            rounds.append({"bare_p99_ms": round(_window_p99(bare[-1]) * 1e3, 3),
                           "beside_p99_ms": round(_window_p99(periods) * 1e3, 3),
                           "controller": _window_stats(ctl),
                           "late_command_fraction": _late_command_fraction(got),
                           "cpu_shares_bare_alone": cpu_bare, "cpu_shares_stack": cpu_stack})
    base, near = _stats(np.concatenate(bare)), _stats(np.concatenate(beside))
    controller = _window_stats([w for w in windows if w.loop == "controller"])
    plant = _window_stats([w for w in windows if w.loop == "plant"])
    rows = [("realtime 1 kHz loop", "p50 ms", "p99 ms", "max ms", "late", "p99 / bare")]
    for name, f in (("bare loop, alone (baseline)", base),
                    ("bare loop, beside the stack", near),
                    ("controller (plant running)", controller),
                    ("plant (controller running)", plant)):
        rows.append((name, f["p50_ms"], f["p99_ms"], f["max_ms"], f["late_fraction"],
                     round(f["p99_ms"] / base["p99_ms"], 2)))
    rows.append(("rounds: p99 ms bare alone, beside,", "controller", "ctl late",
                 "ctl / alone", "late commands", "others' busy", "steal"))
    for i, r in enumerate(rounds, 1):
        rows.append((f"  {i}: {r['bare_p99_ms']}, {r['beside_p99_ms']}", r["controller"]["p99_ms"],
                     r["controller"]["late_fraction"],
                     round(r["controller"]["p99_ms"] / r["bare_p99_ms"], 2),
                     r["late_command_fraction"],
                     r["cpu_shares_bare_alone"]["busy"], r["cpu_shares_stack"]["steal"]))
    return {"bare_loop": base, "bare_loop_beside_stack": near, "controller_loop": controller,
            "plant_loop": plant, "rounds": rounds,
            "p99_ratio": round(controller["p99_ms"] / base["p99_ms"], 3),
            "p99_ratio_to_beside": round(controller["p99_ms"] / near["p99_ms"], 3),
            # each round's stack counts from its own start: the mean of the rounds
            "late_command_fraction": round(float(np.mean(
                [r["late_command_fraction"] for r in rounds])), 5),
            "goals": {"p99_ratio_max": 1.2, "late_fraction_max": 0.005},
            "note": f"{REALTIME_ROUNDS} rounds of (bare loop alone, then the stack with a bare "
                    "loop in a process beside it); p99: median of 1 s windows (the nodes' "
                    "loop_timing windows; the same estimator for the bare loops), late: "
                    "pooled; late = period > 1.5 ms; late commands: the plant's steps "
                    "integrated with an older command than the one due; others' busy: the "
                    "CPUs' busy share while the bare loop ran alone (other people's processes), "
                    "steal: the host's share while the stack ran",
            "table": rows}
