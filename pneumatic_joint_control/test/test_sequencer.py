"""Trial sequencer: phases, samples and results, table rules, stop/abort, realtime indexing."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from pneumatic_joint_control.joint_controller import (
    ControllerGains,
    JointController,
    Measurement,
)
from pneumatic_joint_control.sequencer import Phase, TrialSequencer
from pneumatic_joint_control.trajectory_generators import default_rest_move, rest_move
from pneumatic_joint_control.trial_cycle import APPROACH_LIMIT_FRACTION, MIN_APPROACH_TIME
from pneumatic_joint_description.profile import default_profile

DT = 1e-3
REST = 0.01
PROFILE = default_profile()
TRAJ = rest_move([(0.01, 0.0), (0.02, 0.1), (0.01, 0.0)], 0.05, DT)  # 141 samples
AT_REST = Measurement(0.0, 0.0, PROFILE.p_mean, PROFILE.p_mean)


class RecordingController(JointController):
    """The real controller, recording what the sequencer asks of it."""

    def __init__(self):
        super().__init__(PROFILE, ControllerGains(), DT)
        self.calls = []

    def step(self, meas, ref, tau_ilc=0.0, tau_ilc_rate=0.0, dt=None):
        self.calls.append((ref, tau_ilc, tau_ilc_rate, dt))
        return super().step(meas, ref, tau_ilc, tau_ilc_rate, dt)


def make(rest=REST):
    ctl = RecordingController()
    return TrialSequencer(ctl, DT, rest_time=rest), ctl


def until_trial_start(seq, limit=100000):
    """Steps with AT_REST before the next trial: everything up to (excluding) the step that
    would play k = 0. ``phase`` stays approach/rest until that step runs."""
    outs = []
    for _ in range(limit):
        if seq.phase is Phase.REST and (seq.waiting_for_table() or seq._transition_k
                                    >= seq._transition.samples - 1):
            return outs
        outs.append(seq.step(AT_REST))
    raise AssertionError(f"no trial start, stuck in {seq.phase.value}")


def run_trial(seq):
    """Steps of one whole trial, k = 0 to the result (any rest before it is stepped through)."""
    outs = [seq.step(AT_REST)]
    while outs[0].sample is None:
        outs = [seq.step(AT_REST)]
    assert outs[0].sample.k == 0 and seq.phase is not Phase.IDLE
    while outs[-1].result is None:
        outs.append(seq.step(AT_REST))
    return outs


def test_phases_samples_and_result():
    seq, ctl = make()
    assert seq.phase is Phase.IDLE and seq.trial == 0
    out = seq.step(AT_REST)
    assert (out.mass_flow_1, out.mass_flow_2, out.sample, out.result) == (0.0, 0.0, None, None)
    ctl.position.integral = 3.0
    seq.start(TRAJ, 2, False, current_angle=0.0)
    assert ctl.position.integral == 0.0  # integrator reset at run start
    assert seq.phase is Phase.REST and seq.repetitions == 2 and seq.trajectory is TRAJ
    rest = until_trial_start(seq)
    assert len(rest) == round(REST / DT) and seq.phase is Phase.REST
    assert all(o.sample is None and o.result is None for o in rest)
    outs = run_trial(seq)
    assert [o.sample.k for o in outs] == list(range(TRAJ.samples))
    assert all(o.result is None for o in outs[:-1])
    errors = np.array([o.sample.error for o in outs])
    np.testing.assert_allclose(errors, TRAJ.angle)  # AT_REST measures angle 0
    r = outs[-1].result
    assert (r.trial, r.samples, r.expected_samples, r.complete, r.abort_reason) == (
        1, TRAJ.samples, TRAJ.samples, True, "")
    assert r.e_max == pytest.approx(np.abs(errors).max())
    assert r.e_rms == pytest.approx(np.sqrt(np.mean(errors**2)))
    assert (r.table_trial, r.table_source, r.trajectory_id) == (0, "none", TRAJ.trajectory_id)
    s = outs[40].sample
    assert (s.trial, s.trajectory_id, s.reference, s.angle, s.feedforward_torque) == (
        1, TRAJ.trajectory_id, TRAJ.angle[40], 0.0, 0.0)
    assert seq.phase is Phase.REST
    outs = run_trial(seq)
    assert outs[-1].result.trial == 2 and seq.phase is Phase.DONE
    # done: the controller holds the last reference (not zero flow).
    held = seq.step(Measurement(0.05, 0.0, PROFILE.p_mean, PROFILE.p_mean))
    assert held.mass_flow_1 != 0.0 and held.mass_flow_2 != 0.0 and held.sample is None
    assert ctl.calls[-1][0].angle == TRAJ.end_angle and ctl.calls[-1][0].velocity == 0.0


def test_approach_move_within_limits():
    seq, ctl = make()
    seq.start(TRAJ, 1, False, current_angle=1.2)
    assert seq.phase is Phase.APPROACH
    until_trial_start(seq)
    refs = [c[0] for c in ctl.calls]
    angles = np.array([r.angle for r in refs])
    assert angles[0] == 1.2 and angles[-1] == TRAJ.start_angle
    lim = PROFILE.limits
    assert max(abs(r.velocity) for r in refs) <= APPROACH_LIMIT_FRACTION * lim.max_velocity
    assert max(abs(r.acceleration) for r in refs) <= APPROACH_LIMIT_FRACTION * \
        lim.max_acceleration
    assert np.all(np.diff(angles) <= 0)  # one smooth monotone move
    # the rest after the move is rest_time long
    assert np.sum(angles == TRAJ.start_angle) >= round(REST / DT)


def test_a_trajectory_that_does_not_return_is_played_with_its_learned_way_back():
    """The trial cycle: the trajectory, a return move to its start and the return hold; the
    trial's figures are those of the trajectory's samples, the stream covers the cycle."""
    traj = rest_move([(0.01, 0.0), (0.01, 0.2)], 0.05, DT)
    seq, _ = make()
    seq.start(traj, 2, False, 0.0)
    cycle = seq.trajectory
    assert cycle.tracked == traj.samples < cycle.samples
    assert cycle.trajectory_id != traj.trajectory_id
    np.testing.assert_array_equal(cycle.angle[:traj.samples], traj.angle)
    assert cycle.end_angle == traj.start_angle and cycle.velocity[-1] == 0.0
    assert cycle.samples - traj.samples >= round((MIN_APPROACH_TIME + seq.return_hold) / DT)
    outs = run_trial(seq)
    samples = [o.sample for o in outs]
    assert [s.k for s in samples] == list(range(cycle.samples))
    r = outs[-1].result
    errors = np.array([s.error for s in samples[:traj.samples]])
    assert r.e_max == pytest.approx(np.max(np.abs(errors)))
    assert r.e_rms == pytest.approx(math.sqrt(np.mean(errors**2)))
    assert (r.samples, r.expected_samples) == (cycle.samples, cycle.samples)
    assert seq.phase is Phase.REST  # the cycle ended at the start: no approach before trial 2


def test_every_trial_starts_with_the_same_controller_state_and_reports_its_start_error():
    seq, ctl = make()
    seq.start(TRAJ, 2, False, 0.0)
    off = Measurement(0.01, 0.02, PROFILE.p_mean, PROFILE.p_mean)
    while seq.phase is not Phase.TRIAL:
        seq.step(off)  # the integrator winds up on the rest's error
    assert ctl.position.tau_feedback != 0.0
    first = None
    while first is None or first.result is None:
        first = seq.step(off)
        if first.sample is not None and first.sample.k == 0:
            # reset at k = 0: only the proportional and velocity terms act in this step
            assert ctl.position.integral == pytest.approx(-0.01 * DT)
    r = first.result
    assert r.start_angle_error == pytest.approx(-0.01) and r.start_velocity == 0.02


def test_stop_and_abort():
    seq, _ = make()
    assert seq.stop() is None  # nothing running
    seq.start(TRAJ, 3, False, 0.0)
    until_trial_start(seq)
    for _ in range(10):
        seq.step(AT_REST)
    assert seq.phase is Phase.TRIAL
    r = seq.stop()
    assert (r.complete, r.abort_reason, r.samples, r.trial) == (False, "stopped", 10, 1)
    assert seq.phase is Phase.IDLE
    off = Measurement(0.3, 0.5, 2e5, 6e5)
    out = seq.step(off)
    assert (out.mass_flow_1, out.mass_flow_2, out.sample, out.result) == (0.0, 0.0, None, None)
    seq.start(TRAJ, 1, False, 0.0)
    assert seq.abort("watchdog: no state") is None  # in the rest: no trial to report
    assert seq.step(off).mass_flow_1 == 0.0
    seq.start(TRAJ, 1, False, 0.0)
    until_trial_start(seq)
    seq.step(AT_REST)
    r = seq.abort("watchdog: no plant state for 120 ms")
    assert not r.complete and r.abort_reason.startswith("watchdog") and r.samples == 1


def test_start_rejects_bad_arguments():
    seq, _ = make()
    with pytest.raises(ValueError, match="sampled at"):
        seq.start(default_rest_move(2e-3), 1, False, 0.0)
    with pytest.raises(ValueError, match="repetitions"):
        seq.start(TRAJ, 0, False, 0.0)
    with pytest.raises(ValueError, match="finite"):
        seq.start(TRAJ, 1, False, math.nan)


# --- tables -----------------------------------------------------------------------------
def table(value: float) -> np.ndarray:
    return value * np.sin(np.linspace(0.0, math.pi, TRAJ.samples))


def test_table_rules_matched_previous_none():
    seq, ctl = make()
    seq.start(TRAJ, 4, True, 0.0)
    assert seq.learning
    # trial 1: a table for trial 1 offered during the rest -> matched; without one the
    # sequencer waits for it at the end of the rest, like for every other trial
    until_trial_start(seq)
    assert seq.waiting_for_table()
    assert seq.offer_table(TRAJ.trajectory_id, 1, table(0.1)) is None
    outs = run_trial(seq)
    r = outs[-1].result
    assert (r.table_source, r.table_trial) == ("matched", 1)
    np.testing.assert_allclose([o.sample.feedforward_torque for o in outs], table(0.1))
    # the rate passed to the controller is the table's central difference
    rates = np.array([c[2] for c in ctl.calls[-TRAJ.samples:]])
    np.testing.assert_allclose(rates, np.gradient(table(0.1), DT))
    # trial 2: no table offered -> the sequencer waits, then proceeds with the previous one
    while not seq.waiting_for_table():
        assert seq.step(AT_REST).sample is None
    held = [seq.step(AT_REST) for _ in range(5)]  # stepping while waiting keeps holding
    assert all(o.sample is None for o in held) and seq.waiting_for_table()
    seq.proceed_without_table()
    assert not seq.waiting_for_table()
    outs = run_trial(seq)
    assert (outs[-1].result.table_source, outs[-1].result.table_trial) == ("previous", 1)
    # trial 3: table offered in time -> matched
    assert seq.offer_table(TRAJ.trajectory_id, 3, table(0.3)) is None
    outs = run_trial(seq)
    assert (outs[-1].result.table_source, outs[-1].result.table_trial) == ("matched", 3)
    # trial 4: a table for 4 offered only after trial 4 started is not applied to it
    while not seq.waiting_for_table():
        seq.step(AT_REST)
    seq.proceed_without_table()
    first = seq.step(AT_REST)
    assert first.sample.k == 0
    assert seq.offer_table(TRAJ.trajectory_id, 4, table(0.4)) is None
    outs = [first, *run_rest_of_trial(seq)]
    assert (outs[-1].result.table_source, outs[-1].result.table_trial) == ("previous", 3)
    np.testing.assert_allclose([o.sample.feedforward_torque for o in outs], table(0.3))


def run_rest_of_trial(seq):
    outs = []
    while not outs or outs[-1].result is None:
        outs.append(seq.step(AT_REST))
    return outs


def test_first_trial_without_table_is_none_and_tables_are_per_run():
    seq, _ = make()
    seq.start(TRAJ, 2, True, 0.0)
    until_trial_start(seq)
    assert seq.waiting_for_table()  # for trial 1 too; the node may give up waiting
    seq.proceed_without_table()
    assert run_trial(seq)[-1].result.table_source == "none"
    assert seq.offer_table(TRAJ.trajectory_id, 2, table(0.2)) is None
    until_trial_start(seq)
    assert not seq.waiting_for_table()  # the table for trial 2 is there
    seq.start(TRAJ, 2, True, 0.0)  # a new run forgets it
    until_trial_start(seq)
    seq.proceed_without_table()
    run_trial(seq)
    until_trial_start(seq)
    assert seq.waiting_for_table()


@pytest.mark.parametrize("args, reason", [
    (("0123456789abcdef", 2, table(0.1)), "is for trajectory"),
    ((TRAJ.trajectory_id, 2, table(0.1)[:-1]), "samples"),
    ((TRAJ.trajectory_id, 2, np.zeros((TRAJ.samples, 2))), "shape"),
    ((TRAJ.trajectory_id, 2, np.where(np.arange(TRAJ.samples) == 17, np.nan, 0.0)),
     "non-finite values \\(first at sample 17\\)"),
    ((TRAJ.trajectory_id, 2, np.full(TRAJ.samples, np.inf)), "non-finite"),
    ((TRAJ.trajectory_id, 0, table(0.1)), "trial must be an integer >= 1"),
])
def test_invalid_tables_are_ignored(args, reason):
    seq, _ = make()
    seq.start(TRAJ, 2, True, 0.0)
    got = seq.offer_table(*args)
    assert got is not None
    assert re.search(reason, got)
    until_trial_start(seq)
    seq.proceed_without_table()
    run_trial(seq)
    while not seq.waiting_for_table():  # the ignored table does not count for trial 2
        seq.step(AT_REST)
    seq.proceed_without_table()
    outs = run_trial(seq)
    assert outs[-1].result.table_source == "none"
    assert all(o.sample.feedforward_torque == 0.0 for o in outs)


def test_tables_beyond_the_drive_or_for_later_trials_are_refused():
    """A table of more torque than the drive has, or for a trial after the next one (a store
    anyone on the network could fill), is not taken."""
    seq, _ = make()
    seq.start(TRAJ, 3, True, 0.0)
    drive = PROFILE.max_torque
    got = seq.offer_table(TRAJ.trajectory_id, 1, np.full(TRAJ.samples, 1e6))
    assert got is not None and "more than the drive's" in got
    assert seq.offer_table(TRAJ.trajectory_id, 1, np.full(TRAJ.samples, drive)) is None
    got = seq.offer_table(TRAJ.trajectory_id, 2, table(0.1))
    assert got is not None and "only the next trial's table" in got
    until_trial_start(seq)
    run_trial(seq)
    assert seq.offer_table(TRAJ.trajectory_id, 2, table(0.1)) is None
    assert "only the next" in seq.offer_table(TRAJ.trajectory_id, 4, table(0.1))


def test_tables_refused_without_learning_or_run():
    seq, _ = make()
    assert seq.offer_table(TRAJ.trajectory_id, 1, table(0.1)) == "no run in progress"
    seq.start(TRAJ, 2, False, 0.0)
    assert seq.offer_table(TRAJ.trajectory_id, 2, table(0.1)) == "learning is off in this run"
    run_trial(seq)
    until_trial_start(seq)
    assert not seq.waiting_for_table()  # no learning: never waits
    assert run_trial(seq)[-1].result.table_source == "none"


# --- realtime indexing -----------------------------------------------------------------------
def test_realtime_trial_time_skips_are_reported():
    seq, _ = make()
    seq.start(TRAJ, 1, False, 0.0)
    until_trial_start(seq)
    ks = [seq.step(AT_REST, dt=DT).sample.k]  # k = 0 whatever the clock says
    t = 0.0
    result = None
    while result is None:
        t += 3.1e-3 if len(ks) == 10 else 1e-3  # one late cycle
        out = seq.step(AT_REST, dt=1e-3, trial_time=t)
        ks.append(out.sample.k)
        result = out.result
    assert ks == sorted(set(ks)) and ks[-1] == TRAJ.samples - 1
    assert result.samples == len(ks) == TRAJ.samples - 2
    assert not result.complete and "2 of 141 samples skipped" in result.abort_reason


def test_realtime_late_cycles_within_the_catch_up_limit_keep_the_trial_complete():
    """A cycle 3.1 ms late passes two samples: with catch_up_limit 3 they are played in that
    cycle, in order, with its measurement and a third of its period each, and the trial
    keeps all its samples (it can teach: 2 of 641 is within the 1 % budget). A 10 ms stall
    (9 samples) is beyond the limit: skipped, the trial incomplete."""
    traj = rest_move([(0.1, 0.0), (0.2, 0.1), (0.1, 0.0)], 0.12, DT)
    ctl = RecordingController()
    seq = TrialSequencer(ctl, DT, rest_time=REST, catch_up_limit=3)
    seq.start(traj, 2, False, 0.0)
    for stall in (3.1e-3, 10e-3):
        until_trial_start(seq)
        ks = [seq.step(AT_REST, dt=DT, trial_time=0.0).sample.k]
        t, out, late = 0.0, None, None
        while out is None or out.result is None:
            period = stall if len(ks) == 10 else 1e-3
            t += period
            calls = len(ctl.calls)
            out = seq.step(AT_REST, dt=period, trial_time=t)
            if out.caught_up:
                late = (out, ctl.calls[calls:])
            ks += [s.k for s in (*out.caught_up, out.sample)]
        result = out.result
        assert ks == sorted(set(ks)) and ks[-1] == traj.samples - 1
        if stall < 5e-3:
            caught, calls = late
            assert [s.k for s in caught.caught_up] == [10, 11] and caught.sample.k == 12
            assert [c[3] for c in calls] == pytest.approx([stall / 3] * 3)
            assert result.complete and result.samples == len(ks) == traj.samples
            assert result.caught_up == 2
        else:
            assert late is None
            assert not result.complete
            assert f"9 of {traj.samples} samples skipped" in result.abort_reason
            assert result.samples == len(ks) == traj.samples - 9


def test_a_trial_with_more_than_the_budget_played_late_is_not_complete():
    """Every third cycle 2.1 ms late (one sample caught up each): a third of the samples
    played late, far over the 1 % budget: all samples there, but not complete."""
    seq = TrialSequencer(RecordingController(), DT, rest_time=REST, catch_up_limit=3)
    seq.start(TRAJ, 1, False, 0.0)
    until_trial_start(seq)
    out = seq.step(AT_REST, dt=DT, trial_time=0.0)
    t, cycles = 0.0, 0
    while out.result is None:
        cycles += 1
        period = 2.1e-3 if cycles % 3 == 0 else 1e-3
        t += period
        out = seq.step(AT_REST, dt=period, trial_time=t)
    result = out.result
    assert result.samples == TRAJ.samples and result.caught_up > 0.2 * TRAJ.samples
    assert not result.complete and "played late (more than 1%)" in result.abort_reason


def test_catch_up_limit_must_be_a_whole_number():
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="catch_up_limit"):
            TrialSequencer(RecordingController(), DT, catch_up_limit=bad)


def test_realtime_never_skips_the_result_and_never_repeats_k():
    seq, _ = make()
    seq.start(TRAJ, 1, False, 0.0)
    until_trial_start(seq)
    seq.step(AT_REST, now=100.0)
    assert seq.step(AT_REST, now=100.0).sample.k == 1  # a clock that stood still: k + 1
    out = seq.step(AT_REST, now=100.0 + 10.0)  # far beyond the end: the last sample
    assert out.sample.k == TRAJ.samples - 1 and out.result is not None
    assert not out.result.complete and seq.phase is Phase.DONE


def test_realtime_now_on_time_is_complete():
    seq, _ = make()
    seq.start(TRAJ, 1, False, 0.0)
    until_trial_start(seq)
    t0 = 5000.0
    out = seq.step(AT_REST, dt=DT, now=t0)
    k = 0
    while out.result is None:
        k += 1
        out = seq.step(AT_REST, dt=DT, now=t0 + k * DT + 2e-4 * math.sin(k))  # jitter
        assert out.sample.k == k
    assert out.result.complete
