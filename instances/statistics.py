"""What a solver reports beside its plan: one typed, frozen :class:`Statistics` (as PyVRP's).

The fields every solver may fill are typed here (what stopped it, the work it spent, where
its incumbent and bound came from); an annealing search adds its typed
:class:`SearchStatistics`; what only one solver counts (CP-SAT's branches, HiGHS's nodes, a
plugin's own figures) sits in ``extra``, scalars only. A field left ``None`` (or empty) was
not reported and is absent from :meth:`Statistics.as_dict`, the flat form that
``Result.to_json``, the CLI's ``--json`` and the stored run metrics (``stat_<name>``) hold.

A plugin may give a plain dict: :meth:`Statistics.of` splits it by these names (``lb_<part>``
keys into ``lb_parts``, ``wall_cuts`` at its commas) and keeps the rest as ``extra``; a value
that is not a JSON scalar, or a common field of the wrong type, is a ``ValueError`` naming the
key (the plugin's one-line error, exit 2).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace

Scalar = bool | int | float | str | None
SCALARS = (bool, int, float, str, type(None))


@dataclass(frozen=True)
class SearchStatistics:
    """What one annealing search did (heuristics/sa.py; as the ALNS library's ``Statistics``):
    ``history_*`` hold the objective W per iteration, the rest the search's counts."""

    penalty: float
    greedy_makespan: int
    station_orders: bool
    early_resupply: bool
    engine: str
    accepted: int = 0
    improved: int = 0
    schedules: int = 0
    steps: int = 0
    t0: float | None = None
    t_end: float | None = None
    temperature_final: float | None = None
    best_objective: float | None = None
    polish_iterations: int = 0
    polish_improved: bool = False
    search_agrees: bool = True
    history_current: tuple[float, ...] = ()
    history_best: tuple[float, ...] = ()

    def scalars(self) -> dict[str, Scalar]:
        """The counts by name, in field order (the histories left out)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        del out["history_current"], out["history_best"]
        return out


# the flat form's order of the common fields, around the solver's own ones (as the dicts were)
_TAIL = ("incumbent_source", "lower_bound", "lb_parts", "horizon", "stopped_by", "work_used")
_COMMON: tuple[str, ...] = ("solver_status", "stopped_by", "wall_cuts", "work_used")
_COMMON += ("iterations", "incumbent_source", "lower_bound", "lb_parts", "horizon")


@dataclass(frozen=True)
class Statistics:
    """A solver's statistics (module docstring). ``stopped_by`` is "budget" or "wall_clock"
    (the safety cap cut it; ``wall_cuts`` names the phases cut), ``work_used`` the
    deterministic work spent, ``iterations`` a search's moves, ``incumbent_source`` which part
    gave the returned plan (``solver``, ``warm_start``, ``cover``, ``sa``, ...),
    ``lower_bound`` / ``lb_parts`` / ``horizon`` the a-priori bound, its parts and the
    makespan horizon of an exact model."""

    solver_status: str | None = None
    stopped_by: str | None = None
    wall_cuts: tuple[str, ...] = ()
    work_used: float | None = None
    iterations: int | None = None
    incumbent_source: str | None = None
    lower_bound: float | None = None
    lb_parts: Mapping[str, float] = field(default_factory=dict)
    horizon: int | None = None
    search: SearchStatistics | None = None
    extra: Mapping[str, Scalar] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for key, value in self.extra.items():
            _need_scalar(key, value)
            if key in _COMMON or key.startswith("lb_"):
                raise ValueError(f"stats extra {key!r} is a common field: set it by name")

    @classmethod
    def of(cls, d: Mapping[str, object]) -> Statistics:
        """A flat dict (a plugin's, or :meth:`as_dict`'s) as :class:`Statistics`."""
        flat = {_key(k): _need_scalar(str(k), v) for k, v in d.items()}
        parts = {k[3:]: _num(flat, k) for k in flat if k.startswith("lb_")}
        cuts = _text(flat, "wall_cuts")
        return cls(
            solver_status=_text(flat, "solver_status"),
            stopped_by=_text(flat, "stopped_by"),
            wall_cuts=tuple(c for c in (cuts or "").split(",") if c),
            work_used=_num(flat, "work_used"),
            iterations=_int(flat, "iterations"),
            incumbent_source=_text(flat, "incumbent_source"),
            lower_bound=_num(flat, "lower_bound"),
            lb_parts={k: v for k, v in parts.items() if v is not None},
            horizon=_int(flat, "horizon"),
            extra={k: v for k, v in flat.items() if k not in _COMMON and not k.startswith("lb_")},
        )

    def with_extra(self, **values: Scalar) -> Statistics:
        """A copy with ``values`` added to (or replacing ones in) ``extra``."""
        return replace(self, extra={**self.extra, **values})

    def as_dict(self) -> dict[str, Scalar]:
        """The flat form: every reported scalar by its name (module docstring)."""
        out: dict[str, Scalar] = {}
        if self.solver_status is not None:
            out["solver_status"] = self.solver_status
        if self.search is not None:
            out.update(_search_head(self.search.scalars(), self.iterations))
        elif self.iterations is not None:
            out["iterations"] = self.iterations
        out.update(self.extra)
        for name in _TAIL:
            if name == "lb_parts":
                out.update({f"lb_{k}": v for k, v in self.lb_parts.items()})
            elif (value := getattr(self, name)) is not None:
                out[name] = value
        if self.wall_cuts:
            out["wall_cuts"] = ",".join(self.wall_cuts)
        if self.search is not None:  # the search's last flag followed its stopped_by
            out["search_agrees"] = out.pop("search_agrees")
        return out


def _search_head(counts: dict[str, Scalar], iterations: int | None) -> dict[str, Scalar]:
    """The search's counts with ``iterations`` after ``engine``, as SA's dict had it."""
    out: dict[str, Scalar] = {}
    for key, value in counts.items():
        out[key] = value
        if key == "engine" and iterations is not None:
            out["iterations"] = iterations
    return out


def _key(key: object) -> str:
    if not isinstance(key, str):
        raise ValueError(f"stats key {key!r} is not a string")
    return key


def _bad(key: str, want: str, value: Scalar) -> ValueError:
    return ValueError(f"stats[{key!r}] must be {want}, got {value!r}")


def _text(d: Mapping[str, Scalar], key: str) -> str | None:
    value = d.get(key)
    if value is not None and not isinstance(value, str):
        raise _bad(key, "a string", value)
    return value


def _int(d: Mapping[str, Scalar], key: str) -> int | None:
    value = d.get(key)
    if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
        raise _bad(key, "an integer", value)
    return value


def _num(d: Mapping[str, Scalar], key: str) -> float | None:
    value = d.get(key)
    if value is not None and (isinstance(value, bool | str)):
        raise _bad(key, "a number", value)
    return value


def _need_scalar(key: str, value: object) -> Scalar:
    item = getattr(value, "item", None)  # a numpy scalar: its Python value
    if callable(item) and not isinstance(value, SCALARS):
        value = item()
    if not isinstance(value, SCALARS):
        raise ValueError(f"stats[{key!r}] is {type(value).__name__}, not a JSON scalar")
    return value
