r"""The trajectory suite: every law on every suite trajectory, offline, in one table.

    suite [--trials 20] [--laws feedback,p_paper_loop] [--joints hand_axis] \
        [--cases default_rest_move,...] [--output-dir docs/results] [--jobs 2]

The suite (``config/suite.yaml``) lists trajectory files (``trajectories/``) with the joint each
runs on, optionally on a plant that differs from that joint's nominal profile (a plant variant
of ``pneumatic_joint_description/plants``; controller and law keep the nominal model), and the
laws with the controller gains each runs under. Each (law, case) is an offline experiment
(plant with friction, no plant reset, the shipped trial protocol). Writes ``suite.json`` (every
trial of every run) and ``suite.md`` (one row per run: e_max(1), e_max(N), e_max(1)/e_max(N),
e_rms(3)/e_rms(1), the worst step e_max(j+1)/e_max(j), the largest start-state error after
trial 1 and that of the last trial, the trials to a 95 % RMS cut and the settled plateau error
of trial 1 and of the last; first the median and the worst per law and joint, with the command
that reruns that row). ``--readme`` puts a compact summary into the README: one row per law,
per joint profile and over each profile's plant variants, the median and the worst
e_max(1)/e_max(N), the largest step and the trials to 95 %.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.generated_block import replace_block
from pneumatic_joint_bringup.joint_config import share_dir
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_control.trajectory import Trajectory
from pneumatic_joint_description.bounded_input import InputError, read_yaml_file
from pneumatic_joint_ilc.trial_record import TrialRecord

#: A plateau (the reference at rest) counts from this length on, s.
PLATEAU_MIN_LENGTH = 0.3
#: Its error counts once it has settled: from this time after it began (at most half of it), s.
PLATEAU_SETTLE_TIME = 0.5
#: The RMS cut of "trials to 95 %": the first trial j with e_rms(j) <= this times e_rms(1).
RMS_CUT = 0.05


def load_suite(path: Path | None = None) -> tuple[list[dict], dict[str, dict]]:
    """The suite's cases and laws.

    The cases are ``{"name", "trajectory": path, "profile", "plant"}`` (``plant`` a plant
    variant or None); the laws map name -> ``{"law", "law_params", "gains_file", "gains"}``.

    Raises:
        ValueError: an unreadable or malformed suite file, naming what is wrong.
    """
    share = share_dir()
    path = path or share / "config" / "suite.yaml"
    try:
        data = read_yaml_file(path)
    except (OSError, InputError) as exc:
        raise ValueError(f"cannot read the suite {path}: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("cases"), list) \
            or not isinstance(data.get("laws"), dict):
        raise ValueError(f"{path}: needs a list 'cases' and a mapping 'laws'")
    cases = []
    for i, case in enumerate(data["cases"]):
        if not isinstance(case, dict) or not {"trajectory", "profile"} <= set(case) \
                or set(case) - {"trajectory", "profile", "plant"}:
            raise ValueError(f"{path}: cases[{i}] must be {{trajectory, profile, plant?}}")
        file = share / "trajectories" / case["trajectory"]
        name = Path(case["trajectory"]).stem
        if case["profile"] != "default_joint":
            name = f"{name}@{case['profile']}"
        plant = case.get("plant")
        if plant is not None:
            name = f"{name}+{plant}"
        cases.append({"name": name, "trajectory": str(file), "profile": case["profile"],
                      "plant": plant})
    laws = {}
    for name, spec in data["laws"].items():
        if not isinstance(spec, dict) or "law" not in spec \
                or set(spec) - {"law", "law_params", "gains_file", "gains"}:
            raise ValueError(f"{path}: laws.{name} must be {{law, law_params?, gains_file?, "
                             "gains?}")
        laws[name] = {"law": spec["law"], "law_params": dict(spec.get("law_params") or {}),
                      "gains_file": spec.get("gains_file"), "gains": dict(spec.get("gains") or {})}
    return cases, laws


def run_case(job: tuple[str, dict, dict, int]) -> dict:
    """One (law, case) run offline: its row of the suite."""
    law_name, law, case, trials = job
    plateau: list[float] = []

    def on_record(_joint: int, record: TrialRecord, cycle: Trajectory) -> None:
        plateau.append(plateau_error(record.reference, record.error, cycle.tracked, cycle.dt))

    try:
        config = ExperimentConfig(law=law["law"], law_params=law["law_params"],
                                  gains_file=law["gains_file"], gains=law["gains"],
                                  profile=case["profile"], plant=case.get("plant"),
                                  trajectory=case["trajectory"], trials=trials)
        joint, = run_offline(config, on_record=on_record)["joints"]  # a case is of one joint
    except ValueError as exc:  # a law refused for this joint (its bound), a bad file
        return {"law": law_name, "case": case["name"], "refused": str(exc)}
    e_rms = [t["e_rms_deg"] for t in joint["trials"]]
    return {"law": law_name, "case": case["name"], **figures(joint["trials"]),
            "trials_to_95": next((j for j, value in enumerate(e_rms, 1)
                                  if value <= RMS_CUT * e_rms[0]), None),
            "plateau_error_first_deg": math.degrees(plateau[0]),
            "plateau_error_last_deg": math.degrees(plateau[-1]),
            "convergence_bound": joint["convergence_bound"],
            "trials": [{key: t[key] for key in ("trial", "e_max_deg", "e_rms_deg",
                                                 "start_error_deg", "complete")}
                       for t in joint["trials"]]}


def figures(trials: list[dict]) -> dict:
    """The suite's figures of one run (errors in degrees)."""
    e_max = [t["e_max_deg"] for t in trials]
    e_rms = [t["e_rms_deg"] for t in trials]
    steps = [b / a for a, b in itertools.pairwise(e_max) if a > 0]
    return {"e_max_first_deg": e_max[0], "e_max_last_deg": e_max[-1],
            "reduction": e_max[0] / e_max[-1] if e_max[-1] > 0 else float("inf"),
            "rms_ratio_3": e_rms[2] / e_rms[0] if len(e_rms) >= 3 and e_rms[0] > 0 else None,
            "worst_step": max(steps) if steps else None,
            "max_start_error_deg": max((abs(t["start_error_deg"]) for t in trials[1:]),
                                       default=0.0),
            "last_start_error_deg": abs(trials[-1]["start_error_deg"]),
            "complete": all(t["complete"] for t in trials)}


