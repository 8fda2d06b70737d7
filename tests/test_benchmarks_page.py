"""docs/benchmarks.md is rendered from the committed benchmark results, never written by hand."""

from __future__ import annotations

import copy
import math

from bench.benchmark import Goal
from bench.registry import BENCHMARKS
from bench.render import PAGE, README, RESULTS, load_results, readme_with_scaling, render


def test_every_benchmark_has_its_results_committed():
    assert sorted(p.stem for p in RESULTS.glob("*.json")) == sorted(BENCHMARKS)


def test_the_committed_page_is_the_rendering_of_the_committed_results():
    assert PAGE.read_text() == render(load_results(RESULTS)), (
        "docs/benchmarks.md differs from its rendering: run `python -m bench.render`")


def test_the_readmes_robot_scaling_table_is_the_rendering_of_the_committed_results():
    text = README.read_text()
    assert text == readme_with_scaling(text, load_results(RESULTS)), (
        "the README's robot scaling block differs from its rendering: run `python -m "
        "bench.render`")


def test_the_page_judges_the_goals_from_the_figures():
    results = load_results(RESULTS)
    slow = copy.deepcopy(results)
    slow["compute"]["controller_step"]["p99_us"] = 1000.0
    slow["offline"]["real_time_factor"] = 2.0
    page = render(slow)
    assert "| controller step p99 ≤ 50 µs | 1000 | ✘ not met |" in page
    assert "| ≥ 10× real time | 2 | ✘ not met |" in page
    fast = copy.deepcopy(results)
    fast["compute"]["controller_step"]["p99_us"] = 1.0
    fast["offline"]["real_time_factor"] = 100.0
    page = render(fast)
    assert "| controller step p99 ≤ 50 µs | 1 | ✔ met |" in page
    assert "| ≥ 10× real time | 100 | ✔ met |" in page


def test_a_goal_is_a_bound_on_one_figure():
    at_most = Goal("late ≤ 0.5 %", ("loop", "late"), 0.005, percent=True)
    at_least = Goal("rate ≥ 10", ("rate",), 10, at_most=False)
    assert at_most.met({"loop": {"late": 0.005}})
    assert not at_most.met({"loop": {"late": 0.0051}})
    assert not at_most.met({"loop": {"late": math.nan}})
    assert at_least.met({"rate": 10})
    assert not at_least.met({"rate": 9.9})
