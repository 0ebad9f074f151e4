"""The versions a result depends on: agvbench's code version and those of Python and the
solver and numeric packages, recorded with every stored run and reference entry and printed
by ``agvbench version --json``. Read from the installed packages' metadata: nothing is
imported, so it costs milliseconds."""

from __future__ import annotations

import functools
import platform
from importlib.metadata import PackageNotFoundError, version

from bench.experiments.keys import code_version

# label -> distribution; "highs" is HiGHS through highspy (the MILP); scipy bundles its own
# HiGHS for the route-length and time-indexed LPs, so its version is recorded as well
PACKAGES = {
    "ortools": "ortools",
    "highs": "highspy",
    "pyomo": "pyomo",
    "numpy": "numpy",
    "scipy": "scipy",
    "numba": "numba",
    "pandas": "pandas",
    "pettingzoo": "pettingzoo",
}


def _dist(name: str) -> str | None:
    try:
        return version(name)
    except PackageNotFoundError:
        return None  # an optional package that is not installed


@functools.cache
def versions() -> dict[str, str | None]:
    """``{"agvbench": code version, "python": ..., <package>: version or None}``."""
    out: dict[str, str | None] = {"agvbench": code_version(), "python": platform.python_version()}
    out.update({label: _dist(dist) for label, dist in PACKAGES.items()})
    return out
