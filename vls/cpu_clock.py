"""Wall time, process CPU time and the hypervisor's steal share over a span of work.

On a shared virtual machine the wall time of a CPU-bound job also depends on how much of the
host the other guests take: Linux counts the time a virtual CPU was ready but not running as
"steal" in ``/proc/stat``. Reporting the three numbers together lets a reader tell a slow run
from a slow machine: the process CPU time does not grow with steal, the wall time does.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

PROC_STAT = Path("/proc/stat")


@dataclass(frozen=True)
class CpuSpan:
    """wall_s: elapsed seconds; cpu_s: CPU seconds of this process (all threads);
    steal_share: stolen / total CPU time of the whole machine over the span, in [0, 1]
    (None where ``/proc/stat`` is not available)."""

    wall_s: float
    cpu_s: float
    steal_share: float | None


def _cpu_ticks() -> tuple[int, int] | None:
    """``(steal, total)`` ticks of the machine's aggregate ``cpu`` line, or None."""
    try:
        fields = PROC_STAT.read_text().splitlines()[0].split()
    except (OSError, IndexError):
        return None
    if fields[0] != "cpu" or len(fields) < 9:
        return None
    ticks = [int(v) for v in fields[1:9]]  # user nice system idle iowait irq softirq steal
    return ticks[7], sum(ticks)


class CpuClock:
    """Started on construction; ``elapsed()`` gives the ``CpuSpan`` since then."""

    def __init__(self) -> None:
        self._wall = time.perf_counter()
        self._cpu = time.process_time()
        self._ticks = _cpu_ticks()

    def elapsed(self) -> CpuSpan:
        steal_share = None
        now = _cpu_ticks()
        if self._ticks is not None and now is not None and now[1] > self._ticks[1]:
            steal_share = (now[0] - self._ticks[0]) / (now[1] - self._ticks[1])
        return CpuSpan(time.perf_counter() - self._wall, time.process_time() - self._cpu, steal_share)
