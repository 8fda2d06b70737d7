"""Lockstep throughput: closed-loop steps per second of the node processes.

The baseline is an rclpy ping-pong between two processes, measured before and after in the same
run. The cost of the stream messages' MACs (run membership) is the plant + controller's rate
with them against without (``authenticate: false``), measured in the same run in
``MAC_ROUNDS`` pairs of short runs, the order alternating (off-on, on-off, ...), so that a
drift of the machine's load falls on both; the cost is the median of the pairs' ratios. The
rate of a round-trip-bound loop also moves with what else the machine runs, so each run also
counts the CPU time its node processes used per step: the MACs' CPU cost per step is the
median of the pairs' differences, a figure that the others' load moves much less.
"""

from __future__ import annotations

import contextlib
import os
import time
import timeit
from pathlib import Path

import numpy as np

from bench.benchmark import Benchmark, Goal
from bench.pingpong import ping_pong_rate
from bench.ros_session import ros_session, start_sine
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_control.controller_parameters import controller_parameters
from pneumatic_joint_msgs.msg import PlantState, TrialSample, ValveCommand
from pneumatic_joint_runtime.membership import KEY_BYTES, Signer

#: Pairs of runs without and with the MACs.
MAC_ROUNDS = 6


def lockstep_rate(context, seconds: float, ilc: bool, log_dir: Path,
                  authenticate: bool = True, cpu: int | None = None) -> tuple[float, float]:
    """Steps per second and node CPU per step (s) of a lockstep stack running a long sine.

    The sine is learning-free; the CPU is that of all the stack's node processes.

    ``authenticate`` false: its nodes send and check no MAC. ``cpu``: every thread of the
    node processes runs on that CPU only (a fixed placement; None: the scheduler's).
    """
    stack = JointStack(ExperimentConfig(mode="lockstep"), log_dir, ilc=ilc,
                       authenticate=authenticate)
    client = StackClient(context)
    try:
        start_sine(stack, client, ilc)
        t_end = time.monotonic() + 1.0  # past the start of the run
        client.spin_until(lambda: time.monotonic() > t_end, 5, "the run to start")
        if cpu is not None:
            for process in stack.processes:
                pin_threads(process.pid, cpu)
        client.watch_states()  # the step counter (one more subscriber, as in any stack)
        client.spin_until(lambda: client.last_step > 0, 5, "states")
        s0, t0, cpu0 = client.last_step, time.monotonic(), stack.cpu_seconds()
        client.spin_until(lambda: time.monotonic() - t0 > seconds, seconds + 30, "steps")
        steps, cpu = client.last_step - s0, stack.cpu_seconds() - cpu0
        return steps / (time.monotonic() - t0), cpu / max(steps, 1)
    finally:
        client.destroy()
        stack.stop()


def run(seconds: float) -> dict:
    with ros_session() as (context, tmp):  # the baseline before and after: the load drifts
        pp_before = ping_pong_rate(context, min(seconds, 10.0))
        two, _ = lockstep_rate(context, seconds, False, tmp)
        pairs = [mac_pair(context, seconds / MAC_ROUNDS, tmp, off_first=i % 2 == 0)
                 for i in range(MAC_ROUNDS)]
        three, _ = lockstep_rate(context, seconds, True, tmp)
        pp_after = ping_pong_rate(context, min(seconds, 10.0))
    pp = 0.5 * (pp_before + pp_after)
    without = float(np.median([off[0] for off, _ in pairs]))
    on = float(np.median([with_mac[0] for _, with_mac in pairs]))
    mac_cost = 1.0 - float(np.median([with_mac[0] / off[0] for off, with_mac in pairs]))
    cpu_off = float(np.median([off[1] for off, _ in pairs]))
    mac_cpu = float(np.median([with_mac[1] - off[1] for off, with_mac in pairs]))
    per_step = mac_time_per_step()
    return {"ping_pong_round_trips_per_s": round(pp),
            "ping_pong_before_after": [round(pp_before), round(pp_after)],
            "lockstep_steps_per_s": round(two),
            "lockstep_with_ilc_steps_per_s": round(three),
            "ratio_to_ping_pong": round(two / pp, 3),
            "ratio_with_ilc_to_ping_pong": round(three / pp, 3),
            "real_time_factor_with_ilc": round(three / 1000.0, 2),
            "without_mac_steps_per_s": round(without),
            "with_mac_steps_per_s": round(on),
            "mac_pairs": [[round(off[0]), round(with_mac[0])] for off, with_mac in pairs],
            "mac_cost": round(mac_cost, 4),
            "cpu_per_step_without_mac_us": round(1e6 * cpu_off, 1),
            "mac_cpu_per_step_us": round(1e6 * mac_cpu, 1),
            "mac_cpu_cost": round(mac_cpu / cpu_off, 4),
            "mac_compute_per_step_us": round(1e6 * per_step, 1),
            "mac_compute_share": round(per_step / cpu_off, 4),
            "mac_cpu_pairs_us": [[round(1e6 * off[1], 1), round(1e6 * with_mac[1], 1)]
                                 for off, with_mac in pairs],
            "tables": [[("lockstep", "per s", "/ ping-pong", ""),
                        ("rclpy ping-pong (baseline)", round(pp), 1.0,
                         f"before {pp_before:.0f}, after {pp_after:.0f}"),
                        ("plant + controller", round(two), round(two / pp, 2), ""),
                        ("plant + controller + ilc", round(three), round(three / pp, 2), ""),
                        ("plant + controller, no MAC (authenticate: false)", round(without),
                         round(without / pp, 2), f"median of {MAC_ROUNDS} runs"),
                        ("plant + controller, MAC", round(on), round(on / pp, 2),
                         f"the pairs' median: {100 * mac_cost:.1f} % fewer steps/s"),
                        ("CPU of the node processes per step, no MAC (µs)",
                         round(1e6 * cpu_off, 1), "", f"median of {MAC_ROUNDS} runs"),
                        ("CPU the MACs add per step (µs)", round(1e6 * mac_cpu, 1), "",
                         f"{100 * mac_cpu / cpu_off:.1f} % of the CPU per step; median of "
                         "the pairs' differences"),
                        ("MAC computing per step, timed alone (µs)", round(1e6 * per_step, 1),
                         "", f"{100 * per_step / cpu_off:.1f} % of the CPU per step: "
                         f"2 messages signed and verified, a chunk of {sample_chunk()} trial "
                         "samples signed every that many steps")]]}


