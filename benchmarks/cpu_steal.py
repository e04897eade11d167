"""How much of the machine a benchmark really got: the share of CPU time the hypervisor stole.

On a shared virtual machine ``steal`` time is CPU time our processes wanted but
another guest got; a wall-clock benchmark run under heavy steal measures the
host, not the code, so the speed benchmarks print it beside their numbers.
"""

from __future__ import annotations

from pathlib import Path

STAT = Path("/proc/stat")


def cpu_times() -> list[int] | None:
    """(user, nice, system, idle, iowait, irq, softirq, steal) jiffies, or None off Linux."""
    try:
        fields = STAT.read_text().splitlines()[0].split()
    except OSError:
        return None
    return [int(v) for v in fields[1:9]]


class StealMeter:
    """``with StealMeter() as m: ...`` then ``m.share``: stolen / (busy + stolen) over the block."""

    def __enter__(self) -> StealMeter:
        self.start, self.share = cpu_times(), None
        return self

    def __exit__(self, *exc) -> None:
        end = cpu_times()
        if self.start is None or end is None:
            return
        delta = [b - a for a, b in zip(self.start, end)]
        busy = sum(delta[:3]) + sum(delta[5:7])
        steal = delta[7]
        self.share = steal / (busy + steal) if busy + steal else 0.0

    def describe(self) -> str:
        return "steal n/a" if self.share is None else f"CPU steal {100 * self.share:.0f}%"
