"""Stacks side by side: 1, 2, 4 and 6 namespaced lockstep joint stacks at once.

Each stack is plant + controller + ilc. Aggregate and per-stack steps per second are compared
with the rclpy ping-pong between two processes, measured before and after in the same run.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from bench.benchmark import Benchmark
from bench.pingpong import ping_pong_rate
from bench.ros_session import ros_session, start_sine
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient

COUNTS = (1, 2, 4, 6)
REST_TIME = 0.1  # s: the trials start soon, the measurement sees the trial, not the rest
DT = 1e-3
SETTLE = 3.0  # s after the trials started: discovery and the ILCs' start-up are over


class SimTimes:
    """The latest simulated time of each namespace, from its ``clock`` (``""``: ``/clock``).

    The clock comes every 10th step: a step counter that costs the loops less than following the
    1 kHz states.
    """

    def __init__(self, context, namespaces: list[str]) -> None:
        self.node = Node("bench_scale", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.latest = dict.fromkeys(namespaces, 0.0)
        for ns in namespaces:
            self.node.create_subscription(Clock, f"{ns}/clock",
                                          lambda msg, ns=ns: self._on_clock(ns, msg), 10)

    def _on_clock(self, ns: str, msg: Clock) -> None:
        self.latest[ns] = msg.clock.sec + msg.clock.nanosec * 1e-9

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def spin_until_all_past(self, sim_time: dict[str, float], timeout: float) -> None:
        end = time.monotonic() + timeout
        while any(self.latest[ns] < t for ns, t in sim_time.items()):
            if time.monotonic() > end:
                raise TimeoutError(f"stacks stalled: {self.latest}")
            self.executor.spin_once(timeout_sec=0.05)

    def rates(self, seconds: float) -> np.ndarray:
        """Steps per second of each namespace in 1 s windows for ``seconds`` (at least one).

        Returns:
            One row per window, one column per namespace (in the order given).
        """
        rows = []
        for _ in range(max(1, round(seconds))):
            t0, s0 = time.monotonic(), dict(self.latest)
            self.spin_for(1.0)
            wall = time.monotonic() - t0
            rows.append([(self.latest[ns] - s0[ns]) / DT / wall for ns in self.latest])
        return np.array(rows)

    def destroy(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def stacks_rates(context, count: int, seconds: float, log_dir: Path,
                 ilc: bool = True) -> np.ndarray:
    """Steps per second of ``count`` namespaced lockstep stacks running at once.

    Args:
        context: The rclpy context of the session.
        count: How many stacks.
        seconds: How long to count, s (1 s windows).
        log_dir: Where the nodes' output goes.
        ilc: Whether each stack has its ILC (else plant + controller).

    Returns:
        One row per 1 s window, one column per stack.
    """
    namespaces = [f"/joint{i + 1}" for i in range(count)]
    stacks = {ns: JointStack(ExperimentConfig(mode="lockstep", rest_time=REST_TIME), log_dir,
                             namespace=ns, ilc=ilc) for ns in namespaces}
    clients = {ns: StackClient(context, ns) for ns in namespaces}
    times = SimTimes(context, namespaces)
    try:
        for ns in namespaces:
            start_sine(stacks[ns], clients[ns], ilc=ilc)
        times.spin_for(0.5)
        times.spin_until_all_past({ns: t + 2 * REST_TIME for ns, t in times.latest.items()},
                                  60)
        times.spin_for(SETTLE)
        return times.rates(seconds)
    finally:
        times.destroy()
        for ns in namespaces:
            clients[ns].destroy()
            stacks[ns].stop()


def run(seconds: float) -> dict:
    measure = min(seconds, 5.0)
    points = []
    with ros_session() as (context, tmp):
        pp_before = ping_pong_rate(context, measure)
        for count in COUNTS:
            rates = stacks_rates(context, count, measure, tmp)
            total = rates.sum(axis=1)
            points.append({"stacks": count, "aggregate_steps_per_s": round(float(total.mean())),
                           "aggregate_1s_windows": [round(x) for x in total],
                           "per_stack_steps_per_s": [round(x) for x in rates.mean(axis=0)]})
        pp_after = ping_pong_rate(context, measure)
    pp = 0.5 * (pp_before + pp_after)
    single = points[0]["aggregate_steps_per_s"]
    rows = [("stacks (plant+controller+ilc)", "steps/s, all", "1 s windows", "per stack",
             "all / ping-pong", "all / 1 stack")]
    rows.append(("rclpy ping-pong (baseline)", round(pp), f"{pp_before:.0f}, {pp_after:.0f}",
                 "", 1.0, ""))
    for p in points:
        per, windows = p["per_stack_steps_per_s"], p["aggregate_1s_windows"]
        p["per_stack_median"] = round(float(np.median(per)))
        p["ratio_to_ping_pong"] = round(p["aggregate_steps_per_s"] / pp, 3)
        p["ratio_to_one_stack"] = round(p["aggregate_steps_per_s"] / single, 3)
        p["real_time_factor_per_stack"] = round(p["per_stack_median"] * DT, 3)
        rows.append((f"{p['stacks']}", p["aggregate_steps_per_s"],
                     f"{min(windows)}-{max(windows)}",
                     f"{p['per_stack_median']} ({min(per)}-{max(per)})",
                     p["ratio_to_ping_pong"], p["ratio_to_one_stack"]))
    return {"ping_pong_round_trips_per_s": {"before": round(pp_before),
                                            "after": round(pp_after), "mean": round(pp)},
            "measure_s": measure, "settle_s": SETTLE, "points": points, "tables": [rows]}


BENCHMARK = Benchmark(
    run=run,
    measures=f"{', '.join(map(str, COUNTS))} lockstep stacks (plant + controller + ilc each) "
    "in namespaces /joint1, /joint2, … at once, each running a learning-free sine; "
    f"{SETTLE:.0f} s after every trial started, the steps of each stack's clock in 1 s "
    "windows for `--seconds` (at most 5 s). Aggregate: all stacks' steps per second (mean, "
    "and the range of the 1 s windows); per stack: the median (min–max) of the stacks' mean "
    "rates.",
    baseline="An rclpy ping-pong between two processes (round trips per second), measured "
    "before and after the stacks; the ratios are the aggregate over the mean of the two and "
    "over the aggregate of one stack.")
