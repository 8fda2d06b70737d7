"""The offline path: plant, controller, sequencer and learner composed in one process, no ROS.

It is the same composition as the lockstep node stack (the nodes are thin adapters around
these classes, and lockstep delivers every value bit for bit), so both give the same per-trial
errors; the offline path only skips the transport, which makes it fast for studies.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from pneumatic_joint_bringup.experiment_config import (
    ExperimentConfig,
    report,
    resolve_trajectory,
    trial_entry,
)
from pneumatic_joint_bringup.joint_config import learning_file
from pneumatic_joint_control.joint_controller import JointController, Measurement
from pneumatic_joint_control.robot_sequencer import RobotSequencer
from pneumatic_joint_control.robot_trajectory import RobotTrajectory
from pneumatic_joint_control.sequencer import Phase, TrialSequencer
from pneumatic_joint_control.trajectory import Trajectory
from pneumatic_joint_description.robot import Robot
from pneumatic_joint_ilc.learner import IterativeLearner, build_learning
from pneumatic_joint_ilc.learning import Assembler, Learner
from pneumatic_joint_ilc.trial_record import TrialRecord
from pneumatic_joint_sim.simulator import Plant


def run_offline(config: ExperimentConfig,
                on_trial: Callable[[list[dict]], None] | None = None,
                on_record: Callable[[int, TrialRecord, Trajectory], None] | None = None,
                robot: Robot | None = None, trajectory: RobotTrajectory | None = None) -> dict:
    """Run ``config.trials`` trials of the configured robot and trajectory; the report.

    Every joint has its own controller (the gains of its profile), its own learning law and
    its own tables; all run on one time base.

    Args:
        config: The experiment.
        on_trial: Gets every trial's rows, one per joint (robot order).
        on_record: Gets every trial's samples per joint (the joint's index, its record, its
            trial cycle), for figures the rows do not hold.
        robot: The robot to run instead of ``config``'s (``config.joint_robot()``).
        trajectory: Its trajectory instead of ``config``'s (``resolve_trajectory``).

    Returns:
        The report (``experiment_config.report``); each joint also has its law's
        ``convergence_bound`` and ``convergence_note`` (None, or why the bound is doubtful).
    """
    robot = robot or config.joint_robot()
    run = _run(config, robot, trajectory or resolve_trajectory(config, robot), on_trial,
                     on_record)
    return report(config, robot, run.trajectory_id, [joint.trials for joint in run.joints],
                  [{"convergence_bound": joint.learner.bound, "convergence_note": joint.note}
                   for joint in run.joints],
                  wall_time_s=run.wall_time_s, simulated_time_s=run.simulated_time_s)


@dataclass
class _JointRun:
    """What a run keeps of one joint: its learner and its trial rows."""

    learner: IterativeLearner
    note: str | None
    trials: list[dict] = field(default_factory=list)


@dataclass(frozen=True)
class _Run:
    trajectory_id: str  # the robot trial cycle's
    joints: list[_JointRun]
    wall_time_s: float
    simulated_time_s: float


def _run(config: ExperimentConfig, robot: Robot, trajectory: RobotTrajectory,
         on_trial: Callable[[list[dict]], None] | None,
         on_record: Callable[[int, TrialRecord, Trajectory], None] | None) -> _Run:
    plant = Plant(config.plant_robot(robot), dt=config.dt, noise=config.noise_levels,
                  seed=config.seed, friction=config.friction)
    joints = []
    for joint in robot.joints:
        law, bound, note = build_learning(joint.profile,
                                          config.controller_gains(joint.profile.name),
                                          config.dt, config.law, config.law_params,
                                          learning_file())
        # Deterministic, like lockstep: a trial skipped as disturbed would rerun bit for bit,
        # so the disturbed-trial rule (for realtime runs on a shared machine) is off.
        joints.append(_JointRun(IterativeLearner(law, bound, config.dt, disturbance_ratio=0.0),
                                note))
    learner = Learner([run.learner for run in joints])
    sequencer = robot_sequencer(config, robot)
    sequencer.start(trajectory, config.trials, config.learning,
                    [m[0] for m in plant.measure()])
    robot_id, cycles = sequencer.trajectory.trajectory_id, sequencer.trajectory.joints
    assembler = Assembler(len(joints))
    started = time.monotonic()
    if config.learning:
        sequencer.offer_table(robot_id, 1, list(learner.first_table(robot_id,
                                                                    cycles[0].samples)))
    while sequencer.phase is not Phase.DONE:
        out = sequencer.step([Measurement(*m) for m in plant.measure()])
        plant.advance(out.flows)
        if out.samples is not None:
            s0 = out.samples[0]
            assembler.add(s0.trial, s0.k, s0.trajectory_id,
                          *([getattr(s, name) for s in out.samples] for name in (
                              "reference", "angle", "error", "feedforward_torque",
                              "feedback_torque")))
        if out.results is None:
            continue
        r0 = out.results[0]
        records = assembler.finish(r0.trial, r0.trajectory_id, r0.expected_samples,
                                   r0.complete, r0.abort_reason)
        assembler = Assembler(len(joints))  # as the ILC node's: both learn from the same trials
        if on_record is not None:
            for i, (record, cycle) in enumerate(zip(records, cycles, strict=True)):
                on_record(i, record, cycle)
        if config.learning:
            # The ILC node's decision, its tables keyed by the trajectory's id as the node's.
            decision = learner.decide(robot_id, r0.trial, records,
                                      [cycle.tracked for cycle in cycles], cycles[0].samples)
            sequencer.offer_table(robot_id, r0.trial + 1, decision.tables)
        entries = [trial_entry(result, started) for result in out.results]
        for run, entry in zip(joints, entries, strict=True):
            run.trials.append(entry)
        if on_trial is not None:
            on_trial(entries)
    return _Run(robot_id, joints, time.monotonic() - started, plant.step_index * config.dt)


def robot_sequencer(config: ExperimentConfig, robot: Robot) -> RobotSequencer:
    """The robot's sequencer as the controller builds it: a joint's gains its profile's."""
    return RobotSequencer([
        TrialSequencer(JointController(joint.profile,
                                       config.controller_gains(joint.profile.name), config.dt),
                       config.dt, rest_time=config.rest_time, return_hold=config.return_hold)
        for joint in robot.joints])


def robot_cycle(config: ExperimentConfig, robot: Robot,
                trajectory: RobotTrajectory) -> RobotTrajectory:
    """The joints' trial cycles of ``trajectory`` on their common time base.

    Its id is the key of every joint's tables (what the controller's run announces).
    """
    sequencer = robot_sequencer(config, robot)
    sequencer.start(trajectory, 1, False, [joint.start_angle for joint in trajectory.joints])
    return sequencer.trajectory
