"""Calibration benchmark: a fixed workload independent of the project's code.

``benchmarks.compare`` divides every benchmark's min-time ratio by this one's, so a machine
that is uniformly slower during one run (load on the other core, a lower clock) does not
read as a regression. The mix (Python loops over lists and dicts, a heap, small numpy
calls) resembles what the suite times.
"""

from __future__ import annotations

import heapq
from typing import Any

import numpy as np


def _workload() -> int:
    rng = np.random.default_rng(0)
    xs = rng.integers(0, 1000, 4000).tolist()
    heap: list[tuple[int, int]] = []
    seen: dict[int, int] = {}
    total = 0
    for i, x in enumerate(xs):
        heapq.heappush(heap, (x, i))
        seen[x] = seen.get(x, 0) + 1
        if len(heap) > 64:
            total += heapq.heappop(heap)[0]
    arr = np.asarray(xs).reshape(40, 100)
    return total + int(arr.sum(axis=1).max()) + len(seen)


def test_calibration(benchmark: Any) -> None:
    assert benchmark(_workload) > 0
