"""HiGHS's one thread pool per process, shared by every HiGHS user of the project.

HiGHS starts a global scheduler with the thread count of the first model it runs, and then
refuses (status unknown, no solve) a model whose ``threads`` option differs: a MILP asking
for 1 thread after the window-energy LP had started the pool with the default count came back
unsolved. Every user sets its thread count explicitly and calls :func:`use_threads` first.
"""

from __future__ import annotations

import highspy

_POOL: list[int] = []  # the thread count the pool was last started with by us


def use_threads(threads: int) -> None:
    """Restart the pool unless we started it with ``threads`` (also when we never did:
    someone else may have, with another count)."""
    if [threads] != _POOL:
        highspy.Highs.resetGlobalScheduler(True)
    _POOL[:] = [threads]
