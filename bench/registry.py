"""One registry per kind of extension: task-assignment methods, navigation schemes, channel
models. Built-ins are registered below, one line each, by ``module:attr`` references that
are imported only when used; user code joins them without editing the project:

- ``package.module:attr`` wherever a name is accepted (``--method``, ``--mrta``,
  ``--methods``, ``--scheme``), importable from the current directory or ``sys.path``;
- an entry point in the group ``agvbench.methods`` (``agvbench.schemes``, ``agvbench.channels``)
  of an installed package, under its entry-point name.

A **method** has an offline solver, an online task assigner, or both (the protocols in
:mod:`bench.methods`); one with only an assigner is solved offline by asking it for the whole
instance at time 0. See docs/architecture.md for the recipe of a new built-in.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import inspect
import sys
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, Generic, TypeVar

from pydantic import BaseModel, ValidationError

from bench import plugins
from bench.methods import Method
from bench.plugins import PluginError
from instances.errors import InputError
from instances.plan import Plan
from instances.result import Result
from sim.channel_config import ChannelConfig
from sim.channel_models import ChannelModel, ModelFactory

T = TypeVar("T")


def load_ref(ref: str, field: str) -> Any:
    """The object ``package.module:attr`` names (installed modules and ``sys.path`` first,
    then the current directory: :func:`search_last`); a missing module or attribute is an
    :class:`InputError`, a module that fails to import the plugin's :class:`PluginError`."""
    mod_name, _, attr = ref.partition(":")
    if not mod_name or not attr:
        raise InputError(f"expected package.module:attr, got {ref!r}", field=field)
    search_last(Path.cwd())
    try:
        obj: Any = importlib.import_module(mod_name)
    except ImportError as e:
        raise InputError(f"cannot import {mod_name!r} for {ref!r}: {e}", field=field) from None
    except SyntaxError as e:
        where = f"{Path(e.filename or mod_name).name}:{e.lineno}"
        raise InputError(f"{ref!r}: SyntaxError in {where}: {e.msg}", field=field) from None
    except BaseException as e:  # the plugin's module raised (or exited) while imported
        if not plugins.plugin_fault(e):
            raise
        raise PluginError(
            f"importing {mod_name!r} for {ref!r} {plugins.raised(e)}", field=field
        ) from e
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise InputError(f"{mod_name!r} has no attribute {attr!r}", field=field)
        obj = getattr(obj, part)
    return obj


class _LastResort(importlib.abc.MetaPathFinder):
    """Finds top-level modules in one directory, consulted after every other finder: the
    user's plugin beside its ``models.py``, ``sim.py`` or ``bench/`` is found, and those
    never shadow agvbench's own packages (``sys.path.insert(0, cwd)`` did; appending to
    ``sys.path`` still would for an editable install, whose finder comes after sys.path)."""

    def __init__(self, root: Path) -> None:
        self.root = str(root)

    def find_spec(self, name: str, path: Any, target: Any = None) -> Any:
        if path is not None:  # a submodule: its package's __path__ finds it
            return None
        return importlib.machinery.PathFinder.find_spec(name, [self.root], target)


def search_last(root: Path) -> None:
    """Let plugin modules be imported from ``root`` (the working directory), last."""
    if not any(isinstance(f, _LastResort) and f.root == str(root) for f in sys.meta_path):
        sys.meta_path.append(_LastResort(root))


def first_line(obj: Any) -> str:
    """The first line of ``obj``'s docstring ('' without one)."""
    doc = inspect.getdoc(obj) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


@dataclass(frozen=True)
class Entry:
    """A registered name: its one-line description and what it resolves to (a
    ``module:attr`` reference, loaded on first use)."""

    name: str
    description: str
    ref: str


class Registry(Generic[T]):
    """Names -> objects of one kind. ``adapt(obj, name)`` turns what a reference points at
    into the registry's type (and rejects what cannot be one)."""

    def __init__(self, kind: str, group: str, adapt: Callable[[Any, str], T]) -> None:
        self.kind, self.group, self._adapt = kind, group, adapt
        self._entries: dict[str, Entry] = {}
        self._loaded: dict[str, T] = {}

    def add(self, name: str, description: str, ref: str) -> None:
        """Register ``name`` (a built-in's one registration line)."""
        self._entries[name] = Entry(name, description, ref)

    def entries(self) -> list[Entry]:
        """The built-ins, then the installed entry points (their docstring's first line)."""
        out = list(self._entries.values())
        for ep in entry_points(group=self.group):
            if ep.name not in self._entries:
                out.append(Entry(ep.name, f"(plugin {ep.value})", ep.value))
        return out

    def describe(self, name: str) -> str:
        """The registered one-line description of ``name`` ('' if none)."""
        entry = self._entries.get(name)
        return entry.description if entry is not None else ""

    def names(self) -> list[str]:
        return [e.name for e in self.entries()]

    def get(self, name: str, field: str) -> T:
        """The object registered as ``name``, or loaded from ``package.module:attr``."""
        if name not in self._loaded:
            self._loaded[name] = self._adapt(load_ref(self._ref(name, field), field), name)
        return self._loaded[name]

    def _ref(self, name: str, field: str) -> str:
        if ":" in name:
            return name
        for e in self.entries():
            if e.name == name:
                return e.ref
        known = ", ".join(self.names())
        raise InputError(
            f"unknown {self.kind} {name!r} (known: {known}; or package.module:attr)", field=field
        )

    def __iter__(self) -> Iterator[Entry]:
        return iter(self.entries())


