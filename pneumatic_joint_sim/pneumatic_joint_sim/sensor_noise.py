"""Seeded, reproducible sensor noise for the joint's measurements.

Additive white Gaussian noise on the angle, velocity and both chamber pressures. The generator
is numpy's PCG64 seeded explicitly, so a run is reproducible from its seed alone; the lockstep
plant and the offline path draw the same sequence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NoiseLevels:
    """Standard deviations of the additive sensor noise (0 = ideal sensor).

    Attributes:
        angle_std: rad.
        velocity_std: rad/s.
        pressure_std: Pa, the same for both chambers.
    """

    angle_std: float = 0.0
    velocity_std: float = 0.0
    pressure_std: float = 0.0

    def __post_init__(self) -> None:
        for key in ("angle_std", "velocity_std", "pressure_std"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and 0.0 <= value < float("inf")):
                raise ValueError(f"noise {key} must be a finite number >= 0, got {value!r}")


class SensorNoise:
    """Adds seeded Gaussian noise to the measured part of a state.

    Each noisy measurement draws exactly four standard normal samples (angle, velocity, p1,
    p2, in this order), so the k-th measurement depends only on the seed and k.

    Args:
        levels: Noise standard deviations.
        seed: Seed of the PCG64 generator.
    """

    def __init__(self, levels: NoiseLevels, seed: int):
        self.seed = int(seed)
        self._ideal = levels == NoiseLevels()  # every channel noise-free: nothing is drawn
        self._std = np.array([levels.angle_std, levels.velocity_std,
                              levels.pressure_std, levels.pressure_std])
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence from the seed."""
        self._rng = np.random.Generator(np.random.PCG64(self.seed))

    def measure(self, x) -> tuple[float, float, float, float]:
        """Noisy (angle rad, velocity rad/s, p1 Pa, p2 Pa) of state ``x`` (shape ``(≥4,)``).

        With all levels zero the values of ``x`` are returned unchanged and nothing is drawn.
        """
        if self._ideal:
            return float(x[0]), float(x[1]), float(x[2]), float(x[3])
        angle, velocity, p1, p2 = (np.asarray(x[:4], dtype=np.float64)
                                   + self._std * self._rng.standard_normal(4)).tolist()
        return angle, velocity, p1, p2
