"""Resident size of each node (plant, controller, ilc) over 200 lockstep trials with learning.

Each node is compared with its own size after trial 1 (the baseline of the same run).
"""

from __future__ import annotations

import time

from bench.benchmark import Benchmark, Goal
from bench.ros_session import ros_session
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient, resident_sizes
from pneumatic_joint_msgs.srv import RunTrajectory

TRIALS = 200
COUNTS = (1, 50, 100, 150, TRIALS)  # trial results after which the sizes are read
#: A 0.3 s waypoint trajectory (0 -> 0.05 rad -> 0) and a 0.1 s rest before each trial: 200
#: trials, each learned from, in a couple of minutes.
REQUEST = RunTrajectory.Request(preset="waypoints", parameters=[0.1, 0.05],
                                waypoint_times=[0.0, 0.125, 0.25],
                                waypoint_angles=[0.0, 0.05, 0.0],
                                repetitions=TRIALS, learning=True)
GROWTH_MAX = 0.10


def run(_seconds: float) -> dict:
    return resident_growth(ExperimentConfig(mode="lockstep", law="feedback", rest_time=0.1))


def resident_growth(config: ExperimentConfig) -> dict:
    """Every node's resident size over ``TRIALS`` trials of ``REQUEST`` on ``config``'s stack.

    A robot's stack (``config.robot``) runs the waypoint preset on every joint.
    """
    with ros_session() as (context, tmp):
        stack = JointStack(config, tmp / "logs", table_dir=tmp / "tables")
        client = StackClient(context)
        try:
            client.wait_ready(check=stack.check_running)
            started = time.monotonic()
            rss = resident_sizes(stack, client, REQUEST, COUNTS, 600)
            wall = time.monotonic() - started
        finally:
            client.destroy()
            codes = stack.stop()
    if any(codes.values()):
        raise RuntimeError(f"nodes did not exit cleanly: {codes}")
    complete = sum(r.complete for r in client.results[:TRIALS])
    growth = {name: round(kib[-1] / kib[0] - 1.0, 4) for name, kib in rss.items()}
    rows = [("node", "KiB after 1", *(f"after {n}" for n in COUNTS[1:]), "growth %")]
    rows += [(name, *kib, round(100 * growth[name], 2)) for name, kib in rss.items()]
    return {"trials": TRIALS, "complete_trials": complete, "wall_s": round(wall, 1),
            "after_trials": list(COUNTS), "rss_kib": rss, "growth": growth,
            "tables": [rows]}


BENCHMARK = Benchmark(
    run=run,
    measures="The resident size (VmRSS) of each node process (plant, controller, ilc) of a "
    f"lockstep stack after {', '.join(map(str, COUNTS))} trials with learning (feedback law) "
    "of a 0.3 s waypoint trajectory with a 0.1 s rest: what a long run leaks. `make soak` "
    "checks the same with 3 s trials.",
    baseline="Each node's own size after trial 1 (its imports and start-up); growth is the "
    f"size after trial {TRIALS} over it, less 1.",
    goals=tuple(Goal(f"{node} grows ≤ {100 * GROWTH_MAX:.0f} %", ("growth", node), GROWTH_MAX,
                     percent=True) for node in ("plant", "controller", "ilc")))
