"""Start a run on a running joint stack and follow it to its end.

``ros2 service call`` and ``ros2 topic echo`` in one command, for a machine without the
``ros2`` CLI.

    run_client [--namespace /wrist] [--preset rest_move | --file TRAJ.yaml]
               [--repetitions 20] [--no-learning] [--timeout 3600]
    run_client --stop [--namespace /wrist]

Waits for the controller's ``run_trajectory`` service (and, with learning, for the ILC), calls
it, prints one line per ``trial_result`` of the run (a robot's: every joint's e_max) and
returns when its ``run_event`` says it ended; it takes only the stack's own results and events,
those with the MAC of its key file
(``--key-file``, by default the nodes' ``$ROS_HOME/pneumatic_joint/stack.key``, created if no
node did yet). ``--stop`` calls the controller's ``controller/stop`` service instead. Exit
status: 0 the run finished (or the stop was done), 1 it was stopped or aborted (the reason is
printed), 2 the request was refused, the key file refused or the stack did not answer in
time.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import rclpy
from std_srvs.srv import Trigger

from pneumatic_joint_bringup.experiment import print_trial
from pneumatic_joint_bringup.stack import StackClient
from pneumatic_joint_msgs.msg import RunEvent
from pneumatic_joint_msgs.srv import RunTrajectory
from pneumatic_joint_runtime.membership import default_key_file, load_or_create_key

#: Longest wait for the stack to come up, s.
READY_TIMEOUT = 30.0


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="run_client", description=__doc__.split("\n")[0])
    parser.add_argument("--namespace", default="", help="the joint stack's namespace")
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--preset", default="rest_move", help="a preset (rest_move, sine)")
    what.add_argument("--file", type=Path, help="a trajectory YAML file")
    what.add_argument("--stop", action="store_true", help="stop the run in progress")
    parser.add_argument("--repetitions", type=int, default=20)
    parser.add_argument("--no-learning", action="store_true")
    parser.add_argument("--timeout", type=float, default=3600.0,
                        help="longest wall time of the run, s")
    parser.add_argument("--key-file", type=Path, default=None,
                        help="the stack's key file (default: the nodes' default, "
                        "$ROS_HOME/pneumatic_joint/stack.key)")
    return parser.parse_args(argv)


def request_of(args: argparse.Namespace) -> RunTrajectory.Request:
    """The RunTrajectory request the arguments describe."""
    request = RunTrajectory.Request(repetitions=args.repetitions,
                                    learning=not args.no_learning)
    if args.file is not None:
        request.definition = args.file.read_text()
    else:
        request.preset = args.preset
    return request


def stop(client: StackClient) -> int:
    service = client.node.create_client(
        Trigger, f"{client.prefix}controller/stop")
    client.spin_until(service.service_is_ready, READY_TIMEOUT, "the controller's stop service")
    future = service.call_async(Trigger.Request())
    client.spin_until(future.done, READY_TIMEOUT, "the stop response")
    print(f"stop: {future.result().message}")
    return 0 if future.result().success else 1


def follow(client: StackClient, args: argparse.Namespace) -> int:
    request = request_of(args)
    client.wait_ready(ilc=request.learning, timeout=READY_TIMEOUT)

    try:
        trajectory_id, _ = client.run(request, args.timeout, print_trial)
    except ValueError as exc:  # refused, with the controller's reason
        print(f"run_client: {exc}", file=sys.stderr)
        return 2
    ends = [e for e in client.events
            if e.trajectory_id == trajectory_id and e.event != RunEvent.STARTED]
    end = ends[-1] if ends else None
    print(f"run {trajectory_id}: {end.event if end else 'ended'}"
          + (f" ({end.message})" if end is not None and end.message else ""))
    return 0 if end is None or end.event == RunEvent.FINISHED else 1


def main(argv=None) -> int:
    args = parse_args(argv)
    key_file = args.key_file or default_key_file()
    try:
        load_or_create_key(key_file)
    except (OSError, ValueError) as exc:  # a key file refused, with the reason
        print(f"run_client: {exc}", file=sys.stderr)
        return 2
    context = rclpy.Context()
    rclpy.init(context=context)
    client = StackClient(context, args.namespace, key_file=key_file)
    try:
        return stop(client) if args.stop else follow(client, args)
    except (OSError, TimeoutError) as exc:
        print(f"run_client: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    finally:
        client.destroy()
        rclpy.shutdown(context=context)


if __name__ == "__main__":
    sys.exit(main())
