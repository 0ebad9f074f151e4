"""benchmarks.kernel_compile: the compile events of a module's functions, nesting included."""

from __future__ import annotations

import numpy as np
from numba import njit

from benchmarks.kernel_compile import compile_events


@njit(cache=False)
def _inner(a: np.ndarray) -> int:
    return int(a.sum())


@njit(cache=False)
def _outer(a: np.ndarray) -> int:
    return _inner(a) + 1


def test_events_name_each_compile_of_the_module_with_its_depth() -> None:
    events = compile_events(lambda: _outer(np.arange(4)), __name__)
    assert [(name, depth) for name, _, depth in events] == [("_inner", 1), ("_outer", 0)]
    assert all(seconds > 0 for _, seconds, _ in events)
    assert compile_events(lambda: _outer(np.arange(4)), __name__) == []  # compiled already


def test_any_module_lists_numbas_own_overloads_by_full_name() -> None:
    @njit(cache=False)
    def fresh(a: np.ndarray) -> float:
        return float(np.sum(a * 2.0))

    names = [name for name, _, _ in compile_events(lambda: fresh(np.ones(3)), None)]
    assert names[-1].endswith("fresh") and names[-1].startswith(__name__)
