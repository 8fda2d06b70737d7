"""A robot's learning: one learner and one assembler per joint, seen as one."""

from __future__ import annotations

import numpy as np

from pneumatic_joint_description.robot import MAX_JOINT_NAME
from pneumatic_joint_ilc.learner import IterativeLearner
from pneumatic_joint_ilc.learning import Assembler, Learner
from pneumatic_joint_ilc.table_store import TableStore


class Doubling:
    """A law: u_{j+1} = u_j + 2 e_j."""

    name, delay = "doubling", 0

    def update(self, u, e, feedback, trials_learned=0, e_max_history=()):
        return np.asarray(u) + 2.0 * np.asarray(e)


def test_each_joint_assembles_its_own_samples():
    assembler = Assembler(2)
    for k in range(3):
        assembler.add(1, k, "0" * 16, [0.1, 0.2], [0.0, 0.1], [0.1 * k, -0.1 * k], [0.0, 0.0],
                      [1.0, 2.0])
    a, b = assembler.finish(1, "0" * 16, 3, True)
    assert a.complete and b.complete
    assert np.allclose(a.error, [0.0, 0.1, 0.2]) and np.allclose(b.error, [0.0, -0.1, -0.2])


def test_a_sample_of_another_robot_is_a_defect_of_every_joint():
    assembler = Assembler(2)
    assembler.add(1, 0, "0" * 16, [0.1], [0.0], [0.1], [0.0], [0.0])  # one joint's arrays
    records = assembler.finish(1, "0" * 16, 1, True)
    assert not any(record.complete for record in records)


def chunk_columns(ks, joints: int = 2) -> list[list[float]]:
    """Sample-major columns of samples ``ks``: joint j of sample k has k + j / 10 (+ c)."""
    return [[k + j / 10 + c for k in ks for j in range(joints)] for c in range(5)]


def test_a_chunk_s_columns_are_sample_major():
    """The same samples in chunks of 3 and one at a time give the same records, to the bit."""
    tid = "0" * 16
    by_chunk, by_sample = Assembler(2), Assembler(2)
    for k0 in range(0, 7, 3):
        ks = range(k0, min(k0 + 3, 7))
        assert by_chunk.add_chunk(1, k0, len(ks), tid, *chunk_columns(ks), 7) is None
        for k in ks:
            by_sample.add(1, k, tid, *chunk_columns([k]))
    assert by_chunk.samples == 7
    for a, b in zip(by_chunk.finish(1, tid, 7, True), by_sample.finish(1, tid, 7, True),
                    strict=True):
        assert a.complete and b.complete
        for column in ("k", "reference", "angle", "error", "feedforward_torque",
                       "feedback_torque"):
            np.testing.assert_array_equal(getattr(a, column), getattr(b, column))
    assembler = Assembler(2)  # each joint its own values: joint 1's from index 1 on
    assembler.add_chunk(1, 0, 2, tid, *chunk_columns(range(2)), 2)
    a, b = assembler.finish(1, tid, 2, True)
    assert a.error.tolist() == [2.0, 3.0] and b.error.tolist() == [2.1, 3.1]


def test_a_malformed_chunk_is_refused_and_its_trial_not_learned_from():
    tid = "0" * 16
    nan = float("nan")
    cases = [
        (0, 0, [[]] * 5, "no samples (count 0)"),
        (0, 2, chunk_columns(range(2), joints=1), "arrays of 2, 2, 2, 2, 2 values for 2 "
         "samples of 2 joint(s): not count × joints = 4"),
        (8, 3, chunk_columns(range(8, 11)), "samples k=8..10 beyond the trial's 10"),
        (0, 2, [[0.0, 0.0, nan, 0.0], *chunk_columns(range(2))[1:]],
         "non-finite value in samples k=0..1"),
    ]
    for k0, count, columns, reason in cases:
        assembler = Assembler(2)
        assert assembler.add_chunk(1, k0, count, tid, *columns, 10) == reason
        # What comes after it is of a trial not learned from, complete as it may look.
        assembler.add_chunk(1, 0, 10, tid, *chunk_columns(range(10)), 10)
        records = assembler.finish(1, tid, 10, True)
        assert [r.incomplete_reason for r in records] == [f"a chunk refused: {reason}"] * 2
        assert all(r.samples == 0 for r in records)


def test_the_joints_tables_persist_apart_under_one_trajectory_id(tmp_path):
    learners = [IterativeLearner(Doubling(), 0.5, 1e-3, TableStore(tmp_path / name))
                for name in ("a", "b")]
    robot = Learner(learners)
    tid = "0123456789abcdef"
    assert robot.first_table(tid, 3).shape == (2, 3)
    for learner, error in zip(learners, (0.1, -0.2), strict=True):
        learner.learn(tid, 1, np.zeros(3), np.full(3, error), np.zeros(3), abs(error), error)
    again = Learner([IterativeLearner(Doubling(), 0.5, 1e-3, TableStore(tmp_path / name))
                          for name in ("a", "b")])
    assert np.allclose(again.first_table(tid, 3), [[0.2] * 3, [-0.4] * 3])
    assert again.forget(tid) and not again.forget(tid)


def _robot_learner(table_dir, names):
    return Learner([IterativeLearner(Doubling(), 0.5, 1e-3,
                                          TableStore(table_dir / name))
                         for name in names])


def test_a_joint_directory_linked_out_of_the_table_directory_is_a_problem_not_a_path(tmp_path):
    names, tid = ["a", "b"], "0123456789abcdef"
    first = _robot_learner(tmp_path / "tables", names)
    for learner, error in zip(first.joints, (0.1, -0.2), strict=True):
        learner.learn(tid, 1, np.zeros(3), np.full(3, error), np.zeros(3), abs(error), error)
    outside = tmp_path / "outside"
    (tmp_path / "tables" / "b").rename(outside)
    (tmp_path / "tables" / "b").symlink_to(outside)
    before = (outside / f"{tid}.json").read_bytes()
    again = _robot_learner(tmp_path / "tables", names)
    assert np.allclose(again.joints[0].first_table(tid, 3), 0.2)  # joint a's table loads
    assert [("symbolic link" in str(problem)) for problem in again.problems] == [True]
    _, failure = again.joints[1].learn(tid, 1, np.zeros(3), np.full(3, 0.5), np.zeros(3), 0.5,
                                       0.5)
    assert "symbolic link" in str(failure)
    assert (outside / f"{tid}.json").read_bytes() == before  # nothing written through the link
    assert np.allclose(again.joints[1].first_table(tid, 3), 1.0)  # learned, kept in memory


def test_the_longest_joint_name_s_tables_save(tmp_path):
    names, tid = ["a", "j" * MAX_JOINT_NAME], "0123456789abcdef"
    robot = _robot_learner(tmp_path, names)
    for learner in robot.joints:
        _, failure = learner.learn(tid, 1, np.zeros(3), np.full(3, 0.1), np.zeros(3), 0.1, 0.1)
        assert failure is None
    assert np.allclose(_robot_learner(tmp_path, names).first_table(tid, 3), 0.2)
