"""``python -m bench.render``: docs/benchmarks.md from the committed results in docs/results/bench.

The page is written, never edited by hand: per benchmark its declaration (what it measures, its
baseline, its goals; :mod:`bench.registry`) and, from its JSON file, the run's machine, date
and load, its tables and its goals judged from its figures. A unit test checks that the
committed page is this rendering of the committed JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from pathlib import Path

from bench.benchmark import Benchmark, Goal
from bench.registry import BENCHMARKS

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results" / "bench"
PAGE = ROOT / "docs" / "benchmarks.md"

HEADER = """\
# Benchmarks (`make bench`)

<!-- Rendered by `python -m bench.render` from docs/results/bench/*.json: do not edit. -->

`make bench` (`python -m bench [--only NAME ...] [--seconds S] [--output-dir DIR]`) runs the
benchmarks and writes one JSON file per benchmark (figures, tables, machine, date and the CPU
shares of the whole machine meanwhile) to `bench/results/`, which is not committed. This page
shows the committed run in `docs/results/bench/`. To refresh it, run the benchmarks into that
directory and render the page from it, then commit both:

```sh
make bench ARGS="--seconds 20 --output-dir docs/results/bench"   # or --only NAME ... for some
source tools/ros_env.sh && python -m bench.render
```

A unit test (`tests/test_benchmarks_page.py`) checks that this page is the rendering of
the committed JSON and that every benchmark has its results committed. What a benchmark
measures, its baseline and its goals are declared next to it (`BENCHMARK` in its module under
`bench/`).

## How to read the figures

Every figure stands next to a baseline measured in the same run, as a ratio or side by side:
the machines this runs on are shared virtual machines whose speed changes by the minute, so
read the ratios, not the absolute times, and compare runs by their ratios only. Each section
gives the machine and date of its run and what the whole machine did meanwhile: busy (all
processes, other people's included), stolen by the host (time the host took the virtual CPUs
away) and the load average. The throughput figures (lockstep, scale) follow the machine's
load; their ping-pong baseline is measured before and after the stacks, and the spread of the
two shows how far the load drifted. The realtime figures depend above all on the host's
steal: a loop that waits for its deadline cannot be on time while its CPU is stolen, whatever
its priority in the guest. The nodes' loops run Python every cycle (taking the message, the
control step, building and publishing messages) where the bare loop's cycle is empty, so they
are the more exposed to stolen and contended CPU time; the per-round table sets each round's
steal next to its ratios. Goals are judged from the figures of the committed run, on its
machine under its load.
"""


def load_results(directory: Path) -> dict[str, dict]:
    """The results of every benchmark, from ``directory``/<name>.json.

    Args:
        directory: Where ``python -m bench --output-dir`` wrote them.

    Returns:
        ``{name: results}`` in the order of :data:`bench.registry.BENCHMARKS`.

    Raises:
        FileNotFoundError: If a benchmark has no results in ``directory``.
        ValueError: If a file there is of no known benchmark.
    """
    unknown = sorted(p.stem for p in directory.glob("*.json") if p.stem not in BENCHMARKS)
    if unknown:
        raise ValueError(f"{directory}: results of no known benchmark: {unknown}")
    missing = [name for name in BENCHMARKS if not (directory / f"{name}.json").is_file()]
    if missing:
        raise FileNotFoundError(f"{directory}: no results of {missing}")
    return {name: json.loads((directory / f"{name}.json").read_text()) for name in BENCHMARKS}


def render(results: dict[str, dict]) -> str:
    """The benchmarks page.

    Args:
        results: ``{name: results}`` of every benchmark (:func:`load_results`).

    Returns:
        The page (Markdown).
    """
    lines = [HEADER.rstrip("\n")]
    for name, benchmark in BENCHMARKS.items():
        lines += ["", *_section(name, benchmark, results[name])]
    return "\n".join(lines) + "\n"


def _section(name: str, benchmark: Benchmark, result: dict) -> list[str]:
    lines = [f"## {name}", "", _wrap(f"**Measures.** {benchmark.measures}"), "",
             _wrap(f"**Baseline.** {benchmark.baseline}"), "", _wrap(_run(result))]
    for table in result["tables"]:
        lines += ["", *_table(table)]
    if benchmark.goals:
        lines += ["", *_goals(benchmark.goals, result)]
    return lines


def _run(result: dict) -> str:
    """The run's date, options, duration, machine and the CPU shares meanwhile."""
    machine, shares = result["machine"], result["cpu_shares_meanwhile"]
    return (f"Run on {machine['date']} (`--seconds {result['seconds']:g}`, "
            f"{result['wall_time_s']:g} s wall time) on {machine['machine']} with "
            f"{machine['cpus']} CPUs, Python {machine['python']}. All CPUs meanwhile: busy "
            f"{_percent(shares['busy'])}, "
            f"stolen by the host {_percent(shares['steal'])}, idle {_percent(shares['idle'])}; "
            f"load average {shares['load_avg_1min']:g}.")


def _table(rows: list[list], align: str = "") -> list[str]:
    """A Markdown table of ``rows`` (the first the header).

    Args:
        rows: The rows, each a list of cells (numbers or strings).
        align: One letter a column, "l" (left) or "r" (right); the default: the first column
            (the row's name) left, the figures right.

    Returns:
        The table's lines.
    """
    width = max(len(row) for row in rows)
    align = align or "l" + "r" * (width - 1)
    cells = [[_cell(c) for c in row] + [""] * (width - len(row)) for row in rows]
    return ["| " + " | ".join(cells[0]) + " |",
            "|" + "".join("---:|" if a == "r" else "---|" for a in align),
            *("| " + " | ".join(row) + " |" for row in cells[1:])]


def _goals(goals: tuple[Goal, ...], result: dict) -> list[str]:
    """A Markdown table of the goals, each with its figure and whether it is met."""
    rows = [("goal", "figure", "")]
    for goal in goals:
        value = goal.value(result)
        rows.append((goal.text, f"{100 * value:.3g} %" if goal.percent else f"{value:.4g}",
                     "✔ met" if goal.met(result) else "✘ not met"))
    return _table(rows, align="lrl")


def _wrap(paragraph: str) -> str:
    """``paragraph`` in lines of at most 96 characters, broken at spaces only."""
    return textwrap.fill(paragraph, 96, break_long_words=False, break_on_hyphens=False)


def _cell(value) -> str:
    return str(value).replace("|", "\\|")


def _percent(fraction: float) -> str:
    return f"{100 * fraction:.1f} %"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="bench.render")
    parser.add_argument("--results-dir", type=Path, default=RESULTS,
                        help="the benchmarks' JSON files (default: docs/results/bench)")
    parser.add_argument("--output", type=Path, default=PAGE,
                        help="the page to write (default: docs/benchmarks.md)")
    args = parser.parse_args(argv)
    try:
        page = render(load_results(args.results_dir))
    except (OSError, ValueError, KeyError) as exc:
        print(f"bench.render: {exc}", file=sys.stderr)
        return 2
    args.output.write_text(page)
    print(f"bench.render: {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
