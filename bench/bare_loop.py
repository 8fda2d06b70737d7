"""The baseline of the realtime benchmark: a bare absolute-deadline 1 kHz loop (the stack's own
:class:`RealtimeLoop` with an empty cycle).

``python -m bench.bare_loop S`` runs it for S seconds in a process of its own and writes the
periods (s, float64) to stdout, so it can run beside a stack (same machine load, none of the
stack's processes).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from pneumatic_joint_sim.realtime_loop import DEFAULT_PRIORITY, RealtimeLoop


def bare_loop_periods(seconds: float) -> np.ndarray:
    loop = RealtimeLoop(1e-3, lambda now, period: None, priority=DEFAULT_PRIORITY)
    loop.start()
    time.sleep(seconds)
    loop.stop()
    return loop.recorder.periods()


class BesideLoop:
    """:func:`bare_loop_periods` in a process of its own, started now; :meth:`periods` waits."""

    def __init__(self, seconds: float) -> None:
        self._proc = subprocess.Popen([sys.executable, "-m", "bench.bare_loop", str(seconds)],
                                      stdout=subprocess.PIPE,
                                      cwd=Path(__file__).resolve().parents[1])

    def periods(self) -> np.ndarray:
        out, _ = self._proc.communicate(timeout=120)
        return np.frombuffer(out, dtype=np.float64)


if __name__ == "__main__":
    sys.stdout.buffer.write(bare_loop_periods(float(sys.argv[1])).tobytes())
