"""The benchmarks of ``make bench`` by name, in the order they run."""

from __future__ import annotations

from bench import compute, ilc_update, lockstep, memory, offline_rate, realtime, scale
from bench.benchmark import Benchmark

BENCHMARKS: dict[str, Benchmark] = {
    "compute": compute.BENCHMARK,
    "ilc_update": ilc_update.BENCHMARK,
    "offline": offline_rate.BENCHMARK,
    "lockstep": lockstep.BENCHMARK,
    "scale": scale.BENCHMARK,
    "memory": memory.BENCHMARK,
    "realtime": realtime.BENCHMARK,
}
