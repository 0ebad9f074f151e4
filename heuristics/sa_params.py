"""The parameters of :func:`heuristics.sa.solve_sa`, in a module of their own: checking them
(``agvbench solve --method sa``, the cpsat and milp methods' SA start) imports neither numba
nor the compiled kernels, so a command's wall cap is held from before those imports (issue 24).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from heuristics.lns import SMALL
from instances.errors import InputError
from instances.schema import MAX_TASKS

END_RATIO = 100.0
WALL_CAP = 300.0  # seconds: far above what the default budgets take (docs/results/budgets.md)


Engine = Literal["array", "reference"]


class SAParams(BaseModel):
    """Parameters of :func:`solve_sa`, checked on construction (bad values raise InputError
    naming the field). ``None`` in the effort and plan-space fields means "by the instance":
    :func:`default_effort` and :func:`exact_space`."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    alpha: float = Field(0.995, gt=0, lt=1, description="Cooling factor: T <- alpha * T per level.")
    t0: float | None = Field(
        None,
        gt=0,
        le=1e12,
        description="Initial temperature; None fits it: a random walk of `probes` moves from the "
        "greedy plan, T0 = median(worsening steps) / ln 2 (1 / ln 2 when none worsens); "
        "a tiny_solve() starts at TINY_T0 = 1.5 without the walk.",
    )
    t_end: float | None = Field(
        None,
        gt=0,
        le=1e12,
        description="Final temperature; None: T0 / 100 (919 levels at alpha = 0.995), "
        "T0 / 5 in a tiny_solve() (322 levels).",
    )
    iterations: int | None = Field(
        None, ge=0, le=10**9, description="Iteration cap (None: no cap)."
    )
    time_limit: float | None = Field(
        WALL_CAP,
        gt=0,
        le=10**6,
        description="Wall-clock safety cap in seconds, checked every iteration (None: none); "
        "the iteration budget (temperature schedule, restarts, `iterations`) decides, and a "
        "result the cap cut says stopped_by: wall_clock.",
    )
    destroy_size: int = Field(
        4, ge=1, le=MAX_TASKS, description="At most this many tasks removed per move."
    )
    removal_bias: float = Field(
        1.0,
        ge=0,
        le=100,
        description="A task is removed with probability proportional to mu ** bias.",
    )
    critical_share: float = Field(
        0.5,
        ge=0,
        le=1,
        description="Probability that a move destroys tasks of the AGV that finishes last "
        "(or of the critical path, see critical_destroy).",
    )
    critical_destroy: Literal["agv", "path"] | None = Field(
        None,
        description="What the critical destroy removes from: the AGV that finishes last "
        "(agv, the compiled engine's) or the critical path across AGVs and stations (path, "
        "reference path); None: path in the exact space of a tiny offline solve "
        "(exact_space()), else agv.",
    )
    penalty: float = Field(
        10.0, ge=0, le=1e9, description="Weight of tardiness beyond tau in W (per slot)."
    )
    probes: int = Field(20, ge=1, le=10_000, description="Moves of the random walk that fits T0.")
    station_orders: bool | None = Field(
        None,
        description="Also search each station's processing order (the exact models' space); "
        "None: exact_space().",
    )
    order_share: float = Field(
        0.15, ge=0, lt=1, description="With station_orders: probability of a reorder move."
    )
    optimistic_share: float = Field(
        0.75,
        ge=0,
        le=1,
        description="With station_orders: probability that a repair estimates an inserted "
        "task's ready time as input + t_p instead of FCFS.",
    )
    early_resupply: bool | None = Field(
        None,
        description="Also search resupply visits made before they are needed; None: as "
        "station_orders.",
    )
    resupply_share: float = Field(
        0.1, ge=0, le=1, description="With early_resupply: probability of a resupply toggle."
    )
    confirm_top: int = Field(
        1,
        ge=1,
        le=1000,
        description="Time the c best-estimated insertion positions with the true evaluator "
        "(c > 1: slower, for small instances).",
    )
    small_share: float = Field(
        0.0, ge=0, le=1, description="Probability of one of the whole-plan `small_moves`."
    )
    steps: int | None = Field(
        None, ge=1, le=10**9, description="Moves per temperature level; None: default_effort()."
    )
    small_moves: tuple[str, ...] = Field(
        ("swap", "relocate"), description="Names of the small moves (heuristics.lns.SMALL)."
    )
    restarts: int | None = Field(
        None,
        ge=1,
        le=10_000,
        description="Cooling schedules, each after the first reheated from the best plan; "
        "None: default_effort().",
    )
    exact_polish: bool | None = Field(
        None,
        description="After the search, anneal once more in the exact models' space (station "
        "orders, early resupply; reference path) from the best plan; None: polish_phase() "
        "unless tiny_solve().",
    )
    engine: Engine = Field(
        "array",
        description="array: numpy state and compiled kernels (heuristic space, default "
        "operators); reference: the Python lists of heuristics.lns (any space). Same plans.",
    )

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            err = exc.errors()[0]
            name = ".".join(str(p) for p in err["loc"]) or None
            raise InputError(f"{name} {err['msg']}", field=name) from None
        if self.t0 is not None and self.t_end is not None and self.t_end >= self.t0:
            raise InputError(f"t_end must be below t0 ({self.t_end} >= {self.t0})", field="t_end")
        for name in self.small_moves:
            _need(name in SMALL, "small_moves", f"unknown move {name!r} (one of {sorted(SMALL)})")

    def with_(self, **changes: Any) -> SAParams:
        """A checked copy with ``changes``."""
        return SAParams(**{**self.model_dump(), **changes})


def _need(cond: bool, name: str, msg: str) -> None:
    if not cond:
        raise InputError(f"{name} {msg}", field=name)