def _method(obj: Any, name: str) -> Method:
    """What a method reference may name: a :class:`Method` (as is); a ``TaskAssigner`` class,
    constructed per episode with the :class:`SimConfig` if its constructor takes an argument,
    else without (online; solved offline through it); a ``TaskAssigner`` instance; or any
    other callable, an offline solver whose ``params`` annotation, if a pydantic model, is its
    parameter model (else it gets the parameters as a dict)."""
    if isinstance(obj, Method):
        method = replace(obj, name=name, description=obj.description or METHODS.describe(name))
        return method if _builtin(name) else _guarded(method)
    desc = METHODS.describe(name) or first_line(obj)
    if hasattr(obj, "assign"):
        takes_config = inspect.isclass(obj) and len(inspect.signature(obj).parameters) > 0

        def make(cfg: Any) -> Any:
            if not inspect.isclass(obj):
                return obj
            build = typing.cast(Callable[..., Any], obj)
            return build(cfg) if takes_config else build()

        return _guarded(Method(name, desc, assigner=make, label=_attr(name)))
    if callable(obj):
        method = Method(name, desc, solve=obj, params=_params_model(obj), label=_attr(name))
        return _guarded(method)
    raise InputError(
        f"{name!r} is neither a Method, a TaskAssigner nor a solver function", field="method"
    )


def _builtin(name: str) -> bool:
    return name in METHODS._entries  # registered by the one-line METHODS.add below


def _guarded(m: Method) -> Method:
    """``m`` with its solver and assigner called through :mod:`bench.plugins`: an exception
    or a wrong return type is the plugin's one-line error."""
    solve, make = m.solve, m.assigner
    name = m.name

    def guarded_solve(inst: Any, params: Any, rng: Any) -> Result:
        assert solve is not None
        res = plugins.call(name, "solve(inst, params, rng)", solve, inst, params, rng)
        return plugins.expect(name, "solve(inst, params, rng)", res, Result, "a Result", "method")

    def guarded_make(cfg: Any) -> Any:
        assert make is not None
        return GuardedAssigner(name, plugins.call(name, "making its assigner", make, cfg))

    return replace(
        m,
        solve=guarded_solve if solve is not None else None,
        assigner=guarded_make if make is not None else None,
    )


class GuardedAssigner:
    """A plugin's task assigner whose ``assign`` must return a :class:`Plan`."""

    def __init__(self, name: str, inner: Any) -> None:
        if not plugins.has_methods(inner, "assign"):
            raise plugins.PluginError(
                f"plugin {name!r}: made {plugins.describe(inner)}, not a task assigner "
                "(an object with assign(inst, request, rng))",
                field="mrta",
            )
        self.name, self.inner = name, inner

    def assign(self, inst: Any, request: Any, rng: Any) -> Plan:
        what = "assign(inst, request, rng)"
        plan = plugins.call(self.name, what, self.inner.assign, inst, request, rng, field="mrta")
        return plugins.expect(self.name, what, plan, Plan, "a Plan", "mrta")

    def __getattr__(self, attr: str) -> Any:  # anything else the assigner offers
        return getattr(self.inner, attr)


def _params_model(fn: Any) -> type[BaseModel] | None:
    """The pydantic model ``fn``'s ``params`` argument is annotated with (None if not)."""
    try:
        hint = typing.get_type_hints(fn).get("params")
    except Exception:  # an annotation that does not resolve: parameters as a dict
        return None
    return hint if inspect.isclass(hint) and issubclass(hint, BaseModel) else None


def _attr(name: str) -> str:
    """A plugin's short title: ``pkg.mod:Mine`` -> ``Mine``."""
    return name.rpartition(":")[2]


def _as_is(obj: Any, name: str) -> Any:
    return obj


def _channel(obj: Any, name: str) -> ModelFactory:
    """What a channel-model reference may name: a class with ``trace`` (constructed with the
    config's ``params`` as keyword arguments, which a pydantic model validates); an object
    with ``trace`` (as is, without parameters); or a factory ``make(config) -> model``."""
    has_trace = callable(getattr(obj, "trace", None)) and not inspect.ismodule(obj)
    if inspect.isclass(obj) and has_trace:
        return lambda cfg: _construct(obj, cfg.params, name)
    if has_trace:
        return lambda cfg: _construct(lambda **kw: obj, cfg.params, name)
    if callable(obj) and not inspect.isclass(obj) and _takes(obj, 1):
        return typing.cast(ModelFactory, obj)
    raise InputError(
        f"{name!r} is neither a channel model class, an object with "
        "trace(n_agents, n_slots, rng) nor a factory make(config)",
        field="model",
    )


