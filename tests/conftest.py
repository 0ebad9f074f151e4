"""Root test configuration: hypothesis profiles, and one compile of the SA kernels.

``ci`` (the default) keeps the suite fast on a shared 2-core machine; ``thorough`` is for a
longer local run: ``HYPOTHESIS_PROFILE=thorough python -m pytest``.

With xdist workers, the controller compiles the numba kernels in a background process while
the workers collect: each worker's first SA call then waits on the machine-wide compile lock
(``heuristics.kernel_cache``) and loads the cache, instead of every worker compiling the same
kernels at once on a fresh clone (about 20 s of CPU each).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", deadline=None, max_examples=30, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", deadline=None, max_examples=500, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

WARM = "from heuristics.sa import warm_kernels; warm_kernels()"
_warming: list[subprocess.Popen[bytes]] = []


def pytest_configure(config: pytest.Config) -> None:
    workers = config.getoption("numprocesses", default=None)
    if hasattr(config, "workerinput") or workers in (None, 0):
        return  # a worker, or no workers: the process compiles on its first SA call
    _warming.append(
        subprocess.Popen(
            [sys.executable, "-c", WARM],
            cwd=Path(__file__).resolve().parents[1],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    )


def pytest_unconfigure(config: pytest.Config) -> None:
    for proc in _warming:
        proc.wait()  # let it finish writing the cache
