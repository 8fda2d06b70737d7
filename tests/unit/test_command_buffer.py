"""The realtime plant's commands by the step they answer: on time, late (held), restarted."""

from types import SimpleNamespace

import pytest

from pneumatic_joint_sim.command_buffer import VALVES_CLOSED, CommandBuffer

TIMEOUT = 0.02


def answer(step: int) -> SimpleNamespace:
    """A command answering the state of ``step``, its flows naming the step."""
    return SimpleNamespace(step=step, mass_flow_1=step * 1e-6, mass_flow_2=-step * 1e-6)


def flows(step: int) -> tuple[float, float]:
    return (step * 1e-6, -step * 1e-6)


@pytest.mark.parametrize("delay", [1, 2, 3])
def test_every_step_integrates_with_the_answer_due_when_all_arrive_in_time(delay):
    buffer = CommandBuffer(delay)
    used = []
    for step in range(20):  # the controller answers each state within the period
        buffer.receive([answer(step)], now=step * 1e-3)
        used.append(buffer.due(step, now=step * 1e-3, timeout=TIMEOUT))
    # Step n -> n+1 with the answer to n + 1 - delay: the first delay-1 steps have none yet.
    assert used == [VALVES_CLOSED] * (delay - 1) + [flows(n + 1 - delay)
                                                     for n in range(delay - 1, 20)]
    assert (buffer.late, buffer.missed) == (0, 0)


def test_a_late_answer_is_replaced_by_the_newest_older_one_and_counted():
    buffer = CommandBuffer(2)
    buffer.receive([answer(0), answer(1)], now=0.0)
    assert buffer.due(2, now=0.0, timeout=TIMEOUT) == flows(1)  # on time
    # The answers to 2 and 3 come late: steps 3 and 4 hold the answer to 1, by 1 and 2 steps.
    assert buffer.due(3, now=1e-3, timeout=TIMEOUT) == flows(1)
    assert buffer.due(4, now=2e-3, timeout=TIMEOUT) == flows(1)
    buffer.receive([answer(2), answer(3), answer(4)], now=3e-3)
    # Step 5 wants the answer to 4; 2 and 3 are passed over, never applied late.
    assert buffer.due(5, now=3e-3, timeout=TIMEOUT) == flows(4)
    assert buffer.late == 2 and dict(buffer.lateness) == {1: 1, 2: 1}
    assert buffer.lateness_summary() == "1 by 1, 1 by 2"


def test_an_answer_to_a_later_state_waits_for_its_step():
    buffer = CommandBuffer(2)
    buffer.receive([answer(0), answer(1), answer(2)], now=0.0)
    assert buffer.due(1, now=0.0, timeout=TIMEOUT) == flows(0)
    assert buffer.due(2, now=0.0, timeout=TIMEOUT) == flows(1)
    assert buffer.late == 0


def test_silence_closes_the_valves_after_the_timeout_and_counts_only_after_a_command():
    buffer = CommandBuffer(1)
    assert buffer.due(0, now=10.0, timeout=TIMEOUT) == VALVES_CLOSED
    assert buffer.missed == 0  # no controller yet: nothing was missed
    buffer.receive([answer(1)], now=10.0)
    assert buffer.due(1, now=10.0 + TIMEOUT, timeout=TIMEOUT) == flows(1)
    assert buffer.due(2, now=10.0 + 2 * TIMEOUT, timeout=TIMEOUT) == VALVES_CLOSED
    assert buffer.missed == 1


def test_steps_counting_from_zero_again_start_over():
    """A restarted plant counts from 0: the old controller's answers to high steps must not
    block the new ones."""
    buffer = CommandBuffer(1)
    buffer.receive([answer(5000), answer(5001)], now=0.0)
    buffer.receive([answer(0)], now=1e-3)
    assert buffer.due(0, now=1e-3, timeout=TIMEOUT) == flows(0)
    assert buffer.late == 0


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_a_bad_delay_is_refused(bad):
    with pytest.raises(ValueError, match="delay_steps"):
        CommandBuffer(bad)
