"""The learner's rule for disturbed trials (IterativeLearner.screen_trial), ROS-free."""

from __future__ import annotations

import numpy as np
import pytest

from pneumatic_joint_ilc.laws import FastStartLaw, PTypeLaw, RelaxedLaw
from pneumatic_joint_ilc.learner import IterativeLearner
from pneumatic_joint_ilc.table_store import TableStore

N = 50
TID = "7f3a"


def learner(**kwargs) -> IterativeLearner:
    return IterativeLearner(PTypeLaw(gain=1.0, delay=0), 0.5, 1e-3, **kwargs)


def learn(lrn: IterativeLearner, trial: int, e_rms: float) -> np.ndarray:
    e = np.full(N, e_rms)
    record, problem = lrn.learn(TID, trial, lrn.first_table(TID, N), e, np.zeros(N),
                                e_rms, e_rms)
    assert problem is None
    return record.torque


def test_a_trial_far_worse_than_the_last_learned_is_skipped_at_most_limit_times(tmp_path):
    lrn = learner(store=TableStore(tmp_path), disturbance_ratio=2.0, disturbance_limit=2)
    assert lrn.screen_trial(TID, 1.0) is None  # nothing learned yet: no reference
    table = learn(lrn, 1, 0.01)
    assert lrn.screen_trial(TID, 0.02) is None  # exactly the ratio: learned from
    reason = lrn.screen_trial(TID, 0.03)
    assert "disturbed" in reason and "> 2 x" in reason and "trial 1" in reason
    assert "skipped 1 of at most 2" in reason
    assert "skipped 2 of at most 2" in lrn.screen_trial(TID, 0.05)
    np.testing.assert_array_equal(lrn.first_table(TID, N), table)  # the same table again
    stored = learner(store=TableStore(tmp_path)).tables[TID]
    assert [h["trial"] for h in stored.history] == [1]  # nothing written for a skipped trial
    assert lrn.screen_trial(TID, 0.05) is None  # third in a row: the plant changed, learn
    learn(lrn, 4, 0.05)
    assert lrn.screen_trial(TID, 0.09) is None  # the reference is now trial 4's
    assert "trial 4" in lrn.screen_trial(TID, 0.11)
    learn(lrn, 6, 0.04)  # learning resets the count
    assert "skipped 1 of" in lrn.screen_trial(TID, 0.1)
    lrn.new_run(TID)  # so does a new run: a run's first trial is not a second in a row
    assert "skipped 1 of" in lrn.screen_trial(TID, 0.1)
    assert lrn.screen_trial("beef", 1.0) is None  # per trajectory


def test_the_rule_off_and_forgetting_a_table():
    off = learner(disturbance_ratio=0.0)
    learn(off, 1, 0.01)
    assert off.screen_trial(TID, 100.0) is None
    lrn = learner()
    learn(lrn, 1, 0.01)
    assert lrn.screen_trial(TID, 1.0) is not None
    lrn.forget(TID)
    assert lrn.screen_trial(TID, 1.0) is None  # no table, no reference


def test_the_reference_survives_a_restart(tmp_path):
    first = learner(store=TableStore(tmp_path))
    learn(first, 1, 0.01)
    again = learner(store=TableStore(tmp_path))  # reloads the table and its history
    assert again.screen_trial(TID, 0.03) is not None
    assert again.screen_trial(TID, 0.015) is None


@pytest.mark.parametrize("kwargs, match", [
    ({"disturbance_ratio": -1.0}, "disturbance_ratio"),
    ({"disturbance_ratio": 1.0}, "0 \\(off\\) or > 1"),
    ({"disturbance_ratio": float("nan")}, "disturbance_ratio"),
    ({"disturbance_limit": 0}, "disturbance_limit"),
    ({"disturbance_limit": 1.5}, "disturbance_limit"),
])
def test_bad_rule_parameters_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        learner(**kwargs)


def test_a_table_never_changes_its_length():
    """A trial of another length for a trajectory that has a table (only a forged one can be)
    is refused: the persisted table is not replaced by one of another length."""
    learner = IterativeLearner(PTypeLaw(gain=1.0, delay=0), 0.5, 1e-3)
    n = 50
    learner.learn("0123456789abcdef", 1, np.zeros(n), np.ones(n), np.zeros(n), 1.0, 1.0)
    with pytest.raises(ValueError, match="whose table has 50"):
        learner.learn("0123456789abcdef", 2, np.zeros(1), np.ones(1), np.zeros(1), 1.0, 1.0)
    assert len(learner.tables["0123456789abcdef"].torque) == n


def test_a_schedule_counts_the_trials_its_table_learned_from_across_runs(tmp_path):
    """A fast start belongs to a new table: a table persisted by an earlier run (whose next run
    starts at trial 1 again) is learned on by the steady law."""
    start, steady = PTypeLaw(gain=2.0, delay=0), PTypeLaw(gain=1.0, delay=0)
    law = FastStartLaw("scheduled", start, steady, start_trials=1)
    first = IterativeLearner(law, 0.5, 1e-3, store=TableStore(tmp_path))
    e = np.full(N, 0.01)
    record, _ = first.learn(TID, 1, np.zeros(N), e, np.zeros(N), 0.01, 0.01)
    np.testing.assert_array_equal(record.torque, start.update(np.zeros(N), e))
    again = IterativeLearner(law, 0.5, 1e-3, store=TableStore(tmp_path))
    table = again.first_table(TID, N)
    record, _ = again.learn(TID, 1, table, e, np.zeros(N), 0.01, 0.01)
    np.testing.assert_array_equal(record.torque, steady.update(table, e))


def test_a_relaxed_law_sees_the_e_max_of_every_trial_its_table_learned_from(tmp_path):
    """The rises that relax the step are counted over the table's whole history, so a table
    persisted by an earlier run keeps its relaxed step."""
    plain = PTypeLaw(gain=1.0, delay=0)
    law = RelaxedLaw(plain, relaxation=0.5)
    first = IterativeLearner(law, 0.5, 1e-3, store=TableStore(tmp_path))
    for trial, e_max in enumerate((0.01, 0.02, 0.01), start=1):
        first.learn(TID, trial, first.first_table(TID, N), np.full(N, e_max), np.zeros(N),
                    e_max, e_max)
    again = IterativeLearner(law, 0.5, 1e-3, store=TableStore(tmp_path))
    table, e = again.first_table(TID, N), np.full(N, 0.02)
    record, _ = again.learn(TID, 1, table, e, np.zeros(N), 0.02, 0.02)  # the second rise
    np.testing.assert_allclose(record.torque, table + 0.5 * (plain.update(table, e) - table))
