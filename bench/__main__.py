"""``make bench``: run the benchmarks, write ``<output dir>/<name>.json``, print the tables.

Every figure is set next to a baseline measured in the same run (these machines are shared
and noisy), as a ratio or side by side; what each benchmark measures, its baseline and its
goals are declared next to it (``BENCHMARK`` in its module, listed in
:mod:`bench.registry`).

``python -m bench [--only NAME ...] [--seconds S] [--output-dir DIR]``; with ``--output-dir
docs/results/bench`` the run replaces the committed results, which ``python -m bench.render``
renders into docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

from bench.machine import CpuShares
from bench.registry import BENCHMARKS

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
    parser.add_argument("--output-dir", type=Path, default=RESULTS,
                        help="where the <name>.json files go (default: bench/results, not "
                        "committed; docs/results/bench: the committed results)")
    args = parser.parse_args(argv)
    args.output_dir.mkdir(parents=True, exist_ok=True)
    for name in args.only or BENCHMARKS:
        benchmark = BENCHMARKS[name]
        started, cpu = time.monotonic(), CpuShares()
        figures = benchmark.run(args.seconds)
        result = {"benchmark": name, "machine": machine(), "seconds": args.seconds,
                  "wall_time_s": round(time.monotonic() - started, 1),
                  "cpu_shares_meanwhile": cpu.read(), **figures}
        path = args.output_dir / f"{name}.json"
        path.write_text(json.dumps(result, indent=2) + "\n")
        shares = result["cpu_shares_meanwhile"]
        print(f"\n== {name}  ({result['wall_time_s']} s; all CPUs meanwhile: busy "
              f"{shares['busy']:.0%}, stolen by the host {shares['steal']:.0%})  -> {path}")
        for table in figures["tables"]:
            for row in table:
                print("  " + "  ".join(f"{cell:>14}" if i else f"{cell:<34}"
                                       for i, cell in enumerate(map(str, row))))
            print()
        for goal in benchmark.goals:
            print(f"  goal {goal.text}: {'met' if goal.met(result) else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
