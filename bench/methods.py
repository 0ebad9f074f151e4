"""Task-assignment methods: the two protocols a method implements, and the built-ins.

An **offline solver** is ``solve(inst, params, rng) -> Result`` (:class:`OfflineSolver`):
``params`` is the method's validated parameter object (``Method.params``, a pydantic model)
or a plain dict for a method without one; ``rng`` the only source of randomness. An **online
assigner** is the simulator's :class:`sim.protocols.TaskAssigner`, made per episode by
``assigner(config)`` from the episode's :class:`sim.config.SimConfig`.
"""

from __future__ import annotations

import importlib
import time
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError
from pydantic.fields import FieldInfo

from instances.errors import InputError
from instances.evaluate import evaluate, initial_state
from instances.greedy import solve_greedy
from instances.model import Instance
from instances.result import Result
from sim.config import ONLINE_TIME_LIMIT, SimConfig
from sim.production import GreedyAssigner
from sim.protocols import AssignmentRequest, TaskAssigner


class OfflineSolver(Protocol):
    """Solve a whole instance: a plan (and its evaluated schedule) in a :class:`Result`."""

    def __call__(self, inst: Instance, params: Any, rng: np.random.Generator) -> Result: ...


AssignerFactory = Callable[[SimConfig], TaskAssigner]


@dataclass(frozen=True)
class Method:
    """A registered method. ``label`` heads its table columns (default: the name);
    ``exact`` methods prove optima (reported beside the optimum, not as a gap to it)."""

    name: str
    description: str = ""
    solve: OfflineSolver | None = None
    assigner: AssignerFactory | None = None
    params: type[BaseModel] | str | None = None  # a model, or its "module:attr" (lazy)
    label: str = ""
    exact: bool = False
    online_defaults: Mapping[str, Any] = field(default_factory=dict)  # under the given params

    @property
    def title(self) -> str:
        return self.label or self.name

    def param_model(self) -> type[BaseModel] | None:
        """The parameter model (imported on first use when given as ``module:attr``)."""
        if isinstance(self.params, str):
            mod, _, attr = self.params.partition(":")
            model: type[BaseModel] = getattr(importlib.import_module(mod), attr)
            return model
        return self.params

    def make_params(self, values: Mapping[str, Any]) -> Any:
        """The method's parameter object from ``values`` (field names of its model), checked
        the same way offline and online: a key the model lacks or a value it rejects is one
        :class:`InputError` naming ``params.KEY``."""
        model = self.param_model()
        if model is None and self.solve is None and values:  # nothing could check them
            key = next(iter(values))
            raise InputError(
                f"{self.name} takes no parameters (it has no parameter model)",
                field=f"params.{key}",
            )
        if model is None:
            return dict(values)
        fields = model.model_fields
        for key in values:
            if key not in fields:
                known = ", ".join(fields) or "none"
                raise InputError(
                    f"{self.name} has no parameter {key!r} (its parameters: {known})",
                    field=f"params.{key}",
                )
        typed = {k: _typed(fields[k], v) for k, v in values.items()}
        try:
            return model(**typed)
        except ValidationError as e:
            err = e.errors()[0]
            key = ".".join(str(p) for p in err["loc"]) or "params"
            msg = err["msg"].replace("\n", " ").removeprefix("Value error, ")
            raise InputError(f"{msg}, got {err.get('input')!r}", field=f"params.{key}") from None
        except InputError as e:  # a model that raises its own (SAParams, ExactParams)
            key = (e.field or "").removeprefix("params.")
            raise InputError(str(e).removeprefix(f"{key} "), field=f"params.{key}") from None

    def online_params(self, values: Mapping[str, Any]) -> Any:
        """The parameter object of an online call: ``online_defaults`` under ``values``."""
        return self.make_params({**self.online_defaults, **values})

    def accepts(self, field: str) -> bool:
        """Whether ``field`` is one of the method's parameters (without a model: any field for
        a solver, which gets them as a dict; none for an assigner used offline)."""
        model = self.param_model()
        return self.solve is not None if model is None else field in model.model_fields

    def run(self, inst: Instance, values: Mapping[str, Any], rng: np.random.Generator) -> Result:
        """Solve ``inst`` offline: with the solver, else by the assigner from time 0."""
        params = self.make_params(values)
        if self.solve is not None:
            return self.solve(inst, params, rng)
        assert self.assigner is not None
        assigner = self.assigner(SimConfig(params=dict(values)))  # as in an episode
        return solve_by_assigner(self.name, assigner, inst, rng)


def _typed(info: FieldInfo, value: Any) -> Any:
    """A number or switch given to a text field (``--param name=3``) as its text."""
    text_field = info.annotation is str or typing.get_origin(info.annotation) is Literal
    if text_field and isinstance(value, int | float) and not isinstance(value, bool):
        return str(value)
    return value


def solve_by_assigner(
    name: str, assigner: TaskAssigner, inst: Instance, rng: np.random.Generator
) -> Result:
    """An online assigner used offline: asked once for every task, from the instance's start."""
    t0 = time.perf_counter()
    request = AssignmentRequest(0, initial_state(inst), frozenset(range(inst.n_tasks)), {})
    plan = assigner.assign(inst, request, rng)
    if sorted(m for seq in plan.sequences for m in seq) != list(range(inst.n_tasks)):
        raise InputError(f"{name}: the plan must cover every task exactly once", field="method")
    return Result.of_schedule(name, evaluate(inst, plan), time.perf_counter() - t0)


# ---------------------------------------------------------------------- built-ins
class NoParams(BaseModel):
    """A method without parameters: every parameter flag is refused."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def _greedy(inst: Instance, params: Any, rng: np.random.Generator) -> Result:
    return solve_greedy(inst)


def _greedy_assigner(cfg: SimConfig) -> TaskAssigner:
    return GreedyAssigner()


def _sa(inst: Instance, params: Any, rng: np.random.Generator) -> Result:
    from heuristics.sa import solve_sa  # numba, 0.3 s CPU: only the SA method needs it

    return solve_sa(inst, params, rng)


def _sa_assigner(cfg: SimConfig) -> TaskAssigner:
    from heuristics.assigners import SAAssigner  # numba, 0.3 s CPU: only the SA method needs it

    return SAAssigner(SA.online_params(cfg.assignment.params))


def _hybrid(
    inst: Instance, method: Literal["cpsat", "milp"], params: Any, rng: np.random.Generator
) -> Result:
    from bench.hybrid import solve_exact  # ortools, pyomo: 2.5 s CPU, only exact methods

    return solve_exact(inst, method, params.exact(), start_with_sa=params.sa_start, rng=rng)


def _cpsat(inst: Instance, params: Any, rng: np.random.Generator) -> Result:
    return _hybrid(inst, "cpsat", params, rng)


def _milp(inst: Instance, params: Any, rng: np.random.Generator) -> Result:
    return _hybrid(inst, "milp", params, rng)


GREEDY = Method("greedy", "", _greedy, _greedy_assigner, NoParams, label="greedy")
SA = Method(
    "sa",
    "",
    _sa,
    _sa_assigner,
    "heuristics.sa_params:SAParams",
    label="SA/LNS",
    online_defaults={"time_limit": ONLINE_TIME_LIMIT},  # a re-plan at a release: 5 s cap
)
CPSAT = Method("cpsat", "", _cpsat, None, "bench.hybrid_params:HybridParams", "CP-SAT", exact=True)
MILP = Method("milp", "", _milp, None, "bench.hybrid_params:HybridParams", "MILP", exact=True)
