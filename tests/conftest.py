"""Root test configuration: hypothesis profiles, and one compile of the SA kernels.

``ci`` (the default) keeps the suite fast on a shared 2-core machine; ``thorough`` is for a
longer local run: ``HYPOTHESIS_PROFILE=thorough python -m pytest``.

With xdist workers, the controller compiles the numba kernels in a background process while
the workers collect: each worker's first SA call then waits on the machine-wide compile lock
(``heuristics.kernel_cache``) and loads the cache, instead of every worker compiling the same
kernels at once on a fresh clone (about 13 s of CPU each). Meanwhile the workers run the
tests that do not reach the kernels: those modules are collected first (below).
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

# the kernels, and the two draw helpers that only test_kernels calls from Python (the kernels
# inline them): compiled once here rather than by each worker at once on a fresh clone
WARM = (
    "from heuristics.sa import warm_kernels; warm_kernels(); import numpy as np; "
    "from heuristics import kernels as kn; rng = np.random.default_rng(0); "
    "kn.permutation(rng, 3); kn.integer(rng, 1, 3)"
)

# Test modules that call the SA/LNS kernels (solve_sa, or a sweep or CLI command running it);
# measured: 74 of 1,125 default tests, 45 of 110 s of test CPU. xdist hands each worker a
# contiguous share of the collection order, and on a cold cache a kernel test waits until
# the warm-up has compiled (~21 s of CPU then, 13 s now): with these modules first in the
# file order, a worker waited up to 20 s idle on a clean clone. Collected last, both workers
# spend the compile on the other ~65 s of tests. Ordering only: a module missing here waits.
KERNEL_MODULES = frozenset(
    {
        "test_bounds",
        "test_bounds_route",
        "test_bounds_time",
        "test_energy",
        "test_hybrid",
        "test_kernels",
        "test_kernel_cache",
        "test_sa",
        "test_assigners",
        "test_cli_fuzz",
        "test_cli_solve",
        "test_examples",
        "test_golden",
        "test_golden_episodes",
        "test_sweeps",
        "test_runner",
        "test_episode",
        "test_channel_integration",
    }
)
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


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    # a stable sort: file order kept within each group, a module's tests stay together
    items.sort(key=lambda item: item.path.stem in KERNEL_MODULES)


def pytest_unconfigure(config: pytest.Config) -> None:
    for proc in _warming:
        proc.wait()  # let it finish writing the cache
