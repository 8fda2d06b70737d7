"""Checks of the numeric arguments of the learning laws, their analysis and their factory.

Each returns the value as a Python number or raises a ``ValueError`` whose message names the
argument, so that a bad node parameter is reported by its name.
"""

from __future__ import annotations

import math

import numpy as np


def check_number(name: str, value, minimum: float = -math.inf, strict: bool = False,
                 allow_inf: bool = False) -> float:
    """A real number >= ``minimum`` (> with ``strict``), finite unless ``allow_inf``.

    Args:
        name: Argument name for the message.
        value: The value to check (a bool is refused).
        minimum: Smallest allowed value.
        strict: Refuse ``minimum`` itself.
        allow_inf: Accept +inf (a limit that does not limit).

    Returns:
        The value as float.

    Raises:
        ValueError: Not a number, NaN, infinite (unless allowed) or below ``minimum``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf) or value < minimum \
            or (strict and value <= minimum):
        relation = ">" if strict else ">="
        raise ValueError(f"{name} must be a finite number {relation} {minimum:g}, "
                         f"got {value!r}")
    return value


def check_int(name: str, value, minimum: int) -> int:
    """An integer >= ``minimum``.

    Args:
        name: Argument name for the message.
        value: The value to check (a bool or a float is refused).
        minimum: Smallest allowed value.

    Returns:
        The value as int.

    Raises:
        ValueError: Not an integer, or below ``minimum``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)
