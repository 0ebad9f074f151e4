"""One result type for every solver, exact or heuristic."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from instances.plan import Plan, Schedule
from instances.statistics import Statistics

Status = Literal["optimal", "feasible", "infeasible", "timeout"]
STATUSES: tuple[str, ...] = ("optimal", "feasible", "infeasible", "timeout")


@dataclass(frozen=True)
class Result:
    """What a solver returns.

    ``status`` is ``optimal`` (proven), ``feasible`` (an incumbent, not proven), ``infeasible``
    (proven to have no plan) or ``timeout`` (the limit hit with no incumbent). ``makespan`` is
    the incumbent's estimated makespan as re-computed by the evaluator; ``bound`` a proven lower
    bound (``None`` for heuristics). ``stats`` is the solver's typed :class:`Statistics`; a
    plain dict given instead (a plugin's) is converted by :meth:`Statistics.of`, and one it
    cannot convert (a value not a JSON scalar) is a ``ValueError`` naming the key.
    """

    method: str
    status: Status
    makespan: int | None
    bound: float | None
    runtime_s: float
    plan: Plan | None = None
    schedule: Schedule | None = None
    stats: Statistics = field(default_factory=Statistics)
    message: str = ""

    def __post_init__(self) -> None:
        if isinstance(self.stats, Mapping):  # a plugin's dict (class docstring)
            object.__setattr__(self, "stats", Statistics.of(self.stats))
        elif not isinstance(self.stats, Statistics):
            kind = type(self.stats).__name__
            raise ValueError(f"stats must be a Statistics or a dict, got {kind}")
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")
        if self.status in ("optimal", "feasible") and self.plan is None:
            raise ValueError(f"status {self.status!r} needs a plan")

    @classmethod
    def of_schedule(
        cls, method: str, schedule: Schedule, runtime_s: float, stats: Statistics | None = None
    ) -> Result:
        """A heuristic's result: its plan as evaluated, no bound. An infeasible schedule
        (deadlock, stock or tardiness violation) gives status ``infeasible`` with the reasons;
        a deadlocked one has no makespan (its last tasks are never delivered)."""
        reasons = (*schedule.deadlock, *schedule.violations)[:3]
        return cls(
            method=method,
            status="feasible" if schedule.feasible else "infeasible",
            makespan=None if schedule.deadlock else schedule.makespan,
            bound=None,
            runtime_s=runtime_s,
            plan=schedule.plan,
            schedule=schedule,
            stats=stats or Statistics(),
            message="" if schedule.feasible else "; ".join(reasons),
        )

    def cost(self) -> float:
        return float("inf") if self.makespan is None else float(self.makespan)

    def is_feasible(self) -> bool:
        return self.status in ("optimal", "feasible") and (
            self.schedule is None or self.schedule.feasible
        )

    @property
    def gap(self) -> float | None:
        """Relative gap ``(makespan - bound) / makespan``, or ``None`` without both."""
        if self.makespan is None or self.bound is None or self.makespan == 0:
            return None
        return max(0.0, (self.makespan - self.bound) / self.makespan)

    def to_json(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "status": self.status,
            "makespan": self.makespan,
            "bound": self.bound,
            "gap": self.gap,
            "runtime_s": round(self.runtime_s, 6),
            "message": self.message,
            **{k: v for k, v in self.stats.as_dict().items() if v is not None},
        }

    def summary(self) -> str:
        parts = [f"{self.method}: {self.status}", f"makespan {self.makespan}"]
        if self.bound is not None:
            parts.append(f"bound {self.bound:g}")
        if self.gap is not None:
            parts.append(f"gap {100 * self.gap:.2f}%")
        parts.append(f"{self.runtime_s:.3f} s")
        return ", ".join(parts)
