"""The immutable problem data: floor, stations, fleet, batches, lines and tasks.

Cells are ``(x, y)`` with ``x`` the column and ``y`` the row; row 0 is the north edge.
A cell's flat index is ``y * width + x``.

Node indexing used by every distance matrix (see :class:`Instance`):
``0..S-1`` are stations, ``S..S+R-1`` resupply points, ``S+R..S+R+K-1`` AGV start cells.
The distance between two stations is the shortest grid distance between any access cell
of one and any access cell of the other (a station is served from any free 4-neighbour).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from instances.cells import UNREACHABLE, Cell, CellKind
from instances.checks import check_instance
from instances.errors import require
from instances.floorbfs import bfs, neighbour_table


@dataclass(frozen=True, slots=True)
class Station:
    id: int
    type: int
    cell: Cell


@dataclass(frozen=True, slots=True)
class Agent:
    id: int
    start: Cell
    stock: int
    capacity: int
    #: on a matrix floor the station the AGV starts at (its ``start`` cell is unused there)
    start_station: int = -1


@dataclass(frozen=True, slots=True)
class Task:
    """One transport: carry the product of ``pickup`` (after processing ``t_p``) to ``delivery``.

    ``mu`` is the stage within its line (1..omega); ``upstream`` is the task of the same line
    one stage earlier (``None`` for the first stage, whose input is the batch release).
    """

    id: int
    line: int
    batch: int
    mu: int
    pickup: int
    delivery: int
    t_p: int
    d_plus: int
    d_minus: int
    deadline: int
    tau: int
    upstream: int | None
    downstream: int | None
    #: a final operation: processed for this long at ``delivery`` after the task is delivered
    #: (last stage of a line only; 0 = none). It occupies that station like any job, needs
    #: no AGV, and the makespan ends with its completion.
    t_final: int = 0


@dataclass(frozen=True, slots=True)
class Line:
    id: int
    batch: int
    tasks: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class Batch:
    id: int
    release: int
    lines: tuple[int, ...]


@dataclass(frozen=True)
class Instance:
    """A complete, validated problem. Build it with :meth:`create`, which checks everything."""

    name: str
    width: int
    height: int
    blocked: frozenset[Cell]
    stations: tuple[Station, ...]
    resupply: tuple[Cell, ...]
    agents: tuple[Agent, ...]
    batches: tuple[Batch, ...]
    lines: tuple[Line, ...]
    tasks: tuple[Task, ...]
    refill_time: int = 0
    meta: dict[str, object] = field(default_factory=dict, compare=False, hash=False)
    #: a *matrix floor*: ``travel[a][b]`` is the driving time from station a to station b
    #: (possibly asymmetric); ``None`` for a grid floor. A matrix floor has no cells: width,
    #: height and cells are unused, and AGVs start at stations (``Agent.start_station``).
    travel: tuple[tuple[int, ...], ...] | None = None

    # ----------------------------------------------------------------- construction
    @classmethod
    def create(cls, **kwargs: object) -> Instance:
        inst = cls(**kwargs)  # type: ignore[arg-type]
        inst.check()
        return inst

    def check(self) -> None:
        """Raise :class:`InputError` naming the field of the first inconsistency found."""
        check_instance(self)

    # ----------------------------------------------------------------- sizes
    @property
    def n_agents(self) -> int:
        return len(self.agents)

    @property
    def n_tasks(self) -> int:
        return len(self.tasks)

    @property
    def n_stations(self) -> int:
        return len(self.stations)

    @property
    def n_resupply(self) -> int:
        return len(self.resupply)

    @property
    def is_matrix(self) -> bool:
        """True for a matrix floor (explicit travel times, no grid)."""
        return self.travel is not None

    @cached_property
    def has_final(self) -> bool:
        """True if some task has a final operation (``t_final > 0``)."""
        return any(t.t_final > 0 for t in self.tasks)

    @cached_property
    def station_jobs(self) -> tuple[tuple[int, ...], ...]:
        """Per station, the tasks with a job there, in id order: those picked up there
        (processed before the transport) and those delivered there with a final operation.
        A task has at most one job per station (pickup != delivery), so a task id names the
        job in a station order."""
        jobs: list[list[int]] = [[] for _ in self.stations]
        for t in self.tasks:
            if 0 <= t.pickup < len(jobs):
                jobs[t.pickup].append(t.id)
            if t.t_final and 0 <= t.delivery < len(jobs):
                jobs[t.delivery].append(t.id)
        return tuple(tuple(sorted(j)) for j in jobs)

    def require_grid(self, what: str) -> None:
        """Raise :class:`InputError` if this is a matrix floor (``what`` needs cells)."""
        require(not self.is_matrix, "travel", f"{what} needs a grid floor; this is a matrix floor")

    @property
    def omega(self) -> int:
        return max((t.mu for t in self.tasks), default=0)

    def with_agents(self, agents: tuple[Agent, ...]) -> Instance:
        """The same floor and tasks with another fleet (checked)."""
        from dataclasses import replace

        return replace(self, agents=agents).checked()

    def checked(self) -> Instance:
        self.check()
        return self

    # ----------------------------------------------------------------- the grid
    @cached_property
    def cell_kind(self) -> np.ndarray:
        """``(height, width)`` array of :class:`CellKind` values (read-only)."""
        kind = np.zeros((self.height, self.width), dtype=np.int8)
        for x, y in self.blocked:
            kind[y, x] = CellKind.BLOCKED
        for s in self.stations:
            kind[s.cell[1], s.cell[0]] = CellKind.STATION
        kind.setflags(write=False)
        return kind

    def in_bounds(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.width and 0 <= cell[1] < self.height

    def is_free(self, cell: Cell) -> bool:
        return self.in_bounds(cell) and self.cell_kind[cell[1], cell[0]] == CellKind.FREE

    def neighbours(self, cell: Cell) -> list[Cell]:
        x, y = cell
        cand = ((x, y - 1), (x, y + 1), (x + 1, y), (x - 1, y))
        return [c for c in cand if self.is_free(c)]

    def flat(self, cell: Cell) -> int:
        return cell[1] * self.width + cell[0]

    def unflat(self, index: int) -> Cell:
        return (index % self.width, index // self.width)

    @cached_property
    def access_cells(self) -> tuple[tuple[Cell, ...], ...]:
        """Free 4-neighbours of each station, in N, S, E, W order."""
        return tuple(tuple(self.neighbours(s.cell)) for s in self.stations)

    @cached_property
    def _neighbour_table(self) -> tuple[np.ndarray, list[int]]:
        """The free 4-neighbours of every cell (:func:`instances.floorbfs.neighbour_table`)."""
        return neighbour_table(self.cell_kind == CellKind.FREE)

    def _bfs(self, sources: list[int]) -> np.ndarray:
        """Multi-source BFS over free cells: distance of every cell to the nearest source."""
        return bfs(*self._neighbour_table, sources)

    def bfs(self, source: Cell) -> np.ndarray:
        """Shortest 4-connected distances over free cells from ``source`` (flat array)."""
        return self._bfs([self.flat(source)])

    @cached_property
    def _fields(self) -> dict[frozenset[int], np.ndarray]:
        return {}

    def distance_field(self, cells: Iterable[Cell]) -> np.ndarray:
        """Distance from every cell to the nearest of ``cells`` (flat int32, read-only).

        Cached per cell set. Memory is one W*H array per set asked for; the package asks only
        for its few targets (each station's access cells, single access cells, resupply
        points), so it grows with the floor times the stations, never with the floor squared.
        """
        key = frozenset(self.flat(c) for c in cells)
        got = self._fields.get(key)
        if got is None:
            got = self._bfs(sorted(key))
            got.setflags(write=False)
            self._fields[key] = got
        return got

    @cached_property
    def cell_distances(self) -> np.ndarray:
        """All-pairs shortest distances between free cells, ``(W*H, W*H)``; read-only.

        Rows of non-free cells are UNREACHABLE. Memory is (W*H)^2 int32: for small floors
        and brute-force tests only; nothing in the package's own paths uses it (they use
        :meth:`distance_field` from the few targets).
        """
        n = self.width * self.height
        out = np.full((n, n), UNREACHABLE, dtype=np.int32)
        free = (self.cell_kind == CellKind.FREE).ravel().tolist()
        for i in range(n):
            if free[i]:
                out[i] = self._bfs([i])
        out.setflags(write=False)
        return out

    # ----------------------------------------------------------------- node distances
    @cached_property
    def node_cells(self) -> tuple[tuple[Cell, ...], ...]:
        """Cells of each node: a station's access cells, else the single cell."""
        res = tuple((c,) for c in self.resupply)
        starts = tuple((a.start,) for a in self.agents)
        return self.access_cells + res + starts

    def resupply_node(self, r: int) -> int:
        return self.n_stations + r

    def start_node(self, k: int) -> int:
        return self.n_stations + self.n_resupply + k

    @property
    def n_targets(self) -> int:
        """Nodes an AGV travels to (stations, then resupply points); AGV starts come after."""
        return self.n_stations + self.n_resupply

    def node_field(self, node: int) -> np.ndarray:
        """Distance from every cell to node ``node`` (:meth:`distance_field` of its cells)."""
        return self.distance_field(self.node_cells[node])

    def to_nodes(self, field: np.ndarray) -> np.ndarray:
        """``min`` of a distance field over each node's cells (UNREACHABLE for a cell-less node)."""
        idx = self.node_cell_index
        out = field[idx].min(axis=1).astype(np.int64)
        out[[not c for c in self.node_cells]] = UNREACHABLE
        return out

    @cached_property
    def dist(self) -> np.ndarray:
        """Node-to-node shortest distances (min over the nodes' cells); read-only int64.

        Rows of targets come from their cached distance fields; rows of AGV starts from one
        BFS each that is not kept (start-to-start entries are exact but used by nothing).
        On a matrix floor the travel matrix itself, with each AGV start a copy of its station.
        """
        if self.travel is not None:
            return self._matrix_dist(self.travel)
        n_t = self.n_targets
        rows = [self.to_nodes(self.node_field(i)) for i in range(n_t)]
        for cells in self.node_cells[n_t:]:
            rows.append(self.to_nodes(self._bfs([self.flat(cells[0])])))
        out = np.array(rows, dtype=np.int64).reshape(len(rows), len(rows))
        out.setflags(write=False)
        return out

    def _matrix_dist(self, travel: tuple[tuple[int, ...], ...]) -> np.ndarray:
        nodes = list(range(len(travel))) + [a.start_station for a in self.agents]
        out = np.asarray(travel, dtype=np.int64)[np.ix_(nodes, nodes)]
        out.setflags(write=False)
        return out

    @cached_property
    def node_cell_index(self) -> np.ndarray:
        """``(nodes, c)`` flat cell indices of each node, padded by repeating its first cell
        (a node without cells gets cell 0: :meth:`to_nodes` masks it)."""
        cells = self.node_cells
        width = max((len(c) for c in cells), default=1)
        idx = np.array(
            [
                [self.flat(c) for c in cs] + [self.flat(cs[0]) if cs else 0] * (width - len(cs))
                for cs in cells
            ],
            dtype=np.int64,
        ).reshape(len(cells), width)
        idx.setflags(write=False)
        return idx

    @cached_property
    def via_resupply(self) -> tuple[np.ndarray, np.ndarray]:
        """``(cost, point)``: cheapest detour a -> resupply point -> b, and which point.

        ``cost[a, b] = min_u dist[a, u] + refill_time + dist[u, b]`` over resupply nodes u.
        """
        n = self.dist.shape[0]
        if self.n_resupply == 0:
            return np.full((n, n), UNREACHABLE, dtype=np.int64), np.full((n, n), -1, dtype=np.int64)
        r0 = self.n_stations
        d = self.dist
        # legs[a, u, b] = d[a, u] + d[u, b]
        rs = slice(r0, r0 + self.n_resupply)
        legs = d[:, rs][:, :, None] + d[rs, :][None, :, :]
        point = legs.argmin(axis=1)
        cost = legs.min(axis=1) + self.refill_time
        cost.setflags(write=False)
        point.setflags(write=False)
        return cost, point

    # ----------------------------------------------------------------- task arrays
    @cached_property
    def release(self) -> tuple[int, ...]:
        """Release time of each task (its batch's)."""
        rel = {b.id: b.release for b in self.batches}
        return tuple(rel[t.batch] for t in self.tasks)

    @cached_property
    def arrays(self) -> TaskArrays:
        return TaskArrays.of(self)