def plateau_error(reference: np.ndarray, error: np.ndarray, tracked: int, dt: float) -> float:
    """The largest settled error on the plateaus of a trial, rad (0 without plateaus).

    A plateau is a run of samples of the requested motion (k < ``tracked``) where the reference
    does not change, at least ``PLATEAU_MIN_LENGTH`` long; it counts from
    ``PLATEAU_SETTLE_TIME`` after its start, or from its middle if it is shorter than twice
    that: what a position loop holds once the move into the plateau has settled.

    Args:
        reference: φ_d[k], rad, shape (N,).
        error: e[k] = φ_d[k] - φ[k], rad, shape (N,).
        tracked: The samples of the requested motion.
        dt: Sample period, s.
    """
    still = np.diff(np.asarray(reference[:tracked], dtype=float)) == 0.0
    error = np.abs(np.asarray(error[1:tracked], dtype=float))
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still.astype(np.int8), [0]])))
    worst = 0.0
    for start, end in zip(edges[::2], edges[1::2], strict=True):
        length = (end - start) * dt
        if length >= PLATEAU_MIN_LENGTH:
            settled = start + round(min(PLATEAU_SETTLE_TIME, length / 2.0) / dt)
            worst = max(worst, float(np.max(error[settled:end])))
    return worst


def refigured(rows: list[dict]) -> list[dict]:
    """The rows with their figures computed again from their trials.

    A JSON of an older version of ``figures`` thus renders as a current one.
    """
    return [row if "refused" in row else {**row, **figures(row["trials"])} for row in rows]


def _fmt(value, spec: str) -> str:
    return "–" if value is None else format(value, spec)


def markdown(rows: list[dict], trials: int) -> str:
    """The suite table in Markdown: per law the median and the worst case, then per run."""
    return summary_markdown(rows) + "\n" + runs_markdown(rows, trials)


def _extended(rows: list[dict]) -> bool:
    """Whether every run holds the trial-count and plateau figures (a current suite's do)."""
    return all("trials_to_95" in r for r in rows if "refused" not in r)


