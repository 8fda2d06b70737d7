"""A deadline by which this process ends, with a chosen exit code, whatever holds it up.

A node's teardown calls into the middleware (destroying the participant), which can block for
good: Fast DDS waits without a timeout for its listeners while the other processes of a stack
leave at the same moment. The middleware is called with the interpreter's lock held, so no
Python thread or signal handler could run then. The deadline is therefore a POSIX timer whose
expiry starts a thread of the C library that calls ``_exit(code)`` directly: it needs no
Python, so it fires even then.

Linux with glibc (x86_64 or aarch64: the timer's ``sigval`` argument is passed in the first
integer register, which is where ``_exit`` reads its status).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from typing import NoReturn

_CLOCK_MONOTONIC = 1
_SIGEV_THREAD = 2


class _SigEvent(ctypes.Structure):
    """glibc's ``struct sigevent`` (64 bytes) for SIGEV_THREAD."""

    _fields_ = [("value", ctypes.c_size_t),  # union sigval: sival_int is the exit code
                ("signo", ctypes.c_int),
                ("notify", ctypes.c_int),
                ("function", ctypes.c_void_p),
                ("attributes", ctypes.c_void_p),
                ("_pad", ctypes.c_int * 8)]


class _TimeSpec(ctypes.Structure):
    _fields_ = [("sec", ctypes.c_long), ("nsec", ctypes.c_long)]


class _ITimerSpec(ctypes.Structure):
    _fields_ = [("interval", _TimeSpec), ("value", _TimeSpec)]


def _libc_with_timers() -> ctypes.CDLL:
    """The C library with ``timer_create`` (glibc >= 2.34 has it in libc, older in librt)."""
    libc = ctypes.CDLL(None, use_errno=True)
    if hasattr(libc, "timer_create"):
        return libc
    return ctypes.CDLL(ctypes.util.find_library("rt"), use_errno=True)


_LIBC = _libc_with_timers()
_EXIT = ctypes.cast(ctypes.CDLL(None)._exit, ctypes.c_void_p).value


class ExitDeadline:
    """Ends the process with ``code`` once ``start(seconds)`` has run out, unless cancelled.

    Python's own output buffers are flushed at :meth:`start`; what is printed later may be lost
    if the deadline fires.

    Args:
        code: The exit status the process ends with when the deadline fires (0-255).
    """

    def __init__(self, code: int) -> None:
        if not 0 <= code <= 255:
            raise ValueError(f"an exit code is 0-255, not {code}")
        event = _SigEvent(value=code, notify=_SIGEV_THREAD, function=_EXIT)
        self._timer = ctypes.c_void_p()
        if _LIBC.timer_create(_CLOCK_MONOTONIC, ctypes.byref(event),
                              ctypes.byref(self._timer)) != 0:
            raise OSError(ctypes.get_errno(), "timer_create failed")

    def start(self, seconds: float) -> None:
        """Arm (or re-arm) the deadline ``seconds`` from now (> 0)."""
        if not seconds > 0:
            raise ValueError(f"a deadline is > 0 s, not {seconds}")
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
        sec = int(seconds)
        self._set(_TimeSpec(sec, int((seconds - sec) * 1e9)))

    def cancel(self) -> None:
        """Disarm it (the process goes on)."""
        self._set(_TimeSpec(0, 0))

    def _set(self, value: _TimeSpec) -> None:
        spec = _ITimerSpec(interval=_TimeSpec(0, 0), value=value)
        if _LIBC.timer_settime(self._timer, 0, ctypes.byref(spec), None) != 0:
            raise OSError(ctypes.get_errno(), "timer_settime failed")


def end_process(code: int) -> NoReturn:
    """End the process now with ``code``, Python's output flushed.

    Without the interpreter's exit: that would garbage-collect middleware handles in an order
    nobody chose, the hang :class:`ExitDeadline` guards against.
    """
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()
    os._exit(code)
