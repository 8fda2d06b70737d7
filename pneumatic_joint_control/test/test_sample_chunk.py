"""The controller's chunks of trial samples: sample-major columns, filled in place."""

import pytest

from pneumatic_joint_control.sample_chunk import COLUMNS, SampleChunk
from pneumatic_joint_control.sequencer import TrialSampleData


def step(k: int, joints: int = 2, trial: int = 1) -> tuple[TrialSampleData, ...]:
    """Sample k of every joint: joint j's values are k + j / 10 plus the column's index."""
    return tuple(TrialSampleData(trial, k, "0" * 16, *(k + j / 10 + c for c in range(5)))
                 for j in range(joints))


def test_a_chunk_holds_consecutive_samples_sample_major():
    chunk = SampleChunk(joints=2, size=3)
    assert [chunk.add(step(k)) for k in (4, 5, 6)] == [False, False, True]
    assert (chunk.trial, chunk.k_first, chunk.count) == (1, 4, 3)
    columns = chunk.columns()
    assert len(columns) == len(COLUMNS)
    for c, column in enumerate(columns):
        assert column.tolist() == [k + j / 10 + c for k in (4, 5, 6) for j in (0, 1)]


def test_a_chunk_s_columns_are_copies_of_what_it_holds_and_its_buffers_are_reused():
    chunk = SampleChunk(joints=1, size=4)
    buffers = chunk._columns
    for k in range(4):
        chunk.add(step(k, joints=1))
    chunk.clear()
    chunk.add(step(4, joints=1))
    partial = chunk.columns()
    assert [column.tolist() for column in partial] == [[4.0 + c] for c in range(5)]
    chunk.add(step(5, joints=1))  # the copy stays what the chunk held when it was taken
    assert partial[0].tolist() == [4.0]
    assert all(a is b for a, b in zip(buffers, chunk._columns, strict=True))  # in place


def test_only_the_next_sample_of_the_trial_follows():
    chunk = SampleChunk(joints=2, size=10)
    assert chunk.follows(step(7)[0])  # anything follows an empty chunk
    chunk.add(step(7))
    assert chunk.follows(step(8)[0])
    assert not chunk.follows(step(9)[0])  # samples skipped
    assert not chunk.follows(step(8, trial=2)[0])
    chunk.clear()
    assert chunk.count == 0 and chunk.follows(step(0, trial=2)[0])


@pytest.mark.parametrize(("joints", "size"), [(0, 5), (2, 0)])
def test_a_chunk_has_a_joint_and_a_sample(joints, size):
    with pytest.raises(ValueError, match="at least one joint and one sample"):
        SampleChunk(joints, size)
