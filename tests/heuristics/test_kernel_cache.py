"""The machine-wide compile lock, and a warm-up that reaches every kernel whatever the clock."""

from __future__ import annotations

import threading
from typing import Any

import pytest

from heuristics import kernels as kn
from heuristics import sa
from heuristics.kernel_cache import compile_lock, lock_path


def test_lock_path_names_source_and_version() -> None:
    a = lock_path("/x/kernels.py", "0.60")
    assert a == lock_path("/x/kernels.py", "0.60")
    assert a != lock_path("/x/kernels.py", "0.61") and a != lock_path("/y/kernels.py", "0.60")


def test_a_second_holder_waits_for_the_first(tmp_path: Any) -> None:
    source = str(tmp_path / "kernels.py")
    entered = threading.Event()

    def second() -> None:
        with compile_lock(source, "test"):
            entered.set()

    with compile_lock(source, "test"):
        t = threading.Thread(target=second)
        t.start()
        assert not entered.wait(0.3)  # blocked while the first holds the lock
    t.join(10)
    assert entered.is_set()


@pytest.mark.skipif(not kn.COMPILED, reason="numba is not installed: nothing to compile")
def test_warm_up_reaches_the_loop_kernel_even_when_the_clock_runs_out(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A cold compile used to outlast the warm-up's own time limit, so ``anneal`` was never
    called (and compiled later, inside a caller's limit). Here every clock reading is an
    hour later than the last: the warm-up must still reach it."""
    calls = []
    real_anneal = kn.anneal

    def counting(*args: Any) -> Any:
        calls.append(1)
        return real_anneal(*args)

    clock = [0.0]

    def late() -> float:
        clock[0] += 3600.0
        return clock[0]

    monkeypatch.setattr(kn, "anneal", counting)
    monkeypatch.setattr(sa.time, "perf_counter", late)
    monkeypatch.setattr(sa, "_WARMED", [False])
    sa.warm_kernels()
    assert calls
