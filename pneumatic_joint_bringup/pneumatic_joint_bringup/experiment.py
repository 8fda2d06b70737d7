r"""The experiment command: N trials of a trajectory with a chosen law, joint, noise and mode.

    experiment --mode offline|lockstep|realtime --law p|pd|feedback|norm_optimal --trials 20 \
        [--profile default_joint] [--trajectory rest_move|sine|FILE.yaml] [--noise] \
        [--no-friction] [--no-learning] [--law-param key=value ...] [--gain key=value ...] \
        [--output report.json]

``offline`` composes the cores in this process (no ROS); ``lockstep`` and ``realtime`` start
the real node executables as separate processes and drive them through ``run_trajectory``.
Writes a JSON report ``{"mode", "law", "robot", "trajectory_id", "joints": [{"name",
"profile", "trials": [{"trial", "e_max_deg", "e_rms_deg", "complete"}, ...]}, ...], ...}``
(one entry per joint; one for the joint of ``--profile``) and prints one line per trial. Exit
status 0; 1 when the run was aborted before all its trials (the report holds those that ran);
2 for a bad configuration or a failure to run.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from pneumatic_joint_bringup.experiment_config import ExperimentConfig, report
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_control.controller_parameters import controller_parameters
from pneumatic_joint_ilc.law_config import DEFAULT_LAW, LAW_DEFAULTS


def key_value(text: str) -> tuple[str, object]:
    key, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"takes key=value, got {text!r}")
    for cast in (int, float):
        try:
            return key, cast(value)
        except ValueError:
            pass
    return key, value


def parse_args(argv=None) -> tuple[ExperimentConfig, argparse.Namespace]:
    parser = argparse.ArgumentParser(prog="experiment", description=__doc__.split("\n")[0])
    parser.add_argument("--mode", default="offline", choices=("offline", "lockstep",
                                                              "realtime"))
    add_run_options(parser)
    parser.add_argument("--noise", action="store_true", help="sensor noise on")
    parser.add_argument("--no-friction", action="store_true", help="plant friction off")
    parser.add_argument("--no-learning", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", type=Path, help="JSON report path (default: stdout only)")
    parser.add_argument("--log-dir", type=Path, help="node logs (ROS modes)")
    parser.add_argument("--table-dir", type=Path,
                        help="ILC table directory (ROS modes; default: a fresh temporary one)")
    args = parser.parse_args(argv)
    config = run_config(args, learning=not args.no_learning, noise=args.noise,
                        friction=not args.no_friction, seed=args.seed)
    return config, args


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """What experiment and demo both take: law, gains, joint or robot, trajectory, trials."""
    parser.add_argument("--law", default=DEFAULT_LAW, choices=sorted(LAW_DEFAULTS),
                        help="feedback (feedback-error learning), p (the paper's P-type), pd "
                        f"or norm_optimal (default {DEFAULT_LAW})")
    parser.add_argument("--law-param", action="append", type=key_value, default=[],
                        metavar="KEY=VALUE", help="override a parameter of the law")
    parser.add_argument("--gains-file",
                        help="controller gains YAML (a path, or a file name in the bringup's "
                        "config/, e.g. controller_paper.yaml; default controller.yaml)")
    parser.add_argument("--gain", action="append", type=key_value, default=[],
                        metavar="KEY=VALUE",
                        help="override a controller gain of the joint (config/controller.yaml "
                        "keys, SI), for the controller and the ILC's model; e.g. ki=0 runs a "
                        "PD position loop")
    parser.add_argument("--profile", default="default_joint")
    parser.add_argument("--robot", help="run every joint of this robot (cobot6, or a robot "
                        "YAML file) instead of the one joint of --profile")
    parser.add_argument("--trajectory", default="rest_move",
                        help="preset (rest_move, sine) or a trajectory YAML file (with --robot: "
                        "a robot trajectory file, or a preset every joint runs)")
    parser.add_argument("--trials", type=int, default=20)
    default = controller_parameters()["watchdog_timeout"].default
    parser.add_argument("--watchdog-ms", type=float,
                        help="realtime: the controller's plant-state watchdog, ms (default "
                        f"{default * 1e3:g}; a loaded shared machine may stall the plant's "
                        "states for longer)")


def run_config(args: argparse.Namespace, **more) -> ExperimentConfig:
    """The experiment of ``add_run_options``' options (and ``--mode``), with ``more`` fields.

    Raises:
        ValueError: a bad option (``ExperimentConfig``'s checks).
    """
    return ExperimentConfig(
        mode=args.mode, law=args.law, law_params=dict(args.law_param), gains=dict(args.gain),
        gains_file=args.gains_file, profile=args.profile, robot=args.robot,
        trajectory=args.trajectory, trials=args.trials,
        watchdog_timeout=None if args.watchdog_ms is None else args.watchdog_ms / 1000.0,
        **more)


def aborted_note(ran: int, wanted: int, log_dir: Path | None) -> str | None:
    """What to tell the user when a run ended after ``ran`` of ``wanted`` trials, else None."""
    if ran >= wanted:
        return None
    return (f"only {ran} of {wanted} trials ran: the run was aborted ("
            + (f"the controller's log in {log_dir} says why; " if log_dir else
               "--log-dir DIR keeps the nodes' logs, the controller's says why; ")
            + "in realtime mode a stall of the plant longer than the watchdog does that, "
            "--watchdog-ms 100 tolerates more)")


def foreign_note(rows: list[dict]) -> str | None:
    """What to tell the user when trials saw messages without the stack's MAC, else None.

    ``rows``: a joint's rows of ``trial_entry``, one per trial (a trial's result counts the
    messages its controller refused, the same in every joint's row).
    """
    foreign = {row["trial"]: row["foreign_messages"] for row in rows
               if row.get("foreign_messages")}
    if not foreign:
        return None
    return ("foreign traffic: the controller ignored messages without this stack's MAC in "
            + ", ".join(f"trial {trial} ({count})" for trial, count in foreign.items())
            + ": another process publishes on the stack's topics (nothing of it was taken)")


def print_trial(entries: list[dict]) -> None:
    """A trial's line: every joint's e_max and e_rms, in the robot's order."""
    first = entries[0]
    sources = sorted({entry.get("table_source", "") or "-" for entry in entries})
    print(f"trial {first['trial']:3d}  e_max "
          + " ".join(f"{entry['e_max_deg']:9.5f}" for entry in entries) + " deg  e_rms "
          + " ".join(f"{entry['e_rms_deg']:9.5f}" for entry in entries) + " deg  "
          f"{'complete' if all(e['complete'] for e in entries) else 'INCOMPLETE'}  "
          f"table {'/'.join(sources):8s}  {first.get('elapsed_s', 0):7.1f} s", flush=True)


def joint_rows(trials: list[list[dict]], joints: int) -> list[list[dict]]:
    """Per joint its rows, from the rows of each trial (``joints``: for a run of no trial)."""
    return [list(rows) for rows in zip(*trials, strict=True)] if trials else \
        [[] for _ in range(joints)]


def run(config: ExperimentConfig, args: argparse.Namespace) -> dict:
    """The experiment: offline in this process, or on a node stack in its own ROS domain."""
    if config.mode == "offline":
        result = run_offline(config, print_trial)
        for joint in result["joints"]:
            if joint["convergence_note"]:
                print(f"experiment: warning: {joint['name']}: {joint['convergence_note']}",
                      file=sys.stderr)
        return result
    from pneumatic_joint_bringup.domain import own_domain
    from pneumatic_joint_bringup.stack import run_stack

    robot = config.joint_robot()
    with tempfile.TemporaryDirectory(prefix="ilc_tables_") as fresh, own_domain():
        log_dir = args.log_dir or Path(fresh) / "logs"
        tid, trials = run_stack(config, log_dir, print_trial,
                                table_dir=args.table_dir or Path(fresh))
    return report(config, robot, tid, joint_rows(trials, len(robot.joints)))


def main(argv=None) -> int:
    try:
        config, args = parse_args(argv)
        result = run(config, args)
    except (ValueError, RuntimeError, TimeoutError, OSError) as exc:
        print(f"experiment: {exc}", file=sys.stderr)
        return 2
    text = json.dumps(result, indent=2)
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(text + "\n")
        print(f"report: {args.output}")
    rows = result["joints"][0]["trials"]
    notes = [note for note in (aborted_note(len(rows), config.trials, args.log_dir),
                               foreign_note(rows)) if note is not None]
    for note in notes:  # the report holds the trials that ran; the exit status says so
        print(f"experiment: {note}", file=sys.stderr)
    return 1 if notes else 0


if __name__ == "__main__":
    sys.exit(main())