@dataclass(frozen=True, slots=True)
class TaskArrays:
    """Plain Python lists of per-task fields, for hot loops where list indexing beats numpy."""

    pickup: list[int]
    delivery: list[int]
    t_p: list[int]
    d_plus: list[int]
    d_minus: list[int]
    deadline: list[int]
    tau: list[int]
    mu: list[int]
    release: list[int]
    upstream: list[int]
    downstream: list[int]
    dist: list[list[int]]
    via_cost: list[list[int]]
    via_point: list[list[int]]
    #: ``dist[pickup][delivery]``: the loaded leg of each task
    leg: list[int]
    #: processing of each task's final operation at its delivery station (0: none)
    t_final: list[int]

    @classmethod
    def of(cls, inst: Instance) -> TaskArrays:
        ts = inst.tasks
        cost, point = inst.via_resupply
        return cls(
            pickup=[t.pickup for t in ts],
            delivery=[t.delivery for t in ts],
            t_p=[t.t_p for t in ts],
            d_plus=[t.d_plus for t in ts],
            d_minus=[t.d_minus for t in ts],
            deadline=[t.deadline for t in ts],
            tau=[t.tau for t in ts],
            mu=[t.mu for t in ts],
            release=list(inst.release),
            upstream=[-1 if t.upstream is None else t.upstream for t in ts],
            downstream=[-1 if t.downstream is None else t.downstream for t in ts],
            dist=inst.dist.tolist(),
            via_cost=cost.tolist(),
            via_point=point.tolist(),
            leg=[int(inst.dist[t.pickup, t.delivery]) for t in ts],
            t_final=[t.t_final for t in ts],
        )
