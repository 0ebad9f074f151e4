"""Parameters shared by the exact models (CP-SAT and MILP): a validated, frozen config."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from instances.errors import InputError
from instances.plan import Plan

# the default deterministic budget of a call (CP-SAT deterministic seconds) and the default
# wall-clock cap: the cap is far above what the budget takes on the 2-core reference machine,
# also beside 8 CPU-bound processes (docs/results/budgets.md: medium-s0-k2-m24 with the SA
# start takes about 115 s of CPU; 600 s cut it at load 25, 120 s at load 13), so by default
# the budget decides and the cap only ends a hang
WORK = 10.0
WALL_CAP = 3600.0


class ExactParams(BaseModel):
    """How to run an exact model. Bad values raise :class:`InputError` naming the field."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)

    work: float = Field(
        WORK,
        gt=0,
        le=1e7,
        allow_inf_nan=False,
        description="Deterministic budget of the whole call, in CP-SAT deterministic seconds "
        "(a weighted operation count, about a second of one core; docs/model.md, "
        '"Budgets"): it decides the result, on any machine load.',
    )
    time_limit: float = Field(
        WALL_CAP,
        gt=0,
        le=10**6,
        allow_inf_nan=False,
        description="Wall-clock safety cap in seconds for the whole call (preparation, "
        "bounds, model building, search); a result it cut says stopped_by: wall_clock.",
    )
    threads: int = Field(
        1, ge=1, le=256, strict=True, description="Solver threads (CP-SAT workers)."
    )
    log: bool = Field(False, strict=True, description="Stream the solver's log to stdout.")
    warm_start: Plan | None = Field(
        None,
        description="A plan whose evaluated schedule seeds the search (CP-SAT hints, HiGHS "
        "MIP start) and whose makespan caps the horizon when it is feasible.",
    )
    relax_share: float = Field(
        0.25,
        ge=0,
        lt=1,
        description="Share of the work left after preparation that CP-SAT may spend on the "
        "relaxation bound and its cover plan (models.relax, models.cover); 0 skips them.",
    )
    time_share: float = Field(
        0.7,
        ge=0,
        lt=1,
        description="Share of the work left after the relaxation that CP-SAT may spend on the "
        "time-indexed bound (models.timeidx; fleets of at most 2 AGVs); 0 skips it.",
    )

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as e:
            err = e.errors()[0]
            field = ".".join(str(x) for x in err["loc"]) or None
            raise InputError(f"{err['msg']}, got {err.get('input')!r}", field=field) from None


def budgeted(work: float, **kw: Any) -> ExactParams:
    """Parameters whose deterministic budget is ``work`` units (about seconds of this
    machine, docs/model.md "Budgets") under a wall cap ten times as long, at least the
    default: a table command's old "time limit" made deterministic."""
    return ExactParams(work=work, time_limit=max(10.0 * work, WALL_CAP), **kw)
