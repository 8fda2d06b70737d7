"""Robot lockstep throughput: one plant + controller pair serving a robot of 1, 2, 4 and 6 joints.

Each joint-count's robot is set next to as many namespaced stacks of one joint each (plant +
controller each, :func:`bench.scale.stacks_rates`) and to the rclpy ping-pong between two
processes, measured before and after in the same run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench.benchmark import Benchmark, Goal
from bench.pingpong import ping_pong_rate
from bench.robot_stack import process_cpu, robot_file, robot_stack
from bench.ros_session import ros_session, start_sine
from bench.scale import DT, REST_TIME, SimTimes, stacks_rates
from pneumatic_joint_bringup.stack import StackClient

COUNTS = (1, 2, 4, 6)
SETTLE = 1.0  # s after the trial started: past the start of the run, as in the lockstep one
GOAL_JOINTS = 6
GOAL_JOINT_STEPS = 6000.0  # joint-steps/s of GOAL_JOINTS joints: 1.0 × real time


def robot_rates(context, joints: int, seconds: float,
                log_dir: Path) -> tuple[np.ndarray, dict[str, float]]:
    """Steps per second of a lockstep robot of ``joints`` joints running a learning-free sine.

    The robot's joints are ``default_joint`` joints without loads (:func:`robot_file`); its
    steps are counted on the plant's ``/clock`` in 1 s windows for ``seconds``.

    Returns:
        The steps per second of each 1 s window, and each node process's CPU share meanwhile.
    """
    stack = robot_stack(robot_file(joints, log_dir), "lockstep", log_dir, rest_time=REST_TIME)
    client = StackClient(context)
    times = SimTimes(context, [""])
    try:
        start_sine(stack, client, ilc=False, repetitions=10)
        times.spin_for(0.5)
        times.spin_until_all_past({"": times.latest[""] + 2 * REST_TIME}, 60)
        times.spin_for(SETTLE)
        cpu = process_cpu(stack)
        rates = times.rates(seconds)[:, 0]
        shares = cpu.read()
        stack.check_running()
        return rates, shares
    finally:
        times.destroy()
        client.destroy()
        stack.stop()


def run(seconds: float) -> dict:
    points = []
    with ros_session() as (context, tmp):  # the baseline before and after: the load drifts
        pp_before = ping_pong_rate(context, min(seconds, 10.0))
        for joints in COUNTS:  # the robot and its stacks one after the other, as the load goes
            robot, cpu = robot_rates(context, joints, seconds, tmp)
            stacks = stacks_rates(context, joints, seconds, tmp, ilc=False)
            total = stacks.sum(axis=1)
            points.append({
                "joints": joints, "robot_steps_per_s": round(float(robot.mean())),
                "robot_joint_steps_per_s": round(float(robot.mean()) * joints),
                "robot_1s_windows": [round(x) for x in robot],
                "robot_cpu_share": cpu, "robot_cpu_share_total": round(sum(cpu.values()), 3),
                "stacks_joint_steps_per_s": round(float(total.mean())),
                "stacks_1s_windows": [round(x) for x in total],
                "stacks_per_stack_steps_per_s": [round(x) for x in stacks.mean(axis=0)]})
        pp_after = ping_pong_rate(context, min(seconds, 10.0))
    pp = 0.5 * (pp_before + pp_after)
    rows = [("robot (plant + controller serving N joints)", "steps/s", "joint-steps/s",
             "1 s windows", "N stacks: joint-steps/s", "robot / stacks", "steps / ping-pong",
             "x real time")]
    rows.append(("rclpy ping-pong (baseline)", round(pp), "", f"{pp_before:.0f}, {pp_after:.0f}",
                 "", "", 1.0, ""))
    cpu_rows = [("robot: CPU share (1.0 = one CPU)", "plant", "controller", "both",
                 "joint-steps per CPU s")]
    for p in points:
        p["ratio_to_stacks"] = round(p["robot_joint_steps_per_s"]
                                     / p["stacks_joint_steps_per_s"], 3)
        p["ratio_to_ping_pong"] = round(p["robot_steps_per_s"] / pp, 3)
        p["real_time_factor"] = round(p["robot_steps_per_s"] * DT, 3)
        windows = p["robot_1s_windows"]
        name = f"{p['joints']} joint" + "s" * (p["joints"] > 1)
        rows.append((name, p["robot_steps_per_s"],
                     p["robot_joint_steps_per_s"], f"{min(windows)}-{max(windows)}",
                     p["stacks_joint_steps_per_s"], p["ratio_to_stacks"],
                     p["ratio_to_ping_pong"], p["real_time_factor"]))
        cpu, both = p["robot_cpu_share"], p["robot_cpu_share_total"]
        cpu_rows.append((name, cpu["plant"], cpu["controller"],
                         both, round(p["robot_joint_steps_per_s"] / both) if both else ""))
    goal = next(p for p in points if p["joints"] == GOAL_JOINTS)
    return {"ping_pong_round_trips_per_s": {"before": round(pp_before),
                                            "after": round(pp_after), "mean": round(pp)},
            "measure_s": seconds, "robot_joints": "default_joint, no load", "points": points,
            "six_joints": {"joint_steps_per_s": goal["robot_joint_steps_per_s"],
                           "real_time_factor": goal["real_time_factor"],
                           "cpu_share": goal["robot_cpu_share"],
                           "goal_joint_steps_per_s": GOAL_JOINT_STEPS},
            "tables": [rows, cpu_rows]}


BENCHMARK = Benchmark(
    run=run,
    measures=f"Closed-loop steps per second of a lockstep robot of "
    f"{', '.join(map(str, COUNTS))} joints (robot files written for the run: that many "
    "`default_joint` joints without loads), each robot one plant + controller process pair "
    "serving all its joints (their `robot` parameter set) and exchanging one message each way "
    f"a step, running a learning-free sine; {SETTLE:.0f} s after its trial started, the steps "
    "of the plant's `/clock` in 1 s windows for `--seconds`; joint-steps/s = steps/s × joints. "
    "CPU share: "
    "each node process's user + system CPU time over the wall time meanwhile "
    "(/proc/<pid>/stat; 1.0 is one CPU).",
    baseline="In the same run, right after each robot: as many namespaced lockstep stacks "
    "of one joint each (plant + controller each, 2 processes a joint) at once, counted the same "
    "way for `--seconds` (their joint-steps/s are all stacks' steps/s); and an rclpy ping-pong "
    "between two processes (round trips per second, at most 10 s; a lockstep step is one "
    "message each way) before and after all, the ratio against the mean of the two.",
    goals=(Goal(f"{GOAL_JOINTS} joints ≥ {GOAL_JOINT_STEPS:,.0f} joint-steps/s (≥ 1.0× real "
                "time)", ("six_joints", "joint_steps_per_s"), GOAL_JOINT_STEPS,
                at_most=False),))
