"""The demo (README command one): the paper's experiment on this machine.

Starts plant, controller, ilc and recorder as separate processes (lockstep by default,
``--mode realtime`` for the wall-clock loop), calls ``run_trajectory`` for 20 trials of the
default trajectory with learning on, prints one line per trial, stops every process with
SIGINT, and leaves ``runs/<timestamp>/`` with the bag, ``report.json`` and the reports:
``report.md`` has a row per joint and the convergence of all, each joint's own report (its
table and the plots of paper Fig. 7a-c) is in ``<joint>/``. Learned tables persist in
``runs/tables``: a second demo continues learning where the first stopped, unless
``--fresh``. ``--live-view`` starts the Foxglove bridge (``live_view``) beside the stack, to
watch the run live in Foxglove.

``--robot cobot6`` runs a whole robot instead of the one joint of ``--profile``: the same
nodes serve all its joints, every joint learning its own table (in
``runs/tables/<robot>/<joint>``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from pneumatic_joint_bringup.domain import own_domain
from pneumatic_joint_bringup.experiment import (
    aborted_note,
    add_run_options,
    foreign_note,
    joint_rows,
    print_trial,
    run_config,
)
from pneumatic_joint_bringup.experiment_config import report, resolve_trajectory
from pneumatic_joint_bringup.joint_config import share_dir
from pneumatic_joint_bringup.live_view import HOST, LAYOUT, default_port
from pneumatic_joint_bringup.offline import robot_cycle
from pneumatic_joint_bringup.report.bag_reader import load_trials_from_bag
from pneumatic_joint_bringup.report.run_report import write_report
from pneumatic_joint_bringup.stack import run_stack
from pneumatic_joint_ilc.table_store import TableStore

#: What the demo records by default: everything the report and a replay of the learning
#: need. plant_state and valve_command (1 kHz each, what trial_sample carries already at the
#: trial's samples) only with --record-all: recording costs the lockstep loop throughput.
DEMO_TOPICS = ("trial_sample", "trial_result", "run_event", "feedforward_table",
               "joint_states", "loop_timing", "/clock")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n")[0])
    parser.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    add_run_options(parser)
    parser.add_argument("--fresh", action="store_true",
                        help="forget the learned table of the trajectory first")
    parser.add_argument("--record-all", action="store_true",
                        help="record every topic of the stack (plant_state, valve_command too)")
    parser.add_argument("--runs", type=Path, default=Path("runs"),
                        help="where runs/<timestamp>/ and runs/tables go")
    parser.add_argument("--live-view", action="store_true",
                        help=f"serve the run to Foxglove on ws://{HOST}:{default_port()} (the "
                             "live_view bridge)")
    args = parser.parse_args(argv)
    try:
        config = run_config(args)
        robot = config.joint_robot()
        # Refused here, not by the controller; its cycle's id keys the joints' tables.
        trajectory_id = robot_cycle(config, robot,
                                    resolve_trajectory(config, robot)).trajectory_id
    except ValueError as exc:
        parser.error(str(exc))  # exits 2 with the usage line, before anything is started
    run_dir = args.runs / time.strftime("%Y%m%d-%H%M%S")
    run_dir.mkdir(parents=True)
    # The one joint of --profile keeps its tables in runs/tables, a robot's joints theirs in
    # runs/tables/<robot>/<joint> (the nodes' table_dir and table_dir/<joint>).
    if config.robot is None:
        table_dir, joint_tables = args.runs / "tables", [args.runs / "tables"]
    else:
        table_dir = args.runs / "tables" / robot.name
        joint_tables = [table_dir / name for name in robot.joint_names]
    if args.fresh and any([TableStore(tables).forget(trajectory_id) for tables in joint_tables]):
        print(f"demo: forgot the learned tables of {trajectory_id}")
    print(f"demo: {config.trials} trials of '{config.trajectory}' on {robot.name} "
          f"({', '.join(robot.joint_names)}), law {config.law}, {config.mode} mode; "
          "plant, controller, ilc and recorder as processes", flush=True)
    if args.live_view:
        print(f"demo: live view: in Foxglove, Open connection > Foxglove WebSocket > "
              f"ws://{HOST}:{default_port()}; layout {share_dir() / LAYOUT}", flush=True)
    started = time.monotonic()
    with own_domain():
        tid, trials = run_stack(config, run_dir / "logs", print_trial, table_dir=table_dir,
                                bag=run_dir / "bag", bag_topics=None if args.record_all
                                else list(DEMO_TOPICS), live_view=args.live_view)
    joint_trials = joint_rows(trials, len(robot.joints))
    result = report(config, robot, tid, joint_trials,
                    wall_time_s=round(time.monotonic() - started, 1))
    (run_dir / "report.json").write_text(json.dumps(result, indent=2) + "\n")
    notes = [note for note in (aborted_note(len(trials), config.trials, run_dir / "logs"),
                               foreign_note(joint_trials[0])) if note is not None]
    if trials:  # a run aborted before its first trial ended has nothing to plot
        joints = [(joint.name, load_trials_from_bag(run_dir / "bag", joint=i))
                  for i, joint in enumerate(robot.joints)]
        markdown = write_report(result, run_dir, f"ILC demo: {robot.name}, {config.law} law, "
                                                 f"{config.mode}", joints)
        for joint, rows in zip(robot.joints, joint_trials, strict=True):
            first, last = rows[0], rows[-1]
            print(f"demo: {joint.name:16s} e_max {first['e_max_deg']:.4f} deg (trial "
                  f"{first['trial']}) -> {last['e_max_deg']:.4f} deg (trial {last['trial']})")
    for note in notes:
        print(f"demo: {note}")
    print(f"demo: bag {run_dir / 'bag'}")
    if trials:
        print(f"demo: report {markdown} (each joint's report and plots in its folder), "
              f"{time.monotonic() - started:.0f} s")
    return 1 if notes else 0


if __name__ == "__main__":
    sys.exit(main())