def runs_markdown(rows: list[dict], trials: int) -> str:
    """One row per (law, trajectory) run."""
    extended = _extended(rows)
    more = (f" trials to 95 % | plateau error(1) ° | plateau error({trials}) ° |"
            if extended else "")
    lines = [f"| law | trajectory | e_max(1) ° | e_max({trials}) ° | e_max(1)/e_max({trials}) | "
             f"e_rms(3)/e_rms(1) | worst step | largest start error ° | start error({trials}) ° |"
             + more, "|---|---|---:|---:|---:|---:|---:|---:|---:|" + "---:|" * 3 * extended]
    for r in rows:
        if "refused" in r:
            lines.append(f"| {r['law']} | {r['case']} | refused: {r['refused']} ||||||| "
                         + "|||" * extended)
            continue
        line = (f"| {r['law']} | {r['case']} | {r['e_max_first_deg']:.4f} | "
                f"{r['e_max_last_deg']:.4f} | {r['reduction']:.1f}× | "
                f"{_fmt(r['rms_ratio_3'], '.3f')} | {_fmt(r['worst_step'], '.2f')} | "
                f"{r['max_start_error_deg']:.4f} | {r['last_start_error_deg']:.4f} |")
        if extended:
            line += (f" {_fmt(r['trials_to_95'], 'd')} | {r['plateau_error_first_deg']:.4f} | "
                     f"{r['plateau_error_last_deg']:.4f} |")
        lines.append(line)
    return "\n".join(lines) + "\n"


def summary_markdown(rows: list[dict]) -> str:
    """Per law and joint (and plant variant): the median and the worst run."""
    rows = [r for r in rows if "refused" not in r]
    extended = _extended(rows)
    lines = ["| law | joint | runs | median e_max(1)/e_max(N) | worst | median "
             "e_rms(3)/e_rms(1) | largest step e_max(j+1)/e_max(j) | "
             + ("median trials to 95 % | worst | worst plateau error(1) ° | " if extended else "")
             + "rerun |", "|---|---|---:|---:|---:|---:|---:|" + "---:|" * 3 * extended + "---|"]
    for law, joint, group in summary_groups(rows):
        red = [r["reduction"] for r in group]
        rms = [r["rms_ratio_3"] for r in group if r["rms_ratio_3"] is not None]
        step = [r["worst_step"] for r in group if r["worst_step"] is not None]
        line = (f"| {law} | {joint} | {len(group)} | {statistics.median(red):.1f}× | "
                f"{min(red):.1f}× | {_fmt(statistics.median(rms) if rms else None, '.3f')} "
                f"| {_fmt(max(step) if step else None, '.2f')} | ")
        if extended:
            line += (_trials_to_95(group).replace("/", " | ") + " | "
                     f"{max(r['plateau_error_first_deg'] for r in group):.4f} | ")
        lines.append(line + f"`suite --laws {law} --joints {joint}` |")
    return "\n".join(lines) + "\n"


def _trial_count(count: float, runs: int) -> str:
    return f">{runs}" if count > runs else f"{count:g}"


def case_joint(case: str) -> str:
    """The joint of a case name, ``trajectory[@profile][+plant]``: ``profile[+plant]``.

    No ``@``: the default joint; ``+plant``: on that plant variant.
    """
    rest, plus, plant = case.partition("+")
    return (rest.partition("@")[2] or "default_joint") + plus + plant


def summary_groups(rows: list[dict]):
    """(law, joint, rows) per law and joint profile, in the order of the rows."""
    keys: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        keys.setdefault((r["law"], case_joint(r["case"])), []).append(r)
    return [(law, joint, group) for (law, joint), group in keys.items()]


README_BEGIN = "<!-- suite summary: generated by python -m pneumatic_joint_bringup.suite -->"
README_END = "<!-- end of suite summary -->"


def readme_block(rows: list[dict]) -> str:
    """The README's suite block: the compact summary between its markers."""
    return f"{README_BEGIN}\n{compact_markdown(rows)}{README_END}"


