"""The demo (README command one): the paper's experiment on this machine.

Starts plant, controller, ilc and recorder as separate processes (lockstep by default,
``--mode realtime`` for the wall-clock loop), calls ``run_trajectory`` for 20 trials of the
default trajectory with learning on, prints one line per trial, stops every process with
SIGINT, and leaves ``runs/<timestamp>/`` with the bag, ``report.json``, ``report.md`` and the
plots (paper Fig. 7a-c). Learned tables persist in ``runs/tables``: a second demo continues
learning where the first stopped, unless ``--fresh``. ``--live-view`` starts the Foxglove
bridge (``live_view``) beside the stack, to watch the run live in Foxglove.

``--robot cobot6`` runs a whole robot instead: the same nodes serve all its joints, every
joint learning its own table (in ``runs/tables/<robot>/<joint>``);
``report.md`` has a row per joint and the convergence of all, each joint's own report is in
``<joint>/``.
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
    add_tuning_options,
    add_watchdog_option,
    foreign_note,
    print_robot_trial,
    print_trial,
    watchdog_timeout,
)
from pneumatic_joint_bringup.experiment_config import (
    ExperimentConfig,
    report,
    resolve_cycle,
    resolve_robot_trajectory,
    robot_report,
)
from pneumatic_joint_bringup.joint_config import share_dir
from pneumatic_joint_bringup.live_view import HOST, LAYOUT, default_port
from pneumatic_joint_bringup.offline import robot_cycle
from pneumatic_joint_bringup.report.bag_reader import load_trials_from_bag
from pneumatic_joint_bringup.report.markdown import write_report
from pneumatic_joint_bringup.report.robot_report import write_robot_report
from pneumatic_joint_bringup.stack import run_stack
from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_ilc.law_config import DEFAULT_LAW, LAW_DEFAULTS
from pneumatic_joint_ilc.table_store import TableStore

#: What the demo records by default: everything the report and a replay of the learning
#: need. plant_state and valve_command (1 kHz each, what trial_sample carries already at the
#: trial's samples) only with --record-all: recording costs the lockstep loop throughput.
DEMO_TOPICS = ("trial_sample", "trial_result", "run_event", "feedforward_table",
               "joint_states", "loop_timing", "/clock")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n")[0])
    parser.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--law", default=DEFAULT_LAW, choices=sorted(LAW_DEFAULTS),
                        help=f"learning law (default {DEFAULT_LAW}): feedback, p (the "
                             "paper's), pd, norm_optimal")
    add_tuning_options(parser)
    parser.add_argument("--profile", default="default_joint")
    parser.add_argument("--robot", help="run every joint of this robot (a name such as cobot6, "
                        "or a robot YAML file) instead of the one joint of --profile")
    parser.add_argument("--trajectory", default="rest_move",
                        help="preset (rest_move, sine) or a trajectory YAML file (with "
                        "--robot: a robot trajectory file, or a preset every joint runs)")
    parser.add_argument("--fresh", action="store_true",
                        help="forget the learned table of the trajectory first")
    parser.add_argument("--record-all", action="store_true",
                        help="record every topic of the stack (plant_state, valve_command too)")
    parser.add_argument("--runs", type=Path, default=Path("runs"),
                        help="where runs/<timestamp>/ and runs/tables go")
    parser.add_argument("--live-view", action="store_true",
                        help=f"serve the run to Foxglove on ws://{HOST}:{default_port()} (the "
                             "live_view bridge)")
    add_watchdog_option(parser)
    args = parser.parse_args(argv)
    try:
        config = ExperimentConfig(mode=args.mode, law=args.law, profile=args.profile,
                                  trajectory=args.trajectory, trials=args.trials,
                                  gains=dict(args.gain), gains_file=args.gains_file,
                                  law_params=dict(args.law_param),
                                  watchdog_timeout=watchdog_timeout(args), robot=args.robot)
        if config.robot is None:
            trajectory_id = resolve_cycle(config, load_profile(config.profile)).trajectory_id
        else:
            robot = config.joint_robot()
            # Refused here, not by the controller; its cycle's id keys the joints' tables.
            trajectory_id = robot_cycle(config, robot,
                                        resolve_robot_trajectory(config, robot)).trajectory_id
    except ValueError as exc:
        parser.error(str(exc))  # exits 2 with the usage line, before anything is started
    run_dir = args.runs / time.strftime("%Y%m%d-%H%M%S")
    tables = args.runs / "tables"
    run_dir.mkdir(parents=True)
    if config.robot is not None:
        return _robot_demo(config, robot, args, run_dir, tables / robot.name, trajectory_id)
    if args.fresh and TableStore(tables).forget(trajectory_id):
        print(f"demo: forgot the learned table of {trajectory_id}")
    print(f"demo: {config.trials} trials of the default trajectory, law {config.law}, "
          f"{config.mode} mode; plant, controller, ilc and recorder as processes", flush=True)
    if args.live_view:
        print(f"demo: live view: in Foxglove, Open connection > Foxglove WebSocket > "
              f"ws://{HOST}:{default_port()}; layout {share_dir() / LAYOUT}", flush=True)
    started = time.monotonic()
    with own_domain():
        tid, trials = run_stack(config, run_dir / "logs", print_trial, table_dir=tables,
                                bag=run_dir / "bag", bag_topics=None if args.record_all
                                else list(DEMO_TOPICS), live_view=args.live_view)
    result = report(config, tid, trials, wall_time_s=round(time.monotonic() - started, 1))
    (run_dir / "report.json").write_text(json.dumps(result, indent=2) + "\n")
    notes = _notes(trials, config.trials, run_dir / "logs")
    if trials:  # a run aborted before its first trial ended has nothing to plot
        markdown = write_report(load_trials_from_bag(run_dir / "bag"), run_dir,
                                title=f"ILC demo: {config.law} law, {config.mode}")
        first, last = trials[0], trials[-1]
        print(f"demo: e_max {first['e_max_deg']:.4f} deg (trial {first['trial']}) -> "
              f"{last['e_max_deg']:.4f} deg (trial {last['trial']}), "
              f"{time.monotonic() - started:.0f} s")
    for note in notes:
        print(f"demo: {note}")
    print(f"demo: bag {run_dir / 'bag'}")
    if trials:
        print(f"demo: report {markdown} (plots beside it)")
    return 1 if notes else 0


def _robot_demo(config: ExperimentConfig, robot, args, run_dir: Path, tables: Path,
                trajectory_id: str) -> int:
    """The demo of a whole robot (``--robot``); the exit status."""
    names = robot.joint_names
    if args.fresh and any([TableStore(tables / name).forget(trajectory_id) for name in names]):
        print(f"demo: forgot the learned tables of {trajectory_id}")
    print(f"demo: {config.trials} trials of '{config.trajectory}' on {robot.name} "
          f"({', '.join(robot.joint_names)}), law {config.law}, {config.mode} mode; "
          "plant, controller, ilc and recorder as processes", flush=True)
    started = time.monotonic()
    with own_domain():
        tid, trials = run_stack(config, run_dir / "logs", print_robot_trial, table_dir=tables,
                                bag=run_dir / "bag", bag_topics=None if args.record_all
                                else list(DEMO_TOPICS))
    joint_trials = [list(rows) for rows in zip(*trials, strict=True)] if trials else \
        [[] for _ in robot.joints]
    result = robot_report(config, robot, tid, joint_trials,
                          wall_time_s=round(time.monotonic() - started, 1))
    (run_dir / "report.json").write_text(json.dumps(result, indent=2) + "\n")
    notes = _notes(trials, config.trials, run_dir / "logs")
    if trials:
        joints = [(joint.name, load_trials_from_bag(run_dir / "bag", joint=i))
                  for i, joint in enumerate(robot.joints)]
        markdown = write_robot_report(result, run_dir, f"ILC demo: {robot.name}, {config.law} "
                                                       f"law, {config.mode}", joints)
        for joint, rows in zip(robot.joints, joint_trials, strict=True):
            first, last = rows[0], rows[-1]
            print(f"demo: {joint.name:16s} e_max {first['e_max_deg']:.4f} deg -> "
                  f"{last['e_max_deg']:.4f} deg ({first['e_max_deg'] / last['e_max_deg']:.0f}x)")
        print(f"demo: {time.monotonic() - started:.0f} s; report {markdown}")
    for note in notes:
        print(f"demo: {note}")
    return 1 if notes else 0


def _notes(trials: list, wanted: int, log_dir: Path) -> list[str]:
    """What to tell the user after the run: trials missing, foreign traffic (the exit is 1)."""
    return [note for note in (aborted_note(len(trials), wanted, log_dir), foreign_note(trials))
            if note is not None]


if __name__ == "__main__":
    sys.exit(main())
