"""The SA-on-the-floor summary: paired differences, counts and the 95% t interval."""

from __future__ import annotations

from bench.report.sa_floor import summary
from tests.bench.conftest import md_rows


def test_summary_counts_and_interval() -> None:
    rows: list[dict[str, float]] = [
        {
            "agents": 5,
            "seed": s,
            "greedy_makespan": 100,
            "sa_makespan": sa,
            "greedy_s": 1.0,
            "sa_s": 1.5,
        }
        for s, sa in enumerate([90, 100, 110, 95])
    ]
    last = md_rows(summary(rows))[-1]
    # diffs -10, 0, +10, -5: mean -1.25, sd 8.539, t(0.975, 3) = 3.182 -> half 13.59
    assert last == ["5", "4", "2 / 1 / 1", "-1.25%", "[-14.84%, +12.34%]", "-2.50%", "1.50"]
