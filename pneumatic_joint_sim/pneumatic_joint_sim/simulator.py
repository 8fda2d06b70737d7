"""The simulated plant: every joint of a robot description stepped together (:class:`Plant`).

Each joint is a :class:`PlantSimulator` (its true state, step counter and sensor noise); a
single joint is a description of one joint.

:class:`Plant` is what the plant node and the offline (ROS-free) path both step, so both
produce the same numbers for the same description, seed and command sequence.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from pneumatic_joint_description.profile import JointProfile
from pneumatic_joint_description.robot import Robot

from .model import ANGLE, PneumaticJointModel
from .sensor_noise import NoiseLevels, SensorNoise


class PlantSimulator:
    """Steps the joint model and measures it with seeded noise.

    The measurement of step k is drawn once, when step k is reached (at construction/reset for
    k = 0, else by :meth:`advance`). Hence it does not depend on how often :meth:`measure` is
    called, and the noise of step k depends only on the seed and k.

    Args:
        profile: Joint parameters.
        dt: Step period, s.
        noise: Sensor noise levels.
        seed: Seed of the noise generator.
        initial_angle: rad; initial_p1, initial_p2: Pa (default p_mean). The joint starts at
            rest with zero valve flow.
        substeps: Sub-steps per step (``None``: the model's choice for this profile).
        load: The angle-dependent load torque the joint carries (a link's gravity), N m as a
            function of the true angle, rad; held over each step at the step's start angle,
            like the valve command. None: no such load.
    """

    def __init__(self, profile: JointProfile, dt: float = 1e-3,
                 noise: NoiseLevels = NoiseLevels(), seed: int = 0,  # noqa: B008 (frozen, immutable)
                 initial_angle: float = 0.0, initial_p1: float | None = None,
                 initial_p2: float | None = None, substeps: int | None = None,
                 load: Callable[[float], float] | None = None):
        self.profile = profile
        self.load = load
        self.model = PneumaticJointModel(profile, dt, substeps)
        self._initial = self.model.initial_state(initial_angle, initial_p1, initial_p2)
        self._noise = SensorNoise(noise, seed)
        self.reset()

    @property
    def step_index(self) -> int:
        """Index k of the current step (0 after construction or reset)."""
        return self._k

    @property
    def state(self) -> np.ndarray:
        """Copy of the true state x(k), shape ``(STATE_SIZE,)``."""
        return self._x.copy()

    def measure(self) -> tuple[float, float, float, float]:
        """Measured (angle rad, velocity rad/s, p1 Pa, p2 Pa) of step k."""
        return self._measurement

    def advance(self, mass_flow_cmd: tuple[float, float], load_torque: float = 0.0) -> None:
        """Integrate from step k to k+1 with the valve command (kg/s) and load (N m) held.

        ``load_torque`` comes on top of the simulator's own angle-dependent ``load``.
        """
        if self.load is not None:
            load_torque += self.load(float(self._x[ANGLE]))
        self._x = self.model.step(self._x, mass_flow_cmd, load_torque)
        self._k += 1
        self._measurement = self._noise.measure(self._x)

    def reset(self) -> None:
        """Back to the initial state, k = 0, noise sequence from the seed's start."""
        self._x = self._initial.copy()
        self._k = 0
        self._noise.reset()
        self._measurement = self._noise.measure(self._x)


class Plant:
    """Steps every joint of ``robot`` with its valve command; measures all.

    The joints are independent plants (each its chambers, valves, friction and the gravity of
    the link it carries); what makes them one plant is one step for all, one state of all and
    one command for all. Joint i's sensor noise is seeded with ``seed + i``.

    Args:
        robot: The joints, their profiles and loads.
        dt: Step period, s.
        noise: Sensor noise levels (every joint alike).
        seed: Noise seed of joint 0; joint i uses ``seed + i``.
        initial_angles: Per joint, rad (default 0 for all). Every joint starts at rest with
            zero valve flow.
        initial_pressures: Per joint (p1, p2), Pa, None for the mean pressure (the default).
        friction: False: every joint without friction.
    """

    def __init__(self, robot: Robot, dt: float = 1e-3,
                 noise: NoiseLevels = NoiseLevels(),  # noqa: B008 (frozen, immutable)
                 seed: int = 0, initial_angles: Sequence[float] | None = None,
                 initial_pressures: Sequence[tuple[float | None, float | None]] | None = None,
                 friction: bool = True) -> None:
        n = len(robot.joints)
        angles = [0.0] * n if initial_angles is None else list(initial_angles)
        pressures = [(None, None)] * n if initial_pressures is None else list(initial_pressures)
        if len(angles) != n or len(pressures) != n:
            raise ValueError(f"{len(angles)} initial angles and {len(pressures)} initial "
                             f"pressures for a robot of {n} joints")
        self.joints = tuple(
            PlantSimulator(joint.profile if friction else joint.profile.without_friction(),
                           dt=dt, noise=noise, seed=seed + i, initial_angle=angle,
                           initial_p1=p1, initial_p2=p2,
                           load=None if joint.load is None else joint.load.torque)
            for i, (joint, angle, (p1, p2)) in enumerate(zip(robot.joints, angles, pressures,
                                                             strict=True)))

    @property
    def step_index(self) -> int:
        """Index k of the current step (0 after construction or reset)."""
        return self.joints[0].step_index

    def measure(self) -> list[tuple[float, float, float, float]]:
        """Per joint the measured (angle rad, velocity rad/s, p1 Pa, p2 Pa) of step k."""
        return [joint.measure() for joint in self.joints]

    def advance(self, flows: Sequence[tuple[float, float]],
                load_torques: Sequence[float] | None = None) -> None:
        """Integrate every joint from step k to k+1 with its valve command (kg/s) held.

        ``load_torques``: per joint an external load, N m, on top of its link's gravity.
        """
        if len(flows) != len(self.joints):
            raise ValueError(f"{len(flows)} valve commands for {len(self.joints)} joints")
        loads = [0.0] * len(self.joints) if load_torques is None else load_torques
        for joint, flow, load in zip(self.joints, flows, loads, strict=True):
            joint.advance(flow, load)

    def reset(self) -> None:
        """Every joint back to its initial state, k = 0."""
        for joint in self.joints:
            joint.reset()