def sample_chunk() -> int:
    """The controller's default ``sample_chunk``: trial samples per TrialSample message."""
    return controller_parameters().defaults()["sample_chunk"]


def one_joint_messages() -> dict[type, object]:
    """A state, a command and a chunk of trial samples as the stack of one joint sends them.

    A single joint is a robot of one joint: every per-joint array of a state and a command has
    one element, a chunk's one per sample (the node's default joint name, a 16-character
    trajectory id, ``sample_chunk`` samples), so the MACs cover what the stack's do.
    """
    n = sample_chunk()
    state = PlantState(step=1, source=1, controller=2, name=["joint"], angle=[0.1],
                       velocity=[0.2], pressure_1=[4.1e5], pressure_2=[3.9e5])
    state.header.frame_id = "joint"
    command = ValveCommand(step=1, source=2, mass_flow_1=[2e-4], mass_flow_2=[-2e-4])
    sample = TrialSample(source=2, trial=1, k_first=0, count=n,
                         trajectory_id="0123456789abcdef", reference=[0.1] * n,
                         angle=[0.1] * n, error=[1e-3] * n, feedforward_torque=[0.01] * n,
                         feedback_torque=[0.02] * n)
    return {PlantState: state, ValveCommand: command, TrialSample: sample}


def mac_time_per_step(repeats: int = 20000) -> float:
    """The time the MACs of one lockstep step take, timed in this process alone (s).

    One step of plant + controller signs and verifies a state and a command, and signs a chunk
    of ``sample_chunk`` trial samples every that many steps (each of one joint:
    :func:`one_joint_messages`): the CPU the MACs add, free of the middleware's and the
    scheduler's noise.
    """
    signers = {t: Signer(bytes(KEY_BYTES), t) for t in (PlantState, ValveCommand, TrialSample)}
    messages = {t: signers[t].sign(msg) for t, msg in one_joint_messages().items()}

    def step() -> None:
        for t in (PlantState, ValveCommand):
            signers[t].sign(messages[t])
            signers[t].verify(messages[t])

    def chunk() -> None:
        signers[TrialSample].sign(messages[TrialSample])

    def best(function) -> float:
        return min(timeit.repeat(function, number=repeats, repeat=5)) / repeats

    return best(step) + best(chunk) / sample_chunk()


def pin_threads(pid: int, cpu: int) -> None:
    """Run every thread of process ``pid`` on ``cpu`` (a thread's affinity is its own)."""
    for task in os.listdir(f"/proc/{pid}/task"):
        with contextlib.suppress(ProcessLookupError):  # a thread that ended meanwhile
            os.sched_setaffinity(int(task), {cpu})


def mac_pair(context, seconds: float, log_dir: Path, off_first: bool) -> tuple[tuple, tuple]:
    """(Steps/s, CPU per step) of plant + controller without and with MACs, ``seconds`` each.

    Both runs have their node processes on one CPU, the last: where the scheduler places
    plant and controller (one core or two) changes the steps/s and the CPU per step by up to
    2x, far more than the MACs, so both runs of a pair get the same placement.
    """
    rates = {}
    for authenticate in ((False, True) if off_first else (True, False)):
        rates[authenticate] = lockstep_rate(context, seconds, False, log_dir,
                                            authenticate=authenticate,
                                            cpu=(os.cpu_count() or 1) - 1)
    return rates[False], rates[True]


BENCHMARK = Benchmark(
    run=run,
    measures="Closed-loop steps per second of a lockstep stack (plant + controller, then plant "
    "+ controller + ilc, each a process of its own) running a learning-free sine, counted on "
    "the plant's states for `--seconds`. In lockstep each step is one message each way, so "
    "the rate is bound by the middleware's round trip. The cost of run membership: plant + "
    "controller with the MAC on every stream message against without (`authenticate: "
    "false`), in pairs of short runs of alternating order, the node processes of both on one "
    "CPU; the cost is the median of the pairs' ratios; and the CPU time the node processes "
    "use per step, with and without.",
    baseline="An rclpy ping-pong between two processes (round trips per second, at most 10 s), "
    "measured before and after the stacks; the ratio is against the mean of the two.",
    goals=(Goal("plant + controller ≥ 0.5 × ping-pong", ("ratio_to_ping_pong",), 0.5,
                at_most=False),
           Goal("plant + controller + ilc ≥ 0.5 × ping-pong", ("ratio_with_ilc_to_ping_pong",),
                0.5, at_most=False),
           Goal("the MACs cost ≤ 5 % of the steps/s", ("mac_cost",), 0.05, percent=True),
           Goal("the MACs cost ≤ 5 % of the CPU per step", ("mac_cpu_cost",), 0.05,
                percent=True)))
