"""``make bench``: run the benchmarks, write ``bench/results/<name>.json``, print a table.

Every figure is set next to a baseline measured in the same run (these machines are shared
and noisy), as a ratio or as a distribution:

- ``compute``: plant step and controller step, µs p50/p99, against a bare Python loop body;
- ``ilc_update``: time and peak memory of one update per law at N = 1e3, 1e4, 1e5, with the
  fitted growth exponents;
- ``offline``: simulated seconds per wall-clock second of a full trial;
- ``lockstep``: closed-loop steps/s of plant + controller (+ ilc) processes against a bare
  rclpy ping-pong between two processes (before and after);
- ``scale``: aggregate and per-stack steps/s of 1, 2, 4 and 6 namespaced lockstep stacks
  (plant + controller + ilc each) at once, against the ping-pong (before and after);
- ``memory``: resident size of plant, controller and ilc after 1 ... 200 lockstep trials with
  learning, against their own size after trial 1;
- ``realtime``: controller loop period p50/p99/max and late cycles against a bare
  absolute-deadline 1 kHz loop, alone (before each of three rounds) and beside the stack.

``python -m bench [--only NAME ...] [--seconds S]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

from bench import compute, ilc_update, memory, offline_rate, ros_loops, scale
from bench.machine import CpuShares

BENCHMARKS = {
    "compute": compute.run,
    "ilc_update": ilc_update.run,
    "offline": offline_rate.run,
    "lockstep": ros_loops.run_lockstep,
    "scale": scale.run,
    "memory": memory.run,
    "realtime": ros_loops.run_realtime,
}
RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    import os

    return {"python": platform.python_version(), "machine": platform.machine(),
            "cpus": os.cpu_count(), "node": platform.node(),
            "date": time.strftime("%Y-%m-%d %H:%M:%S %Z")}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="bench")
    parser.add_argument("--only", nargs="*", choices=sorted(BENCHMARKS))
    parser.add_argument("--seconds", type=float, default=30.0,
                        help="duration of the timed loops (realtime, lockstep; scale: at most "
                        "5 s a point), s")
    args = parser.parse_args(argv)
    RESULTS.mkdir(parents=True, exist_ok=True)
    for name in args.only or BENCHMARKS:
        started, cpu = time.monotonic(), CpuShares()
        figures = BENCHMARKS[name](args.seconds)
        result = {"benchmark": name, "machine": machine(),
                  "wall_time_s": round(time.monotonic() - started, 1),
                  "cpu_shares_meanwhile": cpu.read(), **figures}
        (RESULTS / f"{name}.json").write_text(json.dumps(result, indent=2) + "\n")
        shares = result["cpu_shares_meanwhile"]
        print(f"\n== {name}  ({result['wall_time_s']} s; all CPUs meanwhile: busy "
              f"{shares['busy']:.0%}, stolen by the host {shares['steal']:.0%})  "
              f"-> bench/results/{name}.json")
        for row in figures.get("table", []):
            print("  " + "  ".join(f"{cell:>14}" if i else f"{cell:<34}"
                                   for i, cell in enumerate(map(str, row))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
