"""Trial records from a sample stream: complete trials, gaps, duplicates, out-of-order samples,
wrong ids; a recording's samples kept in spite of them; the record's figures."""

import math

import numpy as np
import pytest

from pneumatic_joint_ilc.trial_record import TrialAssembler

ID = "0123456789abcdef"
N = 50


def _sample(k, trial=1, trajectory_id=ID):
    reference = 0.01 * k
    angle = reference - 1e-3 * math.sin(k)
    return (trial, k, trajectory_id, reference, angle, reference - angle, 0.1 * k)


def _feed(assembler, ks, trial=1, trajectory_id=ID):
    return [assembler.add(*_sample(k, trial, trajectory_id)) for k in ks]


def _finish(assembler, trial=1, trajectory_id=ID, samples=N, complete=True, reason=""):
    return assembler.finish(trial, trajectory_id, samples, complete, reason)


def test_complete_trial_is_assembled_in_order():
    assembler = TrialAssembler()
    assert _feed(assembler, range(N)) == [None] * N
    trial = _finish(assembler)
    assert trial.complete and trial.incomplete_reason is None
    assert (trial.trial, trial.trajectory_id, trial.samples) == (1, ID, N)
    k = np.arange(N)
    np.testing.assert_array_equal(trial.k, k)
    np.testing.assert_allclose(trial.error, 1e-3 * np.sin(k))
    np.testing.assert_allclose(trial.feedforward_torque, 0.1 * k)
    np.testing.assert_array_equal(trial.feedback_torque, np.zeros(N))
    np.testing.assert_allclose(trial.reference, 0.01 * k)
    np.testing.assert_allclose(trial.reference - trial.angle, trial.error, atol=1e-15)


def test_assembler_resets_after_finish():
    assembler = TrialAssembler(expected_samples=N)
    _feed(assembler, range(N))
    assert _finish(assembler).complete
    _feed(assembler, range(N), trial=2)
    assert _finish(assembler, trial=2).complete


@pytest.mark.parametrize(("ks", "reason"), [
    ([*range(10), *range(11, N)], "k=10..10 missing"),
    ([*range(20), 19, *range(20, N)], "duplicate sample k=19"),
    ([*range(20), 15, *range(20, N)], "k=15 out of order"),
    ([*range(5, N)], "k=0..4 missing"),  # joined the trial late
    ([*range(N - 1)], f"{N - 1} of {N} samples received"),
])
def test_defective_trials_are_not_learned_from(ks, reason):
    assembler = TrialAssembler()
    _feed(assembler, ks)
    result = _finish(assembler)
    assert not result.complete
    assert reason in result.incomplete_reason


def test_aborted_trial_carries_the_reason():
    assembler = TrialAssembler()
    _feed(assembler, range(N))
    result = _finish(assembler, complete=False, reason="stop requested")
    assert not result.complete
    assert result.incomplete_reason == "trial aborted: stop requested"


@pytest.mark.parametrize(("trial", "trajectory_id"), [(2, ID), (1, "fedcba9876543210")])
def test_result_of_another_trial_or_trajectory_is_refused(trial, trajectory_id):
    assembler = TrialAssembler()
    _feed(assembler, range(N))
    result = _finish(assembler, trial=trial, trajectory_id=trajectory_id)
    assert not result.complete
    assert "but the samples are of trial 1" in result.incomplete_reason
    # The record is the result's trial's, and the samples received are not its own.
    assert (result.trial, result.trajectory_id, result.samples) == (trial, trajectory_id, 0)


def test_change_of_trial_or_trajectory_abandons_the_current_trial():
    assembler = TrialAssembler()
    _feed(assembler, range(20))
    abandoned = assembler.add(*_sample(0, trial=1, trajectory_id="abcd"))
    assert not abandoned.complete
    assert (abandoned.trial, abandoned.trajectory_id, abandoned.samples) == (1, ID, 20)
    assert "no result received" in abandoned.incomplete_reason
    _feed(assembler, range(1, N), trajectory_id="abcd")
    assert _finish(assembler, trajectory_id="abcd").complete
    _feed(assembler, range(10), trial=3)
    abandoned = assembler.add(*_sample(0, trial=4))
    assert abandoned.trial == 3


def test_expected_samples_are_enforced():
    assembler = TrialAssembler(expected_samples=N)
    _feed(assembler, range(N + 1))
    result = _finish(assembler)
    assert not result.complete and f"beyond the expected {N}" in result.incomplete_reason
    assembler = TrialAssembler(expected_samples=N)
    _feed(assembler, range(N))
    result = _finish(assembler, samples=N + 10)
    assert not result.complete and "the trajectory has" in result.incomplete_reason


