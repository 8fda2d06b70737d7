"""The ``report`` command: the report of a bag or JSON report, a summary line on stdout.

Errors (missing or corrupt bag or JSON, no trial topics) exit with status 2 and one line on
stderr.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pneumatic_joint_bringup.report.bag_reader import load_trials_from_bag
from pneumatic_joint_bringup.report.errors import ReportError
from pneumatic_joint_bringup.report.json_reader import load_trials_from_json
from pneumatic_joint_bringup.report.markdown import DEFAULT_TITLE, write_report
from pneumatic_joint_bringup.report.trials import convergence_summary


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="report", description="Convergence report (table and Fig. 7a–c) of a run, from a "
        "rosbag2 bag of the recorder or an experiment JSON report.")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--bag", type=Path, metavar="DIR", help="rosbag2 bag directory")
    source.add_argument("--json", type=Path, metavar="FILE", help="experiment JSON report")
    parser.add_argument("--output", type=Path, required=True, metavar="DIR",
                        help="directory for report.md and the PNG figures (created)")
    parser.add_argument("--namespace", default="",
                        help="namespace of the joint stack in the bag, e.g. /wrist")
    parser.add_argument("--run", type=int, default=-1,
                        help="run of the bag, 1-based; negative from the end (default: last)")
    parser.add_argument("--sample-period", type=float, metavar="S",
                        help="sample period in s (default: from the bag, else 0.001)")
    parser.add_argument("--joint", type=int, metavar="I",
                        help="the report of the joint of index I (0-based, in the robot's "
                        "order); needed for a run of several joints")
    parser.add_argument("--title", default=DEFAULT_TITLE, help="title of report.md")
    args = parser.parse_args(argv)
    if args.json is not None and (args.namespace or args.run != -1
                                  or args.sample_period is not None):
        parser.error("--namespace, --run and --sample-period apply to --bag only")
    if args.joint is not None and args.joint < 0:
        parser.error(f"--joint must be >= 0, got {args.joint}")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        if args.bag is not None:
            data = load_trials_from_bag(args.bag, args.namespace, run=args.run,
                                        sample_period=args.sample_period, joint=args.joint)
        else:
            data = load_trials_from_json(args.json, joint=args.joint)
        path = write_report(data, args.output, title=args.title)
    except ReportError as exc:
        print(f"report: error: {exc}", file=sys.stderr)
        return 2
    s = convergence_summary(data)
    print(f"report: {len(data.trials)} trials; e_max {s['e_max_first_deg']:.4g}° (trial "
          f"{s['first']}) -> {s['e_max_last_deg']:.4g}° (trial {s['last']}); {path}")
    return 0

