"""Parameters shared by the exact models (CP-SAT and MILP)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from instances.errors import InputError
from instances.plan import Plan


@dataclass(frozen=True)
class ExactParams:
    """How to run an exact model.

    ``time_limit`` bounds the whole call (preparation, model building and search) in seconds;
    ``threads`` is the solver's parallelism; ``log`` streams the solver's progress to stdout;
    ``warm_start`` is a plan whose evaluated schedule seeds the search (CP-SAT hints, HiGHS
    MIP start) and whose makespan caps the horizon when it is feasible.
    """

    time_limit: float = 10.0
    threads: int = 1
    log: bool = False
    warm_start: Plan | None = None

    def __post_init__(self) -> None:
        if (
            not isinstance(self.time_limit, int | float)
            or not math.isfinite(self.time_limit)
            or self.time_limit <= 0
        ):
            raise InputError(
                f"must be a positive number of seconds, got {self.time_limit!r}", field="time_limit"
            )
        if not isinstance(self.threads, int) or isinstance(self.threads, bool) or self.threads < 1:
            raise InputError(f"must be an integer >= 1, got {self.threads!r}", field="threads")
        if not isinstance(self.log, bool):
            raise InputError(f"must be a bool, got {self.log!r}", field="log")
        if self.warm_start is not None and not isinstance(self.warm_start, Plan):
            raise InputError("must be a Plan or None", field="warm_start")
