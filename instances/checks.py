"""Consistency checks of an :class:`~instances.model.Instance`; each failure names its field."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from instances.cells import UNREACHABLE, CellKind
from instances.errors import require

if TYPE_CHECKING:
    from instances.model import Instance


def check_instance(inst: Instance) -> None:
    require(inst.refill_time >= 0, "params.refill_time", "must be >= 0")
    if inst.travel is not None:
        _check_matrix(inst, inst.travel)
    else:
        require(inst.width >= 2 and inst.height >= 2, "width", "grid must be at least 2 x 2")
        _check_cells(inst)
        _check_reachability(inst)
    _check_fleet(inst)
    _check_tasks(inst)


def _check_matrix(inst: Instance, travel: tuple[tuple[int, ...], ...]) -> None:
    """A matrix floor: one square row per station, non-negative times, zero diagonal."""
    n = inst.n_stations
    require(n >= 2, "stations", "a matrix floor needs at least 2 stations")
    require(len(travel) == n, "travel", f"has {len(travel)} rows for {n} stations")
    for a, row in enumerate(travel):
        require(
            len(row) == n, f"travel[{a}]", f"has {len(row)} entries, the matrix must be {n} x {n}"
        )
        for b, v in enumerate(row):
            require(v >= 0, f"travel[{a}][{b}]", f"travel time must be >= 0, got {v}")
            require(
                a != b or v == 0, f"travel[{a}][{b}]", f"a station's own entry must be 0, got {v}"
            )
    require(inst.n_resupply == 0, "resupply", "a matrix floor has no resupply points")
    for i, s in enumerate(inst.stations):
        require(s.id == i, f"stations[{i}].id", f"station ids must be 0..n-1 in order, got {s.id}")
        require(s.type >= 0, f"stations[{i}].type", "must be >= 0")


def _check_cells(inst: Instance) -> None:
    seen: dict[tuple[int, int], str] = {}
    for i, s in enumerate(inst.stations):
        f = f"stations[{i}]"
        require(s.id == i, f"{f}.id", f"station ids must be 0..n-1 in order, got {s.id}")
        require(inst.in_bounds(s.cell), f"{f}.cell", f"{s.cell} is outside the grid")
        require(s.type >= 0, f"{f}.type", "must be >= 0")
        require(s.cell not in seen, f"{f}.cell", f"{s.cell} already holds {seen.get(s.cell)}")
        seen[s.cell] = f
    for c in inst.blocked:
        require(inst.in_bounds(c), "blocked", f"{c} is outside the grid")
        require(c not in seen, "blocked", f"{c} already holds {seen.get(c)}")
    for i, c in enumerate(inst.resupply):
        require(inst.is_free(c), f"resupply[{i}]", f"{c} is not a free cell")


def _check_reachability(inst: Instance) -> None:
    free = np.flatnonzero(inst.cell_kind.ravel() == CellKind.FREE)
    require(len(free) > 0, "layout", "the floor has no free cell")
    first = inst.unflat(int(free[0]))
    cut = free[inst.bfs(first)[free] >= UNREACHABLE]  # vectorised: big maps have 10^4+ cells
    if len(cut):
        require(False, "layout", f"free cell {inst.unflat(int(cut[0]))} cannot reach {first}")
    for i, cells in enumerate(inst.access_cells):
        require(
            len(cells) > 0,
            f"stations[{i}]",
            f"station at {inst.stations[i].cell} is unreachable (no free neighbour)",
        )


def _check_fleet(inst: Instance) -> None:
    require(len(inst.agents) >= 1, "agents", "need at least one AGV")
    for i, a in enumerate(inst.agents):
        f = f"agents[{i}]"
        require(a.id == i, f"{f}.id", f"agent ids must be 0..K-1 in order, got {a.id}")
        if inst.is_matrix:
            require(
                0 <= a.start_station < inst.n_stations,
                f"{f}.start_station",
                f"station {a.start_station} does not exist",
            )
        else:
            require(inst.is_free(a.start), f"{f}.start", f"{a.start} is not a free cell")
        require(a.capacity > 0, f"{f}.capacity", "must be > 0")
        require(0 <= a.stock <= a.capacity, f"{f}.stock", "must be within 0..capacity")


def _check_tasks(inst: Instance) -> None:
    n_st = inst.n_stations
    for i, t in enumerate(inst.tasks):
        f = f"tasks[{i}]"
        require(t.id == i, f"{f}.id", f"task ids must be 0..M-1 in order, got {t.id}")
        require(0 <= t.pickup < n_st, f"{f}.pickup", f"station {t.pickup} does not exist")
        require(0 <= t.delivery < n_st, f"{f}.delivery", f"station {t.delivery} does not exist")
        require(t.pickup != t.delivery, f"{f}.delivery", "must differ from pickup")
        lo = 0 if inst.is_matrix else 1  # a matrix job's first trip may leave unprocessed
        require(t.t_p >= lo, f"{f}.t_p", f"must be >= {lo}")
        require(t.t_final >= 0, f"{f}.t_final", "must be >= 0")
        require(
            t.t_final == 0 or t.downstream is None,
            f"{f}.t_final",
            "only a line's last task can have a final operation",
        )
        for name in ("d_plus", "d_minus", "tau"):
            require(getattr(t, name) >= 0, f"{f}.{name}", "must be >= 0")
        require(t.deadline >= 0, f"{f}.deadline", "must be >= 0")
        require(t.mu >= 1, f"{f}.mu", "must be >= 1")
        cap = min(a.capacity for a in inst.agents)
        require(t.d_plus <= cap, f"{f}.d_plus", f"exceeds the smallest AGV capacity {cap}")
        require(
            inst.n_resupply == 0 or t.d_minus <= cap - t.d_plus,
            f"{f}.d_minus",
            "d_plus + d_minus exceeds capacity: resupply cannot make the task servable",
        )
        if t.upstream is not None:
            u = inst.tasks[t.upstream]
            require(u.downstream == t.id and u.line == t.line, f"{f}.upstream", "broken chain")
            require(
                u.delivery == t.pickup,
                f"{f}.pickup",
                f"must equal upstream task {u.id}'s delivery station {u.delivery}",
            )
    for b_i, b in enumerate(inst.batches):
        require(b.id == b_i, f"batches[{b_i}].id", "batch ids must be 0..B-1 in order")
        require(b.release >= 0, f"batches[{b_i}].release", "must be >= 0")
    if inst.n_resupply == 0:
        _check_no_resupply_needed(inst)


def _check_no_resupply_needed(inst: Instance) -> None:
    """Without resupply points every AGV must carry enough stock for any one task."""
    need = max((t.d_minus for t in inst.tasks), default=0)
    total = sum(t.d_minus for t in inst.tasks)
    require(
        sum(a.stock for a in inst.agents) >= total or need == 0,
        "resupply",
        "no resupply point and the fleet's stock cannot cover the demand",
    )
