"""The simulated robot: one :class:`PlantSimulator` per joint, stepped together.

The joints are independent plants (each its chambers, valves, friction and the gravity of
the link it carries); what makes them a robot here is one step for all, one state of all and
one command for all, as one plant process serves them. Joint i's sensor noise is seeded with
``seed + i``, so a robot of one joint is the single-joint plant, number for number.
"""

from __future__ import annotations

from collections.abc import Sequence

from pneumatic_joint_description.robot import Robot

from .sensor_noise import NoiseLevels
from .simulator import PlantSimulator


class RobotPlant:
    """Steps every joint of ``robot`` with its valve command; measures all.

    Args:
        robot: The joints, their profiles and loads.
        dt: Step period, s.
        noise: Sensor noise levels (every joint alike).
        seed: Noise seed of joint 0; joint i uses ``seed + i``.
        initial_angles: Per joint, rad (default 0 for all). Every joint starts at rest at its
            mean pressure with zero valve flow.
        friction: False: every joint without friction.
    """

    def __init__(self, robot: Robot, dt: float = 1e-3,
                 noise: NoiseLevels = NoiseLevels(),  # noqa: B008 (frozen, immutable)
                 seed: int = 0, initial_angles: Sequence[float] | None = None,
                 friction: bool = True) -> None:
        angles = [0.0] * len(robot.joints) if initial_angles is None else list(initial_angles)
        if len(angles) != len(robot.joints):
            raise ValueError(f"{len(angles)} initial angles for a robot of "
                             f"{len(robot.joints)} joints")
        self.robot = robot
        self.joints = tuple(
            PlantSimulator(joint.profile if friction else joint.profile.without_friction(),
                           dt=dt, noise=noise, seed=seed + i, initial_angle=angle,
                           load=None if joint.load is None else joint.load.torque)
            for i, (joint, angle) in enumerate(zip(robot.joints, angles, strict=True)))
        self.dt = self.joints[0].dt

    @property
    def step_index(self) -> int:
        """Index k of the current step (0 after construction or reset)."""
        return self.joints[0].step_index

    def measure(self) -> list[tuple[float, float, float, float]]:
        """Per joint the measured (angle rad, velocity rad/s, p1 Pa, p2 Pa) of step k."""
        return [joint.measure() for joint in self.joints]

    def advance(self, flows: Sequence[tuple[float, float]]) -> None:
        """Integrate every joint from step k to k+1 with its valve command (kg/s) held."""
        if len(flows) != len(self.joints):
            raise ValueError(f"{len(flows)} valve commands for {len(self.joints)} joints")
        for joint, flow in zip(self.joints, flows, strict=True):
            joint.advance(flow)

    def reset(self) -> None:
        """Every joint back to its initial state, k = 0."""
        for joint in self.joints:
            joint.reset()
