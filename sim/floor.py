"""The slotted floor: a flat 4-connected grid and the physics of one slot (DESIGN section 6).

In each slot every AGV moves to a 4-neighbour free cell or stays. Cells hold several AGVs.

- **Collision**: two or more AGVs *enter* the same cell in the same slot, or two AGVs swap
  cells across one edge. Those moves fail (the AGVs stay) and the AGVs are frozen for
  ``collision_delay + U{0..collision_jitter}`` further slots (the jitter, drawn from the
  episode's seeded generator, breaks the livelock of two deterministic AGVs that would
  otherwise retry the same move in the same slot forever). One event per contested cell
  and one per swapped edge.
- **Congestion**: when an AGV enters a cell that then holds ``kappa_star`` or more AGVs,
  every AGV in that cell is stuck for ``congestion_delay`` slots (one event per cell and
  slot). Triggering on entry, not on occupancy, lets a stuck crowd disperse afterwards.

**Strict physics** (``physics="strict"``, the MAPF literature's rules): a cell holds at most
one AGV, two AGVs never swap along an edge, moves are unit 4-grid moves. Following (entering
a cell its occupant leaves in the same slot) and rotations of three or more AGVs are legal,
as in the standard vertex + swap conflict definition. The floor does not arbitrate: a joint
move with a conflict is a *planner fault*. It is counted (``StepOutcome.conflicts``: one per
cell claimed by two or more AGVs, a staying one included, and one per swapped edge), the
faulty moves are cancelled together with every move that then runs into a cancelled AGV,
and the cancelled AGVs are frozen as after a collision. Congestion cannot arise (one AGV
per cell).

Actions are coded ``STAY, N, S, E, W = 0..4``; row 0 is north, so N is ``-width``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from instances.floorbfs import UNREACHABLE, bfs, neighbour_table
from instances.model import CellKind, Instance
from sim.config import Physics

STAY, NORTH, SOUTH, EAST, WEST = 0, 1, 2, 3, 4
UNREACH = 1 << 30


class Grid:
    """Free cells of a W x H floor with flat indices ``y * W + x`` and cached distance fields."""

    def __init__(self, width: int, height: int, free: list[bool]) -> None:
        if len(free) != width * height:
            raise ValueError("free mask must have width * height entries")
        self.width, self.height, self.n = width, height, width * height
        self.free = list(free)
        self.xs = [v % width for v in range(self.n)]
        self.ys = [v // width for v in range(self.n)]
        # numpy builds the neighbour table (a Python loop over a 1024 x 1024 floor: minutes)
        mask = np.asarray(self.free, dtype=bool)
        table, self._flat_nbrs = neighbour_table(mask.reshape(height, width), from_free_only=True)
        self._table = table
        rows = table.tolist()
        full: list[bool] = np.all(table >= 0, axis=1).tolist()
        self.nbrs: list[tuple[int, ...]] = [
            tuple(r) if f else tuple(c for c in r if c >= 0)
            for r, f in zip(rows, full, strict=True)
        ]
        # successors of a space-time state: the moves, then the wait
        self.succ: list[tuple[int, ...]] = [(*nb, v) for v, nb in enumerate(self.nbrs)]
        self._fields: dict[frozenset[int], list[int]] = {}
        self._manhattan: dict[frozenset[int], list[int]] = {}
        self._within: dict[int, CellsWithin] = {}

    @classmethod
    def of(cls, inst: Instance) -> Grid:
        inst.require_grid("the floor simulator")  # a matrix floor has no cells to drive on
        return cls(inst.width, inst.height, (inst.cell_kind.ravel() == CellKind.FREE).tolist())

    def action(self, src: int, dst: int) -> int:
        """Action code of the move ``src -> dst`` (STAY if equal)."""
        d = dst - src
        if d == 0:
            return STAY
        if d == -self.width:
            return NORTH
        if d == self.width:
            return SOUTH
        return EAST if d == 1 else WEST

    def apply(self, src: int, action: int) -> int:
        """Cell reached by ``action`` from ``src`` if it is a free neighbour, else ``src``."""
        if action == STAY:
            return src
        dst = src + (0, -self.width, self.width, 1, -1)[action]
        return dst if dst in self.nbrs[src] else src

    def distance_field(self, goals: frozenset[int]) -> list[int]:
        """Shortest distance from every cell to the nearest goal cell (multi-source BFS; cached)."""
        got = self._fields.get(goals)
        if got is not None:
            return got
        dist = bfs(self._table, self._flat_nbrs, sorted(goals)).astype(np.int64)
        dist[dist >= UNREACHABLE] = UNREACH
        out: list[int] = dist.tolist()
        self._fields[goals] = out
        return out

    def manhattan_field(self, goals: frozenset[int]) -> list[int]:
        """Manhattan distance from every cell to the nearest goal cell (cached)."""
        got = self._manhattan.get(goals)
        if got is not None:
            return got
        xs, ys = np.array(self.xs), np.array(self.ys)
        best = np.full(self.n, UNREACH, dtype=np.int64)
        for g in goals:
            best = np.minimum(best, np.abs(xs - self.xs[g]) + np.abs(ys - self.ys[g]))
        out: list[int] = best.tolist()
        self._manhattan[goals] = out
        return out

    def within(self, r: int) -> CellsWithin:
        """For each cell, the free cells within Manhattan distance ``r`` (cached per r; each
        cell's tuple is made when first asked for: a 1024 x 1024 floor has 10^6 of them)."""
        got = self._within.get(r)
        if got is None:
            got = self._within[r] = CellsWithin(self, r)
        return got


class CellsWithin:
    """``within[v]``: the free cells within Manhattan distance ``r`` of cell ``v``, in
    row-major order (made on first use, then kept)."""

    def __init__(self, grid: Grid, r: int) -> None:
        self.grid, self.r = grid, r
        self._cells: dict[int, tuple[int, ...]] = {}

    def __len__(self) -> int:
        return self.grid.n

    def __getitem__(self, v: int) -> tuple[int, ...]:
        got = self._cells.get(v)
        if got is None:
            g, r = self.grid, self.r
            w, h, free = g.width, g.height, g.free
            x, y = v % w, v // w
            got = self._cells[v] = tuple(
                yy * w + xx
                for yy in range(max(0, y - r), min(h, y + r + 1))
                for xx in range(max(0, x - r), min(w, x + r + 1))
                if abs(xx - x) + abs(yy - y) <= r and free[yy * w + xx]
            )
        return got


def illegal_move(
    grid: Grid, pos: list[int], desired: list[int], frozen: list[int] | None = None
) -> str | None:
    """The first request of ``desired`` that :meth:`Floor.step` refuses (a cell that is
    neither the AGV's own nor a free 4-neighbour of it; a frozen AGV's is ignored), else
    None: a plugin's moves are checked before the step (bench.compose, bench.mapd)."""
    nbrs = grid.nbrs
    for k, (p, d) in enumerate(zip(pos, desired, strict=False)):
        if (frozen is None or frozen[k] == 0) and d != p and d not in nbrs[p]:
            return f"AGV {k}: illegal move {p} -> {d}"
    return None


@dataclass(slots=True)
class StepOutcome:
    """What happened in one slot."""

    collisions: int = 0
    congestion_events: int = 0
    collided: list[int] = field(default_factory=list)
    congested: list[int] = field(default_factory=list)
    contested_cells: list[int] = field(default_factory=list)
    congested_cells: list[int] = field(default_factory=list)
    conflicts: int = 0  # strict physics: planner faults (vertex and swap conflicts)


class Floor:
    """Positions, last actions and freeze counters of the fleet; :meth:`step` is one slot."""

    def __init__(
        self,
        grid: Grid,
        starts: list[int],
        collision_delay: int,
        congestion_delay: int,
        kappa_star: int,
        rng: np.random.Generator,
        collision_jitter: int = 0,
        physics: Physics = "paper",
    ) -> None:
        for s in starts:
            if not grid.free[s]:
                raise ValueError(f"start cell {s} is not free")
        if physics == "strict" and len(set(starts)) < len(starts):
            raise ValueError("strict physics: two AGVs start in one cell")
        self.grid = grid
        self.pos = list(starts)
        self.last_action = [STAY] * len(starts)
        self.frozen = [0] * len(starts)
        self.count = [0] * grid.n
        for s in starts:
            self.count[s] += 1
        self.collision_delay = collision_delay
        self.congestion_delay = congestion_delay
        self.kappa_star = kappa_star
        self.rng = rng
        self.collision_jitter = collision_jitter
        self.strict = physics == "strict"

    @property
    def n_agents(self) -> int:
        return len(self.pos)

    def step(self, desired: list[int]) -> StepOutcome:
        """Advance one slot. ``desired[k]`` is AGV k's own cell or a free 4-neighbour of it.

        Frozen AGVs stay whatever they asked. Raises ``ValueError`` on an illegal move (a
        policy bug, never the physics).
        """
        pos, frozen, nbrs = self.pos, self.frozen, self.grid.nbrs
        out = StepOutcome()
        movers: dict[int, int] = {}
        for k, d in enumerate(desired):
            p = pos[k]
            if frozen[k] > 0:
                frozen[k] -= 1
                continue
            if d != p:
                if d not in nbrs[p]:
                    raise ValueError(f"AGV {k}: illegal move {p} -> {d}")
                movers[k] = d
        failed = self._strict_faults(movers, out) if self.strict else self._conflicts(movers, out)
        count, actions = self.count, self.last_action
        entered: set[int] = set()
        for k in range(len(pos)):
            dst = movers.get(k)
            if dst is None or k in failed:
                actions[k] = STAY
                continue
            src = pos[k]
            actions[k] = self.grid.action(src, dst)
            count[src] -= 1
            count[dst] += 1
            pos[k] = dst
            entered.add(dst)
        if failed:
            jit = self.collision_jitter
            extra = self.rng.integers(0, jit + 1, size=len(failed)).tolist() if jit else None
            for i, k in enumerate(sorted(failed)):
                frozen[k] = max(frozen[k], self.collision_delay + (extra[i] if extra else 0))
        out.collided = sorted(failed)
        for c in () if self.strict else sorted(entered):
            if count[c] >= self.kappa_star:
                out.congestion_events += 1
                out.congested_cells.append(c)
                for k in range(len(pos)):
                    if pos[k] == c:
                        frozen[k] = max(frozen[k], self.congestion_delay)
                        out.congested.append(k)
        return out

    def illegal_move(self, desired: list[int]) -> str | None:
        """Why :meth:`step` would refuse ``desired`` (:func:`illegal_move`), else None."""
        return illegal_move(self.grid, self.pos, desired, self.frozen)

    def _conflicts(self, movers: dict[int, int], out: StepOutcome) -> set[int]:
        """AGVs whose move fails: shared targets and edge swaps (counted into ``out``)."""
        pos = self.pos
        by_target: dict[int, list[int]] = {}
        edges: dict[tuple[int, int], int] = {}
        for k, d in movers.items():
            by_target.setdefault(d, []).append(k)
            edges[(pos[k], d)] = k
        failed: set[int] = set()
        for cell, ks in by_target.items():
            if len(ks) > 1:
                out.collisions += 1
                out.contested_cells.append(cell)
                failed.update(ks)
        for (src, dst), k in edges.items():
            j = edges.get((dst, src))
            if j is not None and k < j:
                out.collisions += 1
                out.contested_cells.append(dst)
                failed.add(k)
                failed.add(j)
        return failed

    def _strict_faults(self, movers: dict[int, int], out: StepOutcome) -> set[int]:
        """Strict physics: count the joint move's conflicts, then cancel until none is left.

        Only the requested joint move is counted (``out.conflicts``, ``out.contested_cells``);
        the rounds after it cancel the moves blocked by an AGV that had to stay.
        """
        failed: set[int] = set()
        first = True
        while True:
            bad = self._strict_round(movers, failed, out if first else None)
            first = False
            if not bad:
                return failed
            failed |= bad

    def _strict_round(
        self, movers: dict[int, int], failed: set[int], out: StepOutcome | None
    ) -> set[int]:
        """Movers (not yet failed) in a vertex or swap conflict of the current joint move."""
        pos = self.pos
        live = {k: d for k, d in movers.items() if k not in failed}
        claims: dict[int, list[int]] = {}
        for k, p in enumerate(pos):
            claims.setdefault(live.get(k, p), []).append(k)
        bad: set[int] = set()
        for cell, ks in claims.items():
            if len(ks) > 1:
                bad.update(k for k in ks if k in live)
                if out is not None:
                    out.conflicts += 1
                    out.contested_cells.append(cell)
        at = {p: k for k, p in enumerate(pos)}
        for k, d in live.items():
            j = at.get(d)
            if j is not None and k < j and live.get(j) == pos[k]:
                bad.update((k, j))
                if out is not None:
                    out.conflicts += 1
                    out.contested_cells.append(d)
        return bad
