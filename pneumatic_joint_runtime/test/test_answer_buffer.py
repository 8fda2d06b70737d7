"""A realtime plant's commands by the step they answer: on time, late (held), restarted."""

from types import SimpleNamespace

import pytest

from pneumatic_joint_runtime.answer_buffer import AnswerBuffer

TIMEOUT = 0.02


def answer(step: int, scale: float = 1e-6) -> SimpleNamespace:
    """A command answering the state of ``step``, its flows naming the step."""
    return SimpleNamespace(step=step, mass_flow_1=step * scale, mass_flow_2=-step * scale)


@pytest.mark.parametrize("delay", [1, 2, 3])
def test_every_step_integrates_with_the_answer_due_when_all_arrive_in_time(delay):
    buffer = AnswerBuffer(delay)
    used = []
    for step in range(20):  # the controller answers each state within the period
        buffer.receive([answer(step)], now=step * 1e-3, step=step)
        used.append(buffer.due(step, now=step * 1e-3, timeout=TIMEOUT))
    # Step n -> n+1 with the answer to n + 1 - delay: the first delay-1 steps have none yet.
    assert used == [None] * (delay - 1) + [answer(n + 1 - delay)
                                                     for n in range(delay - 1, 20)]
    assert (buffer.late, buffer.missed) == (0, 0)


def test_a_late_answer_is_replaced_by_the_newest_older_one_and_counted():
    buffer = AnswerBuffer(2)
    buffer.receive([answer(0), answer(1)], now=0.0, step=1)
    assert buffer.due(2, now=0.0, timeout=TIMEOUT) == answer(1)  # on time
    # The answers to 2 and 3 come late: steps 3 and 4 hold the answer to 1, by 1 and 2 steps.
    assert buffer.due(3, now=1e-3, timeout=TIMEOUT) == answer(1)
    assert buffer.last_lateness == 1
    assert buffer.due(4, now=2e-3, timeout=TIMEOUT) == answer(1)
    assert buffer.last_lateness == 2
    buffer.receive([answer(2), answer(3), answer(4)], now=3e-3, step=4)
    # Step 5 wants the answer to 4; 2 and 3 are passed over, never applied late.
    assert buffer.due(5, now=3e-3, timeout=TIMEOUT) == answer(4)
    assert buffer.late == 2 and dict(buffer.lateness) == {1: 1, 2: 1}
    assert buffer.last_lateness == 0  # the last due() was on time
    assert buffer.lateness_summary() == "1 by 1, 1 by 2"


def test_an_answer_to_a_later_state_waits_for_its_step():
    buffer = AnswerBuffer(2)
    buffer.receive([answer(0), answer(1), answer(2)], now=0.0, step=2)
    assert buffer.due(1, now=0.0, timeout=TIMEOUT) == answer(0)
    assert buffer.due(2, now=0.0, timeout=TIMEOUT) == answer(1)
    assert buffer.late == 0


def test_the_newest_answer_to_a_state_counts_older_ones_are_ignored():
    """The controller's watchdog answers the last state again with closed valves: that
    replaces the command, queued or already in use; an answer to an older state never takes
    the place of a newer one."""
    buffer = AnswerBuffer(1)
    buffer.receive([answer(5)], now=0.0, step=5)
    assert buffer.due(5, now=0.0, timeout=TIMEOUT) == answer(5)
    closed = SimpleNamespace(step=5, mass_flow_1=0.0, mass_flow_2=0.0)
    buffer.receive([closed], now=1e-3, step=6)
    assert buffer.due(6, now=1e-3, timeout=TIMEOUT) is closed
    buffer.receive([answer(7), answer(6)], now=2e-3, step=7)  # 6 after 7: out of order
    assert buffer.due(7, now=2e-3, timeout=TIMEOUT) == answer(7)
    assert buffer.due(8, now=3e-3, timeout=TIMEOUT) == answer(7)  # late, not the answer to 6


def test_silence_closes_the_valves_and_nothing_from_before_it_comes_back():
    buffer = AnswerBuffer(2)
    assert buffer.due(0, now=10.0, timeout=TIMEOUT) is None
    assert buffer.missed == 0  # no controller yet: nothing was missed
    buffer.receive([answer(0), answer(1)], now=10.0, step=1)
    assert buffer.due(2, now=10.0, timeout=TIMEOUT) == answer(1)
    assert buffer.due(3, now=10.0 + 2 * TIMEOUT, timeout=TIMEOUT) is None
    assert buffer.missed == 1
    # A controller back after the silence: its first answer (to 50) is due at step 51; at 50
    # the valves stay closed rather than taking the command from before the silence.
    buffer.receive([answer(50)], now=11.0, step=50)
    assert buffer.due(50, now=11.0, timeout=TIMEOUT) is None
    assert buffer.due(51, now=11.0, timeout=TIMEOUT) == answer(50)


def test_answers_to_another_plants_states_are_ignored():
    """A new plant counts from 0 while the old controller's answers to high steps are still in
    flight: a command for a state not published yet is not this plant's."""
    buffer = AnswerBuffer(1)
    buffer.receive([answer(5000), answer(5001), answer(0)], now=0.0, step=0)
    assert buffer.due(0, now=0.0, timeout=TIMEOUT) == answer(0)
    assert buffer.late == 0


def test_after_a_restart_only_answers_to_new_states_are_taken():
    buffer = AnswerBuffer(2)
    buffer.receive([answer(9), answer(10)], now=0.0, step=10)
    buffer.restart(11)  # the plant was reset after publishing state 10
    buffer.receive([answer(10, 2e-6)], now=1e-3, step=10)  # answers the old joint
    assert buffer.due(10, now=1e-3, timeout=TIMEOUT) is None
    assert buffer.due(11, now=1e-3, timeout=TIMEOUT) is None
    buffer.receive([answer(11)], now=2e-3, step=11)
    assert buffer.due(12, now=2e-3, timeout=TIMEOUT) == answer(11)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_a_bad_delay_is_refused(bad):
    with pytest.raises(ValueError, match="delay_steps"):
        AnswerBuffer(bad)
