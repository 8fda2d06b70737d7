"""The loop the ILC learns a run with: the gains the controller's start event carries.

The controller's "started" event (RunEvent) carries the gains it runs every joint with: an
array per gain (``GAIN_NAMES``), a value per joint. The ILC's model of the closed loop, and so
its law and convergence bound, is built from these; its own gain parameters (or
``gains_file``) give the model only until a run says which loop it is. ROS-free: the node and
its tests read a run's gains with the same code.
"""

from __future__ import annotations

from collections.abc import Sequence

from pneumatic_joint_control.gain_values import GAIN_NAMES, gains_of
from pneumatic_joint_control.joint_controller import ControllerGains, GainsError


def run_gains(event, joints: int) -> list[ControllerGains]:
    """Each joint's gains in a run's start event ``event`` (an object with the gain arrays).

    Raises:
        GainsError: an array without a value of each of the ``joints`` joints (none at all: a
            controller that does not send its gains), or a joint's invalid gains.
    """
    arrays = {name: list(getattr(event, name)) for name in GAIN_NAMES}
    wrong = [f"{len(values)} {name}" for name, values in arrays.items() if len(values) != joints]
    if wrong:
        raise GainsError(f"the start event carries {', '.join(wrong)} values, not one per "
                         f"joint ({joints})")
    gains = []
    for joint in range(joints):
        try:
            gains.append(gains_of({name: arrays[name][joint] for name in GAIN_NAMES}))
        except GainsError as exc:
            raise GainsError(f"joint {joint}: {exc}") from None
    return gains


def differing_gains(run: Sequence[ControllerGains],
                    modelled: Sequence[ControllerGains]) -> list[str]:
    """The names of the gains in which ``run`` differs from ``modelled`` for some joint."""
    return [name for name in GAIN_NAMES
            if any(getattr(a, name) != getattr(b, name)
                   for a, b in zip(run, modelled, strict=True))]
