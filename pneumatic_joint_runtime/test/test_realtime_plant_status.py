"""The realtime plant's diagnostics name a pause of the plant itself beside a gone controller."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from pneumatic_joint_runtime.realtime_driver import RealtimePlantDriver


class FakeNode:
    """What the driver asks of its node before it starts: its parameters, graph and log."""

    def __init__(self, use_sim_time: bool = False) -> None:
        self._sim = use_sim_time

    def get_parameter(self, name: str):
        assert name == "use_sim_time"
        return SimpleNamespace(value=self._sim)

    def count_publishers(self, _topic: str) -> int:
        return 1

    def get_logger(self):
        return SimpleNamespace(info=print, warning=print)


def driver() -> RealtimePlantDriver:
    plant = RealtimePlantDriver(FakeNode(), SimpleNamespace(step=0), object, "valve_command",
                                1e-3, lambda: 0.05, 1, 0, 1.0, object)
    plant._loop = SimpleNamespace(recorder=SimpleNamespace(cycles=0, late_cycles=0))
    return plant


def window(plant: RealtimePlantDriver, steps: int, missed: int, late_cycles: int):
    """One report period: ``steps`` more steps, of them ``missed`` with the safe input."""
    plant._plant.step += steps
    plant.commands.missed += missed
    plant._loop.recorder.cycles += steps
    plant._loop.recorder.late_cycles += late_cycles
    return plant.status()


def test_steps_without_command_with_the_plants_own_late_cycles_name_a_pause_too():
    plant = driver()
    assert window(plant, 1000, 0, 0).level == DiagnosticStatus.OK
    paused = window(plant, 1000, 40, 3)  # the plant's loop was late: maybe its own pause
    assert paused.level == DiagnosticStatus.ERROR and "this process paused" in paused.message
    gone = window(plant, 1000, 40, 0)  # on time, and still no command
    assert gone.level == DiagnosticStatus.ERROR and "controller gone" in gone.message


def test_a_realtime_driver_refuses_sim_time():
    with pytest.raises(ValueError, match="use_sim_time is for lockstep"):
        RealtimePlantDriver(FakeNode(use_sim_time=True), SimpleNamespace(step=0), object,
                            "valve_command", 1e-3, lambda: 0.05, 1, 0, 1.0, object)