def _takes(fn: Any, n: int) -> bool:
    """Whether ``fn`` is a callable that accepts ``n`` positional arguments."""
    try:
        inspect.signature(fn).bind(*([None] * n))
    except (TypeError, ValueError):
        return False
    return callable(fn)


def _construct(build: Callable[..., Any], params: dict[str, Any], name: str) -> Any:
    """``build(**params)``; a parameter it rejects is an InputError naming it."""
    try:
        return build(**params)
    except ValidationError as e:
        err = e.errors()[0]
        key = str(err["loc"][0]) if err["loc"] else "params"
        raise InputError(f"{name}: {err['msg']}, got {err.get('input')!r}", field=key) from None
    except TypeError as e:
        given = ", ".join(params) or "none"
        raise InputError(f"{name} rejects the parameters ({given}): {e}", field="params") from None


METHODS: Registry[Method] = Registry("method", "agvbench.methods", _method)
METHODS.add("greedy", "earliest-completion append, deterministic", "bench.methods:GREEDY")
METHODS.add("sa", "simulated annealing with LNS, the paper's Algorithm 1", "bench.methods:SA")
METHODS.add("cpsat", "OR-Tools CP-SAT: proven optimum or lower bound", "bench.methods:CPSAT")
METHODS.add("milp", "Pyomo + HiGHS MILP: proven optimum or lower bound", "bench.methods:MILP")

# A scheme is ``make(inst, grid, config, trace) -> sim.protocols.FleetPolicy``; comm and
# plugin schemes get the episode's reception trace, the others None.
SCHEMES: Registry[Any] = Registry("scheme", "agvbench.schemes", _as_is)
_POLICY = "heuristics.policies:make_policy"
SCHEMES.add("uncontrolled", "A* routes, no rules: AGVs collide", _POLICY)
SCHEMES.add("local", "right of way and crowds seen within the sensing radius", _POLICY)
SCHEMES.add("comm", "congestion map broadcast to AGVs whose uplink got through", _POLICY)

# A MAPD method (agvbench mapd) is a factory make(problem, starts, seed) -> MapdController
# (sim.mapd); a plugin's package.module:attr or an agvbench.mapd entry point joins them.
MAPD_METHODS: Registry[Any] = Registry("method", "agvbench.mapd", _as_is)
MAPD_METHODS.add("greedy", "token passing, nearest free task first", "bench.mapd_methods:greedy")
MAPD_METHODS.add(
    "tp", "token passing (Ma et al. 2017) on the strict floor", "bench.mapd_methods:tp"
)
MAPD_METHODS.add(
    "pymapf-pibt", "PIBT of the optional pymapf package (the peer)", "bench.mapd_methods:pibt"
)

# A channel model makes the reception trace of an episode (DESIGN section 8,
# sim.channel_models): each name is a factory make(ChannelConfig) -> ChannelModel.
CHANNELS: Registry[ModelFactory] = Registry("channel model", "agvbench.channels", _channel)
_MODELS = "sim.channel_models:"
CHANNELS.add(
    "contention", "multi-link ALOHA: C channels, S copies, every D slots", _MODELS + "contention"
)
CHANNELS.add("tdma", "collision-free slots, one sender per channel", _MODELS + "tdma")
CHANNELS.add("silent", "no uplink at all", _MODELS + "silent")
CHANNELS.add(
    "independent", "no contention, each of S copies lost w.p. sigma", _MODELS + "independent"
)
CHANNELS.add("ideal", "every uplink is received (no channel given)", _MODELS + "ideal")
CHANNELS.add("file", "a recorded trace file (path=, past_end=)", _MODELS + "file")


def channel_model(config: ChannelConfig, field: str = "model") -> ChannelModel:
    """The channel model ``config.model`` names (registered, entry point or plugin), built
    with ``config`` (a plugin class: with ``config.params``)."""
    make = CHANNELS.get(config.model, field)
    what = "making its channel model"
    builtin = config.model in CHANNELS._entries
    try:  # a plugin's own fault (it raises or exits) is its PluginError
        if builtin:
            model = make(config)
        else:
            model = plugins.call(config.model, what, make, config, field=field)
    except InputError:
        raise
    except (TypeError, ValueError, AttributeError) as e:  # parameters of the wrong shape
        first = str(e).splitlines()[0][:200] if str(e) else ""
        raise InputError(
            f"{config.model!r} failed to make a channel model: {type(e).__name__}: {first}",
            field=field,
        ) from None
    if not _takes(getattr(model, "trace", None), 3):
        raise InputError(
            f"{config.model!r} made {type(model).__name__}, not a channel model "
            "(an object with trace(n_agents, n_slots, rng))",
            field=field,
        )
    return typing.cast(ChannelModel, model)


def method(name: str, field: str = "--method") -> Method:
    """The method registered as ``name`` (or loaded from ``package.module:attr``)."""
    return METHODS.get(name, field)


def online_method(name: str, field: str = "--mrta") -> Method:
    """A method that can assign tasks online (in the simulator)."""
    m = method(name, field)
    if m.assigner is None:
        online = ", ".join(e.name for e in METHODS if method(e.name, field).assigner is not None)
        raise InputError(f"{name} has no online task assigner (online: {online})", field=field)
    return m
