"""The realtime loop's end when a node's context is shut down under it (SIGINT)."""

import threading

from pneumatic_joint_runtime.realtime_loop import RealtimeLoop


def _run_until_raised(alive: bool) -> list:
    """A loop whose cycle raises after a few cycles; the exceptions that reached the thread."""
    raised, cycles = [], []
    done = threading.Event()

    def cycle(_now, _period):
        cycles.append(1)
        if len(cycles) == 3:
            done.set()
            raise RuntimeError("publisher's context is invalid")

    previous_hook = threading.excepthook
    threading.excepthook = lambda args: raised.append(args.exc_value)
    try:
        loop = RealtimeLoop(1e-3, cycle, alive=lambda: alive)
        loop.start()
        assert done.wait(10.0)
        loop._thread.join(10.0)
        assert not loop._thread.is_alive()  # the loop ended at the exception
    finally:
        threading.excepthook = previous_hook
    assert len(cycles) == 3
    return raised


def test_an_exception_after_the_context_was_shut_down_ends_the_loop_quietly():
    assert _run_until_raised(alive=False) == []


def test_an_exception_while_the_context_is_up_is_not_hidden():
    raised = _run_until_raised(alive=True)
    assert [type(e) for e in raised] == [RuntimeError]
