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
