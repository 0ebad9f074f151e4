"""Parameters shared by the exact models (CP-SAT and MILP): a validated, frozen config."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from instances.errors import InputError
from instances.plan import Plan


class ExactParams(BaseModel):
    """How to run an exact model. Bad values raise :class:`InputError` naming the field."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)

    time_limit: float = Field(
        10.0,
        gt=0,
        allow_inf_nan=False,
        description="Seconds for the whole call: preparation, bounds, model building, search.",
    )
    threads: int = Field(1, ge=1, strict=True, description="Solver threads (CP-SAT workers).")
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
        description="Share of the time left after preparation that CP-SAT may spend on the "
        "relaxation bound and its cover plan (models.relax, models.cover); 0 skips them.",
    )
    time_share: float = Field(
        0.7,
        ge=0,
        lt=1,
        description="Share of the time left after the relaxation that CP-SAT may spend on the "
        "time-indexed bound (models.timeidx; fleets of at most 2 AGVs); 0 skips it.",
    )

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as e:
            err = e.errors()[0]
            field = ".".join(str(x) for x in err["loc"]) or None
            raise InputError(f"{err['msg']}, got {err.get('input')!r}", field=field) from None
