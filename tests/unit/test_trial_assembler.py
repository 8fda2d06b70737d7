"""Trial assembly: complete trials, gaps, duplicates, out-of-order samples, wrong ids."""

import math

import numpy as np
import pytest

from pneumatic_joint_ilc.trial_assembler import AssembledTrial, IncompleteTrial, TrialAssembler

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
    assert isinstance(trial, AssembledTrial)
    assert (trial.trial, trial.trajectory_id, trial.samples) == (1, ID, N)
    k = np.arange(N)
    np.testing.assert_allclose(trial.e, 1e-3 * np.sin(k))
    np.testing.assert_allclose(trial.u, 0.1 * k)
    np.testing.assert_allclose(trial.reference, 0.01 * k)
    np.testing.assert_allclose(trial.reference - trial.angle, trial.e, atol=1e-15)


def test_assembler_resets_after_finish():
    assembler = TrialAssembler(expected_samples=N)
    _feed(assembler, range(N))
    assert isinstance(_finish(assembler), AssembledTrial)
    _feed(assembler, range(N), trial=2)
    assert isinstance(_finish(assembler, trial=2), AssembledTrial)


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
    assert isinstance(result, IncompleteTrial)
    assert reason in result.reason


def test_aborted_trial_carries_the_reason():
    assembler = TrialAssembler()
    _feed(assembler, range(N))
    result = _finish(assembler, complete=False, reason="stop requested")
    assert isinstance(result, IncompleteTrial)
    assert result.reason == "trial aborted: stop requested"


@pytest.mark.parametrize(("trial", "trajectory_id"), [(2, ID), (1, "fedcba9876543210")])
def test_result_of_another_trial_or_trajectory_is_refused(trial, trajectory_id):
    assembler = TrialAssembler()
    _feed(assembler, range(N))
    result = _finish(assembler, trial=trial, trajectory_id=trajectory_id)
    assert isinstance(result, IncompleteTrial)
    assert "but the samples are of trial 1" in result.reason


def test_change_of_trial_or_trajectory_abandons_the_current_trial():
    assembler = TrialAssembler()
    _feed(assembler, range(20))
    abandoned = assembler.add(*_sample(0, trial=1, trajectory_id="abcd"))
    assert isinstance(abandoned, IncompleteTrial)
    assert (abandoned.trial, abandoned.trajectory_id, abandoned.samples) == (1, ID, 20)
    assert "no result received" in abandoned.reason
    _feed(assembler, range(1, N), trajectory_id="abcd")
    assert isinstance(_finish(assembler, trajectory_id="abcd"), AssembledTrial)
    _feed(assembler, range(10), trial=3)
    abandoned = assembler.add(*_sample(0, trial=4))
    assert abandoned.trial == 3


def test_expected_samples_are_enforced():
    assembler = TrialAssembler(expected_samples=N)
    _feed(assembler, range(N + 1))
    result = _finish(assembler)
    assert isinstance(result, IncompleteTrial) and f"beyond the expected {N}" in result.reason
    assembler = TrialAssembler(expected_samples=N)
    _feed(assembler, range(N))
    result = _finish(assembler, samples=N + 10)
    assert isinstance(result, IncompleteTrial) and "the trajectory has" in result.reason


def test_non_finite_values_and_empty_trials_are_refused():
    assembler = TrialAssembler()
    _feed(assembler, range(10))
    assembler.add(1, 10, ID, 0.0, math.nan, 0.0, 0.0)
    _feed(assembler, range(11, N))
    assert "non-finite value in sample k=10" in _finish(assembler).reason
    assert _finish(TrialAssembler()).reason == "no samples received"


def test_bad_expected_samples():
    with pytest.raises(ValueError, match="expected_samples"):
        TrialAssembler(expected_samples=0)
