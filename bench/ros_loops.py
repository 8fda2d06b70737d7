"""Node-level benchmarks: lockstep throughput and realtime loop timing, with baselines."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from domain_coordinator import domain_id
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import UInt64

from bench.pingpong import QOS
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.stack import JointStack, StackClient
from pneumatic_joint_msgs.msg import LoopTiming
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_sim.realtime_loop import LATE_FACTOR, RealtimeLoop


def _context():
    context = rclpy.Context()
    rclpy.init(context=context)
    return context


def ping_pong_rate(seconds: float) -> float:
    """Round trips per second between this process and a pong process."""
    pong = subprocess.Popen([sys.executable, "-m", "bench.pingpong"], env=os.environ.copy(),
                            cwd=Path(__file__).resolve().parents[1])
    context = _context()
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
        rclpy.shutdown(context=context)
        pong.send_signal(signal.SIGINT)
        pong.wait(10)


def lockstep_rate(seconds: float, ilc: bool, log_dir: Path) -> float:
    """Closed-loop steps per second of a lockstep stack running a long learning-free sine."""
    stack = JointStack(ExperimentConfig(mode="lockstep"), log_dir, ilc=ilc)
    context = _context()
    client = StackClient(context)
    try:
        client.wait_ready(ilc=ilc, check=stack.check_running)
        request = RunTrajectory.Request(preset="sine", parameters=[0.3, 0.2, 20.0],
                                        repetitions=1, learning=False)
        future = client.client.call_async(request)
        client.spin_until(future.done, 30, "run_trajectory")
        t_end = time.monotonic() + 1.0  # past the start of the run
        client.spin_until(lambda: time.monotonic() > t_end, 5, "the run to start")
        client.watch_states()  # the step counter (one more subscriber, as in any stack)
        client.spin_until(lambda: client.last_step > 0, 5, "states")
        s0, t0 = client.last_step, time.monotonic()
        client.spin_until(lambda: time.monotonic() - t0 > seconds, seconds + 30, "steps")
        return (client.last_step - s0) / (time.monotonic() - t0)
    finally:
        client.destroy()
        rclpy.shutdown(context=context)
        stack.stop()


def run_lockstep(seconds: float) -> dict:
    with domain_id() as domain, tempfile.TemporaryDirectory() as tmp:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        pp = ping_pong_rate(min(seconds, 10.0))
        two = lockstep_rate(seconds, False, Path(tmp))
        three = lockstep_rate(seconds, True, Path(tmp))
    return {"ping_pong_round_trips_per_s": round(pp), "lockstep_steps_per_s": round(two),
            "lockstep_with_ilc_steps_per_s": round(three),
            "ratio_to_ping_pong": round(two / pp, 3),
            "ratio_with_ilc_to_ping_pong": round(three / pp, 3),
            "real_time_factor_with_ilc": round(three / 1000.0, 2),
            "goals": {"ratio_to_ping_pong_min": 0.5},
            "table": [("lockstep", "per s", "/ ping-pong", ""),
                      ("rclpy ping-pong (baseline)", round(pp), 1.0, ""),
                      ("plant + controller", round(two), round(two / pp, 2), ""),
                      ("plant + controller + ilc", round(three), round(three / pp, 2), "")]}


def _stats(periods: np.ndarray) -> dict:
    ms = periods * 1e3
    return {"cycles": int(ms.size), "p50_ms": round(float(np.percentile(ms, 50)), 3),
            "p99_ms": round(float(np.percentile(ms, 99)), 3),
            "p999_ms": round(float(np.percentile(ms, 99.9)), 3),
            "max_ms": round(float(ms.max()), 3),
            "late_fraction": round(float(np.mean(periods > LATE_FACTOR * 1e-3)), 5)}


def bare_loop_periods(seconds: float) -> np.ndarray:
    loop = RealtimeLoop(1e-3, lambda now, period: None)
    loop.start()
    time.sleep(seconds)
    loop.stop()
    return loop.recorder.periods()


def run_realtime(seconds: float) -> dict:
    bare = _stats(bare_loop_periods(seconds))
    windows: list[LoopTiming] = []
    with domain_id() as domain, tempfile.TemporaryDirectory() as tmp:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        stack = JointStack(ExperimentConfig(mode="realtime"), Path(tmp), ilc=False)
        context = _context()
        client = StackClient(context)
        client.node.create_subscription(LoopTiming, "loop_timing", windows.append, 100)
        try:
            client.wait_ready(ilc=False, check=stack.check_running)
            request = RunTrajectory.Request(preset="sine", parameters=[0.3, 0.2, 20.0],
                                            repetitions=10, learning=False)
            future = client.client.call_async(request)
            client.spin_until(future.done, 30, "run_trajectory")
            windows.clear()
            t0 = time.monotonic()
            client.spin_until(lambda: time.monotonic() - t0 > seconds, seconds + 30, "timing")
        finally:
            client.destroy()
            rclpy.shutdown(context=context)
            stack.stop()
    ctl = [w for w in windows if w.loop == "controller" and w.cycles]
    cycles = sum(w.cycles for w in ctl)
    controller = {"cycles": cycles, "windows": len(ctl),
                  "p50_ms": round(float(np.median([w.period_p50 for w in ctl])) * 1e3, 3),
                  "p99_ms": round(float(np.median([w.period_p99 for w in ctl])) * 1e3, 3),
                  "max_ms": round(max(w.period_max for w in ctl) * 1e3, 3),
                  "late_fraction": round(sum(w.late_cycles for w in ctl) / cycles, 5)}
    return {"bare_loop": bare, "controller_loop": controller,
            "p99_ratio": round(controller["p99_ms"] / bare["p99_ms"], 3),
            "goals": {"p99_ratio_max": 1.2, "late_fraction_max": 0.005},
            "note": "controller p50/p99: median of its 1 s loop_timing windows",
            "table": [("realtime 1 kHz loop", "p50 ms", "p99 ms", "max ms", "late"),
                      ("bare absolute-deadline loop", bare["p50_ms"], bare["p99_ms"],
                       bare["max_ms"], bare["late_fraction"]),
                      ("controller (plant running)", controller["p50_ms"],
                       controller["p99_ms"], controller["max_ms"],
                       controller["late_fraction"])]}
