"""What the machine did meanwhile: shares of all CPUs' time from /proc/stat.

On this shared VM a benchmark competes with other people's processes (``busy``) and with the
host, which takes the virtual CPUs away now and then (``steal``): a loop that waits for its
deadline cannot be on time while its CPU is stolen, whatever its priority in the guest.
"""

from __future__ import annotations

import os

_FIELDS = ("user", "nice", "system", "idle", "iowait", "irq", "softirq", "steal")


def _ticks() -> dict[str, int]:
    with open("/proc/stat") as stat:
        values = stat.readline().split()[1:1 + len(_FIELDS)]
    return dict(zip(_FIELDS, map(int, values), strict=True))


class CpuShares:
    """Started on creation; :meth:`read` gives the shares since then (fractions of all CPUs)."""

    def __init__(self) -> None:
        self._start = _ticks()

    def read(self) -> dict[str, float]:
        now = _ticks()
        delta = {k: now[k] - self._start[k] for k in _FIELDS}
        total = max(1, sum(delta.values()))
        idle = delta["idle"] + delta["iowait"]
        return {"busy": round(1.0 - (idle + delta["steal"]) / total, 3),
                "steal": round(delta["steal"] / total, 3), "idle": round(idle / total, 3),
                "load_avg_1min": round(os.getloadavg()[0], 2)}
