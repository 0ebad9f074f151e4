"""One compile of the numba kernels per machine, not per process.

Numba caches compiled kernels on disk, but processes that start together on a cold cache (a
sweep's pool workers, pytest-xdist workers) each compile the same kernels at once: about 13 s
of CPU each on the reference machine. :func:`compile_lock` is an exclusive lock on a file
in the temporary directory, named for the kernels' source and the numba version: the first
process compiles and writes the cache while the others wait, then load the cache in under a
second.
"""

from __future__ import annotations

import hashlib
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

try:  # POSIX only; elsewhere each process compiles on its own, as numba does
    import fcntl
except ImportError:  # pragma: no cover - not on the reference platform
    fcntl = None  # type: ignore[assignment]


def lock_path(source: str, version: str) -> Path:
    """The lock file of the kernels in ``source`` compiled by numba ``version``."""
    tag = hashlib.sha256(f"{Path(source).resolve()}|{version}".encode()).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / f"agvbench-kernels-{tag}.lock"


@contextmanager
def compile_lock(source: str, version: str) -> Iterator[None]:
    """Hold the machine-wide compile lock of these kernels (blocks while another holds it)."""
    if fcntl is None:
        yield
        return
    with open(lock_path(source, version), "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