def test_non_finite_values_and_empty_trials_are_refused():
    assembler = TrialAssembler()
    _feed(assembler, range(10))
    assembler.add(1, 10, ID, 0.0, math.nan, 0.0, 0.0)
    _feed(assembler, range(11, N))
    assert "non-finite value in sample k=10" in _finish(assembler).incomplete_reason
    assert _finish(TrialAssembler()).incomplete_reason == "no samples received"


def test_bad_expected_samples():
    with pytest.raises(ValueError, match="expected_samples"):
        TrialAssembler(expected_samples=0)


def test_nothing_after_a_defect_is_kept_for_the_learning():
    assembler = TrialAssembler()
    _feed(assembler, [*range(10), *range(11, N)])
    assert assembler.samples == 10  # in order before the gap: the ILC waits for N of them
    record = _finish(assembler)
    assert record.samples == 10 and record.k.tolist() == list(range(10))


def test_a_recording_keeps_all_its_samples_sorted_by_k():
    assembler = TrialAssembler(keep_defective=True)
    ks = [0, 1, 3, 2, 4, 4, 6, 7]  # out of order, k=4 twice, k=5 missing
    for i, k in enumerate(ks):
        trial, _, tid, reference, angle, error, u = _sample(k)
        assembler.add(trial, k, tid, reference, angle, error, u, feedback_torque=float(i))
    assert assembler.samples == 2  # k=0, 1 before the first defect
    record = _finish(assembler, samples=8)
    assert record.incomplete_reason == "samples k=2..2 missing"  # the first defect
    assert record.k.tolist() == [0, 1, 2, 3, 4, 6, 7]
    assert record.feedback_torque.tolist() == [0.0, 1.0, 3.0, 2.0, 5.0, 6.0, 7.0]  # k=4: last
    np.testing.assert_array_equal(record.error, [_sample(k)[5] for k in record.k])
    assembler.add(1, 0, ID, 0.0, math.inf, -math.inf, 0.0)
    kept = assembler.abandon()
    assert kept.incomplete_reason == "non-finite value in sample k=0"
    assert kept.samples == 1 and kept.angle[0] == math.inf


def test_abandon_closes_the_trial_without_a_result():
    assembler = TrialAssembler()
    assert assembler.abandon() is None
    _feed(assembler, range(5))
    record = assembler.abandon("the recording ended")
    assert (record.trial, record.samples, record.incomplete_reason) == (
        1, 5, "the recording ended")
    assert assembler.trial is None and assembler.samples == 0
    _feed(assembler, [0, 2])
    assert assembler.abandon("the recording ended").incomplete_reason == "samples k=1..1 missing"


def test_record_figures_and_time_come_from_its_samples():
    assembler = TrialAssembler()
    _feed(assembler, range(N))
    record = _finish(assembler)
    e = np.array([_sample(k)[5] for k in range(N)])
    assert record.e_max == float(np.max(np.abs(e)))
    assert record.e_rms == float(np.sqrt(np.mean(e ** 2)))
    np.testing.assert_array_equal(record.time(2e-3), np.arange(N) * 2e-3)
    empty = _finish(TrialAssembler())
    assert empty.samples == 0 and math.isnan(empty.e_max) and math.isnan(empty.e_rms)


def test_a_chunk_is_its_samples_one_after_the_other():
    by_chunk, by_sample = TrialAssembler(), TrialAssembler()
    columns = list(zip(*(_sample(k)[3:] for k in range(N)), strict=True))
    by_chunk.add_chunk(1, 0, ID, *(c[:20] for c in columns))
    by_chunk.add_chunk(1, 20, ID, *(c[20:] for c in columns))
    _feed(by_sample, range(N))
    a, b = _finish(by_chunk), _finish(by_sample)
    assert a.complete and b.complete
    for column in ("k", "reference", "angle", "error", "feedforward_torque"):
        np.testing.assert_array_equal(getattr(a, column), getattr(b, column))


def test_a_refused_chunk_is_the_defect_of_its_trial():
    assembler = TrialAssembler()
    _feed(assembler, range(10))
    assembler.refuse(1, ID, "a chunk refused: why")
    _feed(assembler, range(10, N))
    assert _finish(assembler).incomplete_reason == "a chunk refused: why"
    # A trial's first defect stays its reason.
    _feed(assembler, [0, 2])
    assembler.refuse(1, ID, "a chunk refused: why")
    assert _finish(assembler).incomplete_reason == "samples k=1..1 missing"
    # A refusal of another trial abandons the current one and starts that trial.
    _feed(assembler, range(5))
    assembler.refuse(2, ID, "a chunk refused: why")
    assert assembler.trial == 2
    assert _finish(assembler, trial=2).incomplete_reason == "a chunk refused: why"
