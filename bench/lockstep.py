"""Lockstep throughput: closed-loop steps per second of the node processes.

The baseline is an rclpy ping-pong between two processes, measured before and after in the same
run. The cost of the stream messages' MACs (run membership) is the plant + controller's rate
with them against without (``authenticate: false``), measured in the same run in
``MAC_ROUNDS`` pairs of short runs, the order alternating (off-on, on-off, ...), so that a
drift of the machine's load falls on both; the cost is the median of the pairs' ratios.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from bench.benchmark import Benchmark, Goal
from bench.pingpong import ping_pong_rate
from bench.ros_session import ros_session, start_sine
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient

#: Pairs of runs without and with the MACs.
MAC_ROUNDS = 4


def lockstep_rate(context, seconds: float, ilc: bool, log_dir: Path,
                  authenticate: bool = True) -> float:
    """Closed-loop steps per second of a lockstep stack running a long learning-free sine.

    ``authenticate`` false: its nodes send and check no MAC.
    """
    stack = JointStack(ExperimentConfig(mode="lockstep"), log_dir, ilc=ilc,
                       authenticate=authenticate)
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


def run(seconds: float) -> dict:
    with ros_session() as (context, tmp):  # the baseline before and after: the load drifts
        pp_before = ping_pong_rate(context, min(seconds, 10.0))
        two = lockstep_rate(context, seconds, False, tmp)
        pairs = [mac_pair(context, seconds / MAC_ROUNDS, tmp, off_first=i % 2 == 0)
                 for i in range(MAC_ROUNDS)]
        three = lockstep_rate(context, seconds, True, tmp)
        pp_after = ping_pong_rate(context, min(seconds, 10.0))
    pp = 0.5 * (pp_before + pp_after)
    without = float(np.median([off for off, _ in pairs]))
    on = float(np.median([with_mac for _, with_mac in pairs]))
    mac_cost = 1.0 - float(np.median([with_mac / off for off, with_mac in pairs]))
    return {"ping_pong_round_trips_per_s": round(pp),
            "ping_pong_before_after": [round(pp_before), round(pp_after)],
            "lockstep_steps_per_s": round(two),
            "lockstep_with_ilc_steps_per_s": round(three),
            "ratio_to_ping_pong": round(two / pp, 3),
            "ratio_with_ilc_to_ping_pong": round(three / pp, 3),
            "real_time_factor_with_ilc": round(three / 1000.0, 2),
            "without_mac_steps_per_s": round(without),
            "with_mac_steps_per_s": round(on),
            "mac_pairs": [[round(off), round(with_mac)] for off, with_mac in pairs],
            "mac_cost": round(mac_cost, 4),
            "tables": [[("lockstep", "per s", "/ ping-pong", ""),
                        ("rclpy ping-pong (baseline)", round(pp), 1.0,
                         f"before {pp_before:.0f}, after {pp_after:.0f}"),
                        ("plant + controller", round(two), round(two / pp, 2), ""),
                        ("plant + controller + ilc", round(three), round(three / pp, 2), ""),
                        ("plant + controller, no MAC (authenticate: false)", round(without),
                         round(without / pp, 2), f"median of {MAC_ROUNDS} runs"),
                        ("plant + controller, MAC", round(on), round(on / pp, 2),
                         f"the pairs' median: {100 * mac_cost:.1f} % fewer steps/s")]]}


def mac_pair(context, seconds: float, log_dir: Path, off_first: bool) -> tuple[float, float]:
    """Steps per second of plant + controller without and with the MACs, ``seconds`` each."""
    rates = {}
    for authenticate in ((False, True) if off_first else (True, False)):
        rates[authenticate] = lockstep_rate(context, seconds, False, log_dir,
                                            authenticate=authenticate)
    return rates[False], rates[True]


BENCHMARK = Benchmark(
    run=run,
    measures="Closed-loop steps per second of a lockstep stack (plant + controller, then plant "
    "+ controller + ilc, each a process of its own) running a learning-free sine, counted on "
    "the plant's states for `--seconds`. In lockstep each step is one message each way, so "
    "the rate is bound by the middleware's round trip. The cost of run membership: plant + "
    "controller with the MAC on every stream message against without (`authenticate: "
    "false`), in pairs of short runs of alternating order; the cost is the median of the "
    "pairs' ratios.",
    baseline="An rclpy ping-pong between two processes (round trips per second, at most 10 s), "
    "measured before and after the stacks; the ratio is against the mean of the two.",
    goals=(Goal("plant + controller ≥ 0.5 × ping-pong", ("ratio_to_ping_pong",), 0.5,
                at_most=False),
           Goal("plant + controller + ilc ≥ 0.5 × ping-pong", ("ratio_with_ilc_to_ping_pong",),
                0.5, at_most=False),
           Goal("the MACs cost ≤ 5 % of the steps/s", ("mac_cost",), 0.05, percent=True)))
