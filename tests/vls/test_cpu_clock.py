"""CpuClock: wall and process CPU time, and the steal share read from /proc/stat."""

import pytest

from vls import cpu_clock
from vls.cpu_clock import CpuClock


def write_stat(path, user, idle, steal):
    # cpu user nice system idle iowait irq softirq steal guest guest_nice
    path.write_text(f"cpu  {user} 0 0 {idle} 0 0 0 {steal} 0 0\ncpu0 1 2 3 4 5 6 7 8 9 10\n")


def test_steal_share_is_the_stolen_part_of_all_ticks_in_the_span(tmp_path, monkeypatch):
    stat = tmp_path / "stat"
    monkeypatch.setattr(cpu_clock, "PROC_STAT", stat)
    write_stat(stat, user=100, idle=50, steal=10)
    clock = CpuClock()
    write_stat(stat, user=160, idle=60, steal=40)  # +60 user, +10 idle, +30 steal = 100 ticks
    assert clock.elapsed().steal_share == pytest.approx(0.30)


def test_no_proc_stat_gives_no_steal_share_but_still_times(tmp_path, monkeypatch):
    monkeypatch.setattr(cpu_clock, "PROC_STAT", tmp_path / "missing")
    clock = CpuClock()
    sum(i * i for i in range(200_000))
    span = clock.elapsed()
    assert span.steal_share is None
    assert span.cpu_s > 0 and span.wall_s > 0
