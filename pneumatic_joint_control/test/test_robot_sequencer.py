"""Robot sequencer: the joints of a robot start and end every phase and trial together."""

from __future__ import annotations

import numpy as np

from pneumatic_joint_control.joint_controller import ControllerGains, JointController, Measurement
from pneumatic_joint_control.robot_sequencer import RobotSequencer
from pneumatic_joint_control.robot_trajectory import RobotTrajectory
from pneumatic_joint_control.sequencer import Phase, TrialSequencer
from pneumatic_joint_control.trajectory_generators import rest_move
from pneumatic_joint_control.trial_cycle import hold_to
from pneumatic_joint_description.profile import load_profile

DT = 1e-3
BIG, HAND = load_profile("default_joint"), load_profile("hand_axis")


def sequencer(profile):
    return TrialSequencer(JointController(profile, ControllerGains(), DT), DT, rest_time=0.02)


def at(profile, angle=0.0):
    return Measurement(angle, 0.0, profile.p_mean, profile.p_mean)


def common_time_base(*joints):
    return tuple(hold_to(traj, max(traj.samples for traj in joints)) for traj in joints)


def robot_trajectory():
    # Joint a returns to its start (its own cycle), joint b ends 0.2 rad off (a learned return
    # makes its cycle longer), joint c is shorter and padded.
    a = rest_move([(0.01, 0.0), (0.02, 0.3), (0.01, 0.0)], 0.1, DT)
    b = rest_move([(0.01, 0.0), (0.02, 0.2)], 0.1, DT)
    c = rest_move([(0.01, 0.1), (0.01, 0.15)], 0.05, DT)
    return RobotTrajectory("three", ("a", "b", "c"), common_time_base(a, b, c))


def test_joints_with_different_cycles_and_approaches_run_every_trial_together():
    profiles = (BIG, BIG, HAND)
    seq = RobotSequencer([sequencer(p) for p in profiles])
    traj = robot_trajectory()
    # Joint c starts 0.1 rad from its start angle: the only approach, every joint waits for it.
    seq.start(traj, 2, False, [0.0, 0.0, 0.0])
    cycles = seq.trajectory.joints
    assert len({c.samples for c in cycles}) == 1 and cycles[1].samples > traj.samples
    assert seq.trajectory.tracked == traj.samples
    steps, results = 0, []
    while seq.phase is not Phase.DONE:
        out = seq.step([at(p) for p in profiles])
        assert len({s.phase for s in seq.joints}) == 1  # one phase for all, at every step
        if out.samples is not None:
            assert len({s.k for s in out.samples}) == 1
        if out.results is not None:
            results.append(out.results)
        steps += 1
    assert [[r.trial for r in rs] for rs in results] == [[1, 1, 1], [2, 2, 2]]
    assert all(r.samples == cycles[0].samples for rs in results for r in rs)


def test_a_robot_of_one_joint_steps_as_its_joint():
    traj = rest_move([(0.01, 0.0), (0.02, 0.2), (0.01, 0.0)], 0.05, DT)
    alone, robot = sequencer(BIG), RobotSequencer([sequencer(BIG)])
    alone.start(traj, 2, True, 0.05)
    robot.start(RobotTrajectory("one", ("joint",), (traj,)), 2, True, [0.05])
    assert robot.trajectory.trajectory_id == alone.trajectory.trajectory_id
    table = np.full(alone.trajectory.samples, 0.01)
    angle, offered = 0.05, 0
    while alone.phase is not Phase.DONE:
        if offered == alone.trial < 2:  # the next trial's table, once the last one ended
            offered += 1
            assert alone.offer_table(alone.trajectory.trajectory_id, offered, table) is None
            assert robot.offer_table(robot.trajectory.trajectory_id, offered, [table]) is None
        meas = Measurement(angle, 0.0, BIG.p_mean, BIG.p_mean)
        one, many = alone.step(meas), robot.step([meas])
        assert many.flows == ((one.mass_flow_1, one.mass_flow_2),)
        assert (many.results is None) == (one.result is None)
        angle *= 0.999
    assert offered == 2
    assert robot.phase is Phase.DONE


def test_the_joints_wait_for_the_last_table_together():
    profiles = (BIG, HAND)
    seq = RobotSequencer([sequencer(p) for p in profiles])
    traj = RobotTrajectory("two", ("a", "b"), common_time_base(
        rest_move([(0.01, 0.0), (0.02, 0.1), (0.01, 0.0)], 0.05, DT),
        rest_move([(0.01, 0.0), (0.02, 0.1), (0.01, 0.0)], 0.05, DT)))
    seq.start(traj, 1, True, [0.0, 0.0])
    n = seq.trajectory.samples
    # Joint b's table is refused (beyond its drive): the message is refused whole, as one
    # joint's bad table is, and both joints wait.
    problem = seq.offer_table(seq.trajectory.trajectory_id, 1,
                              [np.zeros(n), np.full(n, 10 * HAND.max_torque)])
    assert problem.startswith("joint b:")
    for _ in range(200):
        seq.step([at(p) for p in profiles])
    assert all(s.waiting_for_table() for s in seq.joints)  # joint a has no table either
    assert {s.phase for s in seq.joints} == {Phase.REST}
    seq.proceed_without_table()
    out = seq.step([at(p) for p in profiles])
    assert [s.k for s in out.samples] == [0, 0]
    assert seq.offer_table("0" * 16, 2, [np.zeros(n)] * 2).startswith("tables are for")
