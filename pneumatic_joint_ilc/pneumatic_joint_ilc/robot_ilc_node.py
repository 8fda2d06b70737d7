"""ROS 2 robot ILC node: one learner per joint of a robot, one table message per trial.

The ILC node (``ilc_node``) for a robot: subscribes ``run_event``, ``robot_trial_sample``
(RobotTrialSample) and ``robot_trial_result`` (RobotTrialResult); publishes
``robot_feedforward_table`` (RobotFeedforwardTable: every joint's table for the next trial,
reliable + transient local) and ``/diagnostics``. Each joint learns from its own error with
the law built for its own loop (its profile and the gains of ``gains_file`` for it); its
tables persist in ``table_dir/<joint name>`` (a robot of one joint: in ``table_dir``), keyed
by the robot trajectory's id. Service
``forget_table`` forgets a trajectory's tables of every joint. Parameters: the ILC's
(``ilc_parameters``) with ``robot`` for the per-joint ones.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from pneumatic_joint_control.gain_parameters import profile_gains
from pneumatic_joint_description.robot import load_robot
from pneumatic_joint_ilc.ilc_node import IlcNode
from pneumatic_joint_ilc.ilc_parameters import robot_ilc_parameters
from pneumatic_joint_ilc.learner import IterativeLearner
from pneumatic_joint_ilc.learning import Learner, joint_table_dir
from pneumatic_joint_ilc.table_store import TableStore
from pneumatic_joint_msgs.msg import RobotFeedforwardTable, RobotTrialResult, RobotTrialSample
from pneumatic_joint_runtime.node_main import run_node


class RobotIlcNode(IlcNode):
    SAMPLE, RESULT, TABLE = RobotTrialSample, RobotTrialResult, RobotFeedforwardTable
    SAMPLE_TOPIC, RESULT_TOPIC, TABLE_TOPIC = ("robot_trial_sample", "robot_trial_result",
                                               "robot_feedforward_table")

    def __init__(self) -> None:
        super().__init__("robot_ilc", robot_ilc_parameters())

    def _build_learner(self, p, table_dir: Path) -> Learner:
        self.robot = load_robot(p.robot)
        self.hardware_id, self.names = self.robot.name, self.robot.joint_names
        self.profiles = [joint.profile for joint in self.robot.joints]
        self.loop_gains = [profile_gains(p.gains_file, joint.profile.name)
                           for joint in self.robot.joints]
        laws = self._build_laws(self._law_values())
        learner = Learner([
            IterativeLearner(law, bound, self.dt,
                             TableStore(joint_table_dir(table_dir, self.names, joint.name)),
                             disturbance_ratio=p.disturbance_ratio,
                             disturbance_limit=p.disturbance_limit)
            for joint, (law, bound) in zip(self.robot.joints, laws, strict=True)])
        self.get_logger().info(
            f"robot ilc for '{self.robot.name}' ({len(self.names)} joints): law "
            f"{learner.law.name}, convergence bounds "
            f"{', '.join(f'{bound:.4f}' for _, bound in laws)}, {len(learner.tables)} "
            f"table(s) from {table_dir}")
        return learner

    def _result_problem(self, msg: RobotTrialResult) -> str | None:
        if list(msg.name) != self.names or len(msg.e_max) != len(self.names) \
                or len(msg.e_rms) != len(self.names):
            return (f"it is for joints {list(msg.name)} with {len(msg.e_max)} figures, this "
                    f"robot's are {self.names}")
        return super()._result_problem(msg)

    @staticmethod
    def _columns(msg: RobotTrialSample) -> tuple:
        return (msg.reference, msg.angle, msg.error, msg.feedforward_torque, msg.feedback_torque)

    def _joint_label(self, index: int) -> str:
        return f"joint {self.names[index]}: "

    def _publish(self, trajectory_id: str, trial: int, tables) -> None:
        torque = np.stack([np.asarray(table, dtype=float) for table in tables])
        table = RobotFeedforwardTable(
            trajectory_id=trajectory_id, trial=trial, sample_period=self.dt,
            law=self.learner.law.name, name=self.names,
            delay=[learner.law.delay for learner in self.learner.joints],
            convergence_bound=[learner.bound for learner in self.learner.joints],
            samples=torque.shape[1], torque=torque.ravel())
        table.header.stamp = self.get_clock().now().to_msg()
        self.table_pub.publish(table)
        # The controller may have waited for these tables, silent: its silence counts from now.
        self.controllers.follows(self.controllers.source, time.monotonic())
        self.get_logger().debug(f"published the tables for trial {trial} of {trajectory_id}")


def main(args=None) -> int:
    return run_node(RobotIlcNode, "robot_ilc", args)


if __name__ == "__main__":
    sys.exit(main())
