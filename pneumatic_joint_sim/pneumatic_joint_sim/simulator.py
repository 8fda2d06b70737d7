"""The simulated plant: true joint state, step counter and sensor noise in one object.

Used by the plant node and by the offline (ROS-free) path alike, so both produce the same
numbers for the same profile, seed and command sequence.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pneumatic_joint_description.profile import JointProfile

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
        self.dt = self.model.dt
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
