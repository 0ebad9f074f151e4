"""The machine-wide compile lock, and a warm-up that reaches every kernel whatever the clock."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

from heuristics import kernels as kn
from heuristics import sa
from heuristics.kernel_cache import compile_lock, lock_path
from instances.generate import config_for, generate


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


@pytest.mark.skipif(not kn.COMPILED, reason="numba is not installed: nothing to compile")
def test_one_specialization_per_kernel_with_and_without_resupply_points() -> None:
    """Read-only is part of numba's argument type: ``inst.dist`` is read-only and the resupply
    detours are writable when there is no resupply point, so these two solves used to compile
    (on a cold cache) every kernel a second time, about 13 s of CPU."""
    params = sa.SAParams(
        iterations=30, time_limit=None, station_orders=False, early_resupply=False
    )  # the array engine's plan space
    for points in (0, 1):
        cfg = config_for(
            "small", seed=1, resupply_points=points, capacity=40, initial_stock=(30, 30)
        )
        inst = generate(cfg)
        assert inst.n_resupply == points
        assert sa.solve_sa(inst, params, np.random.default_rng(0)).stats.search.engine == "array"
    # repair and destroy are reached through move only here (linked, not dispatched)
    assert [len(k.signatures) for k in (kn.evaluate_fcfs, kn.move, kn.anneal)] == [1, 1, 1]
    assert all(len(k.signatures) <= 1 for k in (kn.repair, kn.destroy, kn.refresh))
