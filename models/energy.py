"""Fleet energy in time windows: is the fleet's travel what the relaxation bound misses?

Issue 10 leaves the paper instances with K = 10 at the relaxation bound of
:mod:`models.relax` (252-271) while the best plans are 274-286 and have a quarter of the
fleet's time idle. The relaxation keeps the stations and the lines exactly but charges the
fleet only each task's loaded leg plus its least in-leg. A natural strengthening is an energy
cut over a time window ``[a, b]``: the tasks that depart their pickup at or after ``a`` and
are delivered by ``b`` must be carried inside the window, by at most K AGVs, so their routes'
least travel is at most ``K * (b - a)``. This module computes that least travel and checks
whether a schedule breaks any such cut. If the relaxation's optimal schedule breaks none, the
cuts (for those windows) cannot raise the relaxation's bound: the schedule stays feasible.

**The window LP** (``WindowLp``): the route LP of :mod:`models.routes` (states ``D(v, q)``,
``P(p, q)``, ``U(u)``, stock kept exactly) with K units entering anywhere at no cost (at any
``D`` or ``P`` state, or through a first task picked up right after a resupply with the
stock that leaves, costing its loaded leg only), the tasks of ``A`` covered, the others
optional. **Validity**: one AGV's tasks in ``A`` are consecutive in its sequence (a task
between two of them departs after the first departs and is delivered before the last is), so
the AGV's part of the route from the first one's departure to the last one's delivery lies in
``[a, b]``; it maps to one unit of flow costing that part's travel (its first empty leg and
resupply visit happen before the departure and are not charged). Hence
``LP(A) <= travel inside the window <= K * (b - a)``.
``tests/models/test_energy.py`` checks ``LP(A)`` against the travel of that part of random and
SA/LNS plans.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import highspy
import numpy as np

from instances.model import Instance
from models import routes
from models.highs_threads import use_threads

THREADS = 1  # one window LP at a time; HiGHS needs the count stated (models.highs_threads)


@dataclass(frozen=True)
class Window:
    """The window with the largest ``LP / K - (b - a)`` (``excess > 0``: the cut is broken)."""

    excess: float
    start: int
    end: int
    tasks: int
    travel: float  # the LP: least travel of the window's tasks
    windows: int  # how many windows were checked
    complete: bool  # False if the time ran out first


class WindowLp:
    """The window LP of the module docstring for one instance (built once, solved per set)."""

    def __init__(self, inst: Instance) -> None:
        core = routes.build_core(inst)
        if core is None:
            raise ValueError(f"{inst.name}: the route LP is too large for window checks")
        a, lp = inst.arrays, core.lp
        rows = lp.rows
        self.k = inst.n_agents
        self.core = core
        states = [i for key, i in rows.ids.items() if key[0] in ("D", "P", "J")]
        src = rows("src")
        lp.add(np.zeros(len(states)), [(np.full(len(states), src), 1.0), (np.array(states), -1.0)])
        cap = max(ag.capacity for ag in inst.agents)
        reps = [int(np.flatnonzero(core.kind == i)[0]) for i in range(len(core.cover))]
        fit = [i for i, j in enumerate(reps) if cap - a.d_plus[j] - a.d_minus[j] >= 0]
        if inst.n_resupply > 0 and fit:  # a first task right after a resupply: loaded leg only
            ends = [
                rows("D", a.delivery[reps[i]], cap - a.d_plus[reps[i]] - a.d_minus[reps[i]])
                for i in fit
            ]
            dd = [float(inst.dist[a.pickup[reps[i]], a.delivery[reps[i]]]) for i in fit]
            lp.add(
                np.array(dd),
                [(np.full(len(fit), src), 1.0), (np.array(ends), -1.0), (core.cover[fit], 1.0)],
            )
        lp.add(np.zeros(len(core.cover)), [(core.cover, -1.0)])  # tasks beyond A: optional
        b_eq = np.zeros(len(rows.ids))
        b_eq[src] = float(self.k)
        b_eq[rows("sink")] = -float(self.k)
        # one HiGHS model, re-solved from the last basis with new cover counts (why: a check
        # solves hundreds of windows; a fresh solve each would cost 10-50x as much)
        self.h = _highs(routes.matrix(lp).tocsc(), np.concatenate(lp.cost), b_eq)

    def travel(self, tasks: Iterable[int], time_s: float = 10.0) -> float | None:
        """The least travel of the fleet that serves ``tasks`` (None: not solved in time)."""
        cover = self.core.cover
        counts = np.bincount(
            self.core.kind[np.fromiter(tasks, dtype=np.int64)], minlength=len(cover)
        ).astype(np.float64)
        rows = cover.astype(np.int32)
        self.h.changeRowsBounds(len(cover), rows, counts, counts)  # type: ignore[attr-defined]
        self.h.setOptionValue("time_limit", max(0.05, time_s))
        use_threads(THREADS)
        self.h.run()
        if self.h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        return float(self.h.getInfo().objective_function_value)


@contextmanager
def _quiet() -> Iterator[None]:
    """Silence file descriptor 1 (HiGHS prints its banner when a model object is made, before
    any option can turn it off; it would land in the middle of a table on stdout)."""
    sys.stdout.flush()
    saved, null = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def _highs(a: Any, cost: np.ndarray, b: np.ndarray) -> highspy.Highs:
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = a.shape[1], a.shape[0]
    lp.col_cost_ = cost
    lp.col_lower_ = np.zeros(a.shape[1])
    lp.col_upper_ = np.full(a.shape[1], highspy.kHighsInf)
    lp.row_lower_, lp.row_upper_ = b, b
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = a.indptr
    lp.a_matrix_.index_ = a.indices
    lp.a_matrix_.value_ = a.data
    with _quiet():
        h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", THREADS)
    h.passModel(lp)
    return h


def window_excess(
    inst: Instance, delivered: list[int], step: int = 10, time_s: float = 120.0
) -> Window | None:
    """The most broken window cut of the schedule with delivery times ``delivered`` (every
    task's departure is ``delivered - dd``), over windows ``[a, b]`` with ``a`` and ``b`` on a
    grid of ``step`` slots up to the makespan; None if no window holds a task."""
    t0 = time.perf_counter()
    lp = WindowLp(inst)
    a = inst.arrays
    deliv = np.asarray(delivered, dtype=np.int64)
    dep = deliv - inst.dist[np.asarray(a.pickup), np.asarray(a.delivery)]
    top = int(deliv.max())
    seen: dict[bytes, float | None] = {}
    best: Window | None = None
    checked, complete = 0, True
    for lo in range(0, top, step):
        for hi in [*range(lo + step, top, step), top]:
            inside = np.flatnonzero((dep >= lo) & (deliv <= hi))
            if len(inside) == 0:
                continue
            left = time_s - (time.perf_counter() - t0)
            if left <= 0:
                complete = False
                break
            key = np.bincount(lp.core.kind[inside], minlength=len(lp.core.cover)).tobytes()
            if key not in seen:
                seen[key] = lp.travel(inside.tolist(), left)
            value = seen[key]
            checked += 1
            if value is None:
                continue
            excess = value / lp.k - (hi - lo)
            if best is None or excess > best.excess:
                best = Window(excess, lo, hi, len(inside), value, 0, True)
    if best is None:
        return None
    return Window(best.excess, best.start, best.end, best.tasks, best.travel, checked, complete)