def compact_markdown(rows: list[dict]) -> str:
    """One row per law: per joint profile, and per profile over all its plant variants.

    Per group "median/worst" e_max(1)/e_max(N), the largest step e_max(j+1)/e_max(j) and
    "median/worst" trials to 95 % (``summary_markdown`` has them per plant variant, with the
    e_rms and plateau figures; the README's text says what the columns are).
    """
    rows = [r for r in rows if "refused" not in r]
    groups: dict[str, dict[str, list[dict]]] = {}
    for r in rows:
        profile, plus, _plant = case_joint(r["case"]).partition("+")
        groups.setdefault(profile + ("+plants" if plus else ""), {}) \
            .setdefault(r["law"], []).append(r)
    laws = list(dict.fromkeys(r["law"] for r in rows))
    header = "| law |" + "".join(f" {g} × | step | to 95 % |" for g in groups)
    lines = [header, "|---|" + "---:|" * 3 * len(groups)]
    for law in laws:
        cells = [law]
        for by_law in groups.values():
            group = by_law.get(law)
            if not group:
                cells += ["–"] * 3
                continue
            red = [r["reduction"] for r in group]
            step = [r["worst_step"] for r in group if r["worst_step"] is not None]
            cells += [f"{_ratio(statistics.median(red))}/{_ratio(min(red))}",
                      _fmt(max(step) if step else None, ".2f"), _trials_to_95(group)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _ratio(value: float) -> str:
    """A reduction in three digits at most: 140, 36.1, 0.059."""
    return format(value, ".0f" if value >= 100 else ".1f" if value >= 1 else ".2g")


def _trials_to_95(group: list[dict]) -> str:
    """Median/worst trials to 95 % of the runs of a group ("–" if a run lacks them)."""
    if not _extended(group):
        return "–"
    # a run that never reached the cut counts as one trial more than it ran: ">N"
    runs = len(group[0]["trials"])
    reached = [r["trials_to_95"] or runs + 1 for r in group]
    return f"{_trial_count(statistics.median(reached), runs)}/{_trial_count(max(reached), runs)}"


def update_readme(path: Path, rows: list[dict]) -> None:
    """Replace the suite block of the README at ``path`` (it must have the markers)."""
    path.write_text(replace_block(path.read_text(), README_BEGIN, README_END,
                                  readme_block(rows), str(path)))


def _names(text: str | None) -> list[str] | None:
    return None if text is None else [n for n in text.split(",") if n]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="suite", description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--laws", help="comma-separated law names of the suite (default: all)")
    parser.add_argument("--joints", help="comma-separated joint profiles (default: all)")
    parser.add_argument("--cases", help="comma-separated case names (default: all)")
    parser.add_argument("--suite", type=Path, help="suite file (default: the shipped one)")
    parser.add_argument("--output-dir", type=Path, default=Path("docs/results"))
    parser.add_argument("--jobs", type=int, default=2, help="parallel processes")
    parser.add_argument("--render", action="store_true",
                        help="run nothing: render suite.md (and --readme) from the suite.json "
                        "in --output-dir")
    parser.add_argument("--readme", type=Path,
                        help="also replace the suite block of this README")
    args = parser.parse_args(argv)
    if args.render:
        try:
            document = json.loads((args.output_dir / "suite.json").read_text())
            write_tables(args, refigured(document["runs"]), document["trials"],
                         write_json=False)
        except (OSError, ValueError, KeyError) as exc:
            print(f"suite: {exc}", file=sys.stderr)
            return 2
        return 0
    try:
        cases, laws = load_suite(args.suite)
        wanted_laws, wanted_cases = _names(args.laws), _names(args.cases)
        wanted_joints = _names(args.joints)
        for wanted, known, what in ((wanted_laws, laws, "law"),
                                    (wanted_cases, [c["name"] for c in cases], "case"),
                                    (wanted_joints, {case_joint(c["name"]) for c in cases},
                                     "joint")):
            unknown = sorted(set(wanted or []) - set(known))
            if unknown:
                raise ValueError(f"unknown {what}(s) {unknown}; known: {sorted(known)}")
        jobs = [(name, law, case, args.trials) for name, law in laws.items()
                if wanted_laws is None or name in wanted_laws
                for case in cases if (wanted_cases is None or case["name"] in wanted_cases)
                and (wanted_joints is None or case_joint(case["name"]) in wanted_joints)]
        with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            rows = []
            for row in pool.map(run_case, jobs):
                if "refused" in row:
                    print(f"{row['law']:14s} {row['case']:32s} refused: {row['refused']}")
                else:
                    print(f"{row['law']:14s} {row['case']:32s} {row['e_max_first_deg']:8.4f} "
                          f"-> {row['e_max_last_deg']:8.4f} deg  {row['reduction']:7.1f}x  "
                          f"worst step {_fmt(row['worst_step'], '.2f')}", flush=True)
                rows.append(row)
    except (ValueError, OSError) as exc:
        print(f"suite: {exc}", file=sys.stderr)
        return 2
    try:
        write_tables(args, rows, args.trials, write_json=True)
    except (OSError, ValueError) as exc:
        print(f"suite: {exc}", file=sys.stderr)
        return 2
    return 0


def write_tables(args: argparse.Namespace, rows: list[dict], trials: int,
                 write_json: bool) -> None:
    """suite.json (when ``write_json``), suite.md and the README block (``--readme``)."""
    args.output_dir.mkdir(parents=True, exist_ok=True)
    if write_json:
        (args.output_dir / "suite.json").write_text(json.dumps(
            {"trials": trials, "runs": rows}, indent=1) + "\n")
    (args.output_dir / "suite.md").write_text(markdown(rows, trials))
    if args.readme is not None:
        update_readme(args.readme, rows)
    print(f"suite: {args.output_dir / 'suite.md'}"
          + (f", {args.readme}" if args.readme is not None else ""))


if __name__ == "__main__":
    sys.exit(main())
