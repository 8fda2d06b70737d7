"""Baseline of the realtime benchmark: a bare absolute-deadline 1 kHz loop in its own process.

The loop is the stack's own :class:`RealtimeLoop` with an empty cycle, scheduled as the stack's
realtime nodes are (every thread SCHED_FIFO at the default priority, if the machine allows).

``python -m bench.bare_loop S`` runs it for S seconds and writes the periods (s, float64) to
stdout, so it can run alone or beside a stack (same machine load, none of the stack's
processes).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from pneumatic_joint_bringup.processes import dies_with_parent
from pneumatic_joint_runtime.realtime_loop import RealtimeLoop, make_process_realtime
from pneumatic_joint_runtime.realtime_parameters import realtime_parameters


class BareLoop:
    """The bare loop in a process of its own, started now; :meth:`periods` waits for it."""

    def __init__(self, seconds: float) -> None:
        self._proc = subprocess.Popen([sys.executable, "-m", "bench.bare_loop", str(seconds)],
                                      stdout=subprocess.PIPE, preexec_fn=dies_with_parent(),
                                      cwd=Path(__file__).resolve().parents[1])

    def periods(self) -> np.ndarray:
        out, _ = self._proc.communicate(timeout=120)
        return np.frombuffer(out, dtype=np.float64)


def _main(seconds: float) -> np.ndarray:
    # What the realtime nodes do; said on stderr (the periods go to stdout): a refusal is fine.
    priority = realtime_parameters()["realtime_priority"].default
    print(f"bare loop: {make_process_realtime(priority)}", file=sys.stderr)
    loop = RealtimeLoop(1e-3, lambda now, period: None)
    loop.start()
    time.sleep(seconds)
    loop.stop()
    return loop.recorder.periods()


if __name__ == "__main__":
    sys.stdout.buffer.write(_main(float(sys.argv[1])).tobytes())
