"""Compute cost per 1 ms step of the cores, against a bare Python loop in the same run."""

from __future__ import annotations

import math
import time

import numpy as np

from bench.benchmark import Benchmark, Goal
from pneumatic_joint_control.joint_controller import ControllerGains, JointController, Measurement
from pneumatic_joint_control.trajectory_generators import default_rest_move
from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_sim.model import PneumaticJointModel

STEPS = 20_000


def _percentiles(samples_ns: np.ndarray) -> dict:
    us = samples_ns / 1e3
    return {"p50_us": round(float(np.percentile(us, 50)), 2),
            "p99_us": round(float(np.percentile(us, 99)), 2)}


def _time(fn, steps: int = STEPS) -> np.ndarray:
    out = np.empty(steps)
    clock = time.perf_counter_ns
    for i in range(steps):
        t0 = clock()
        fn(i)
        out[i] = clock() - t0
    return out


def run(_seconds: float) -> dict:
    profile = default_profile()
    model = PneumaticJointModel(profile)
    state = [model.initial_state()]

    def plant(i: int) -> None:
        state[0] = model.step(state[0], (2e-4 * math.sin(0.01 * i), -2e-4 * math.sin(0.01 * i)))

    controller = JointController(profile, ControllerGains(), 1e-3)
    traj = default_rest_move()
    meas = Measurement(0.01, 0.1, 4.1e5, 3.9e5)

    def control(i: int) -> None:
        controller.step(meas, traj.reference(i % traj.samples), 0.1, 0.0)

    acc = [0.0]

    def bare(i: int) -> None:  # baseline: a loop body of a few float operations
        acc[0] = acc[0] * 0.5 + math.sin(i)

    base = _percentiles(_time(bare))
    figures = {"baseline_bare_loop": base, "plant_step": _percentiles(_time(plant)),
               "controller_step": _percentiles(_time(control))}
    figures["tables"] = [[("step", "p50 µs", "p99 µs", "p99 / bare p99")] + [
        (name, figures[key]["p50_us"], figures[key]["p99_us"],
         round(figures[key]["p99_us"] / base["p99_us"], 1))
        for name, key in (("bare loop body (baseline)", "baseline_bare_loop"),
                          ("plant step (3 sub-steps)", "plant_step"),
                          ("controller step", "controller_step"))]]
    return figures


BENCHMARK = Benchmark(
    run=run,
    measures="The compute cost of one 1 ms step of the ROS-free cores, each step timed "
    f"{STEPS:,} times: the plant model's step (3 sub-steps) on a changing valve command and "
    "the controller's step on a fixed measurement; p50 and p99 in µs.",
    baseline="A bare Python loop body of a few float operations, timed the same way; the "
    "ratio is a step's p99 over the bare body's p99.",
    goals=(Goal("controller step p99 ≤ 50 µs", ("controller_step", "p99_us"), 50),
           Goal("plant step p99 ≤ 100 µs", ("plant_step", "p99_us"), 100)))
