"""The benchmarks of ``make bench`` by name, in the order they run."""

from __future__ import annotations

from bench import (
    compute,
    ilc_update,
    lockstep,
    memory,
    offline_rate,
    realtime,
    robot_learning,
    robot_lockstep,
    robot_memory,
    robot_realtime,
    scale,
    two_hosts,
)
from bench.benchmark import Benchmark

BENCHMARKS: dict[str, Benchmark] = {
    "compute": compute.BENCHMARK,
    "ilc_update": ilc_update.BENCHMARK,
    "offline": offline_rate.BENCHMARK,
    "lockstep": lockstep.BENCHMARK,
    "scale": scale.BENCHMARK,
    "memory": memory.BENCHMARK,
    "realtime": realtime.BENCHMARK,
    "robot_lockstep": robot_lockstep.BENCHMARK,
    "robot_realtime": robot_realtime.BENCHMARK,
    "robot_memory": robot_memory.BENCHMARK,
    "robot_learning": robot_learning.BENCHMARK,
    "two_hosts": two_hosts.BENCHMARK,
}
