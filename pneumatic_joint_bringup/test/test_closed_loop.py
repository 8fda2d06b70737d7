"""Closed loop: simulated joint + TrialSequencer + JointController, no noise, no ILC.

The tuning targets of the controller: on the default trajectory the feedback alone leaves the
paper's kind of error (about 1.8°, nearly all of it friction), and almost none without friction.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pneumatic_joint_control.joint_controller import JointController, Measurement, load_gains
from pneumatic_joint_control.sequencer import Phase, TrialSequencer
from pneumatic_joint_control.trajectory_file import load_trajectory_file
from pneumatic_joint_control.trajectory_generators import DEFAULT_REST_MOVE, DEFAULT_SINE, sine
from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_ilc.trial_record import TrialAssembler
from pneumatic_joint_sim.simulator import PlantSimulator

DT = 1e-3
GAINS_FILE = Path(__file__).resolve().parents[2] / "pneumatic_joint_bringup" / "config" / \
    "controller.yaml"


def run(profile, traj, repetitions=1, hold_steps=0):
    """Results of ``repetitions`` trials, and the joint states of ``hold_steps`` after them."""
    gains = load_gains(GAINS_FILE, profile.name)
    sim = PlantSimulator(profile, dt=DT)
    seq = TrialSequencer(JointController(profile, gains, DT), DT)
    seq.start(traj, repetitions, False, sim.measure()[0])
    results, states = [], []
    while seq.phase is not Phase.DONE or len(states) < hold_steps:
        out = seq.step(Measurement(*sim.measure()))
        sim.advance((out.mass_flow_1, out.mass_flow_2))
        if out.result is not None:
            results.append(out.result)
        if seq.phase is Phase.DONE:
            states.append(sim.state)
    return results, np.array(states)


def test_default_joint_error_is_the_papers_friction_error():
    profile = load_profile("default_joint")
    (result,), _ = run(profile, DEFAULT_REST_MOVE)
    assert result.complete and result.samples == DEFAULT_REST_MOVE.samples
    assert 1.0 <= math.degrees(result.e_max) <= 3.0


def test_without_friction_the_error_almost_vanishes():
    profile = load_profile("default_joint").without_friction()
    results, _ = run(profile, DEFAULT_REST_MOVE, repetitions=2)
    for r in results:
        assert r.complete and math.degrees(r.e_max) <= 0.05


def test_slow_sine_without_friction():
    profile = load_profile("default_joint").without_friction()
    (result,), _ = run(profile, sine(*DEFAULT_SINE, DT))
    assert math.degrees(result.e_max) < 0.05


@pytest.mark.parametrize("friction", [True, False])
def test_hand_axis_is_stable(friction):
    """The small drive with large friction (Remark 4.1): bounded error, settles after the run,
    pressures inside supply and ambient."""
    profile = load_profile("hand_axis")
    if not friction:
        profile = profile.without_friction()
    results, states = run(profile, DEFAULT_REST_MOVE, repetitions=2, hold_steps=1000)
    e_max = [math.degrees(r.e_max) for r in results]
    if friction:
        assert all(e < 15.0 for e in e_max)
        assert e_max[1] < 1.5 * e_max[0]  # no growth from trial to trial
    else:
        assert all(e < 0.05 for e in e_max)
    tail = states[-200:]
    assert np.all(np.abs(tail[:, 1]) < 1e-3)  # at rest after the run
    assert np.all(np.abs(tail[:, 0]) < math.radians(15.0))
    assert np.all((states[:, 2:4] > profile.p_atm) & (states[:, 2:4] < profile.p_supply))


def test_offline_runs_are_reproducible():
    profile = load_profile("default_joint")
    traj = sine(0.3, 1.0, 2, 0.0, DT)
    first, _ = run(profile, traj)
    second, _ = run(profile, traj)
    assert first == second


def test_the_figures_of_a_trials_samples_are_those_of_its_result():
    """What the ILC computes from a trial's samples (TrialRecord.tracking_figures over the
    tracked samples) equals the controller's TrialResult to the last bit, also for a trial
    cycle with a return move (the return's samples do not count)."""
    profile = load_profile("default_joint")
    gains = load_gains(GAINS_FILE, profile.name)
    sim = PlantSimulator(profile, dt=DT)
    seq = TrialSequencer(JointController(profile, gains, DT), DT)
    seq.start(trajectory_of_file(), 2, False, sim.measure()[0])
    tracked = seq.trajectory.tracked
    assert tracked < seq.trajectory.samples  # a cycle with a return move
    assembler, checked = TrialAssembler(), 0
    while seq.phase is not Phase.DONE:
        out = seq.step(Measurement(*sim.measure()))
        sim.advance((out.mass_flow_1, out.mass_flow_2))
        if (s := out.sample) is not None:
            assembler.add(s.trial, s.k, s.trajectory_id, s.reference, s.angle, s.error,
                          s.feedforward_torque, s.feedback_torque)
        if (r := out.result) is not None:
            record = assembler.finish(r.trial, r.trajectory_id, r.expected_samples, r.complete,
                                      r.abort_reason)
            assert record.tracking_figures(tracked) == (r.e_max, r.e_rms)
            assert record.tracking_figures(tracked) != (record.e_max, record.e_rms)
            checked += 1
    assert checked == 2


def trajectory_of_file():
    """The suite's open waypoint trajectory (it ends elsewhere than it starts)."""
    path = GAINS_FILE.parent.parent / "trajectories" / "open_waypoints.yaml"
    return load_trajectory_file(path, DT)
