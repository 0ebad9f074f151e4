"""Sweeps as data: :class:`Sweep`, :class:`Block`, :class:`Axis`, and their expansion.

A :class:`Sweep` is a list of :class:`Block` s. A block is one run kind with a base config, a
grid of :class:`Axis` (their product), a tuple of seeds and fixed point labels. Planning a
sweep expands every block into :class:`RunSpec` s: a run's ``config`` is the base with each
axis value written at its paths (or its variant's partial config merged in), its episode
settings validated and put in their compact form (:mod:`bench.experiments.canonical`), and
its ``point`` (the labels the report groups by) is the block's fixed labels plus one label
per axis. The point is not part of the run's key,
so an identical run planned by two sweeps (fig5's ``local`` at K=60 and fig6's ``local``
reference) is computed once. The named sweeps are in :mod:`bench.experiments.sweeps`.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
from dataclasses import dataclass, field
from typing import Any

from bench.experiments.canonical import canonical_config
from bench.experiments.keys import run_key

Value = Any
SEEDS = (0, 1, 2, 3, 4)  # a full sweep's seeds
QUICK_SEEDS = (0, 1, 2)


@dataclass(frozen=True)
class Axis:
    """One grid dimension. Each value is written at every path in ``paths`` (a dotted address
    in the config, ``"instance.agents"``); or, when ``variants`` is given, each value is a
    label whose partial config is merged into the run's (``{"sim": {"scheme": "local"}}``)."""

    name: str
    values: tuple[Value, ...]
    paths: tuple[str, ...] = ()
    variants: dict[str, dict[str, Value]] | None = None

    def __post_init__(self) -> None:
        if not self.values:
            raise ValueError(f"axis {self.name}: no values")
        if self.variants is not None and set(self.values) - set(self.variants):
            raise ValueError(f"axis {self.name}: values without a variant")
        if self.variants is None and not self.paths:
            raise ValueError(f"axis {self.name}: needs paths or variants")

    def apply(self, config: dict[str, Any], value: Value) -> None:
        """Write ``value`` (or merge its variant) into ``config``."""
        if self.variants is not None:
            merge(config, self.variants[value])
        for p in self.paths if self.variants is None else ():
            set_path(config, p, value)


@dataclass(frozen=True)
class Block:
    """One run kind over a grid: ``len(seeds) * prod(len(axis.values))`` runs."""

    kind: str
    base: dict[str, Any]
    axes: tuple[Axis, ...] = ()
    seeds: tuple[int, ...] = (0,)
    point: dict[str, Value] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.seeds:
            raise ValueError("block has no seeds")


@dataclass(frozen=True)
class Sweep:
    """A named sweep: blocks, the metrics the report shows, and the figure it draws."""

    name: str
    title: str
    blocks: tuple[Block, ...]
    metrics: tuple[str, ...]
    figure: str  # report layout: gap | fig4 | fig5 | fig6 | fig7 | fig8 | table
    variant: str = "full"
    methods: tuple[str, ...] = ()  # the gap sweep's compared methods (registry names)


@dataclass(frozen=True)
class RunSpec:
    kind: str
    config: dict[str, Any]
    seed: int
    point: dict[str, Value]

    @property
    def key(self) -> str:
        return run_key(self.kind, self.config, self.seed)


def sweep_to_json(sweep: Sweep) -> dict[str, Any]:
    """``sweep`` as JSON-able data (the store keeps it beside the plan)."""
    return dataclasses.asdict(sweep)


def sweep_from_json(data: dict[str, Any]) -> Sweep:
    """The inverse of :func:`sweep_to_json`."""

    def axis(a: dict[str, Any]) -> Axis:
        return Axis(a["name"], tuple(a["values"]), tuple(a["paths"]), a["variants"])

    def block(b: dict[str, Any]) -> Block:
        axes = tuple(axis(a) for a in b["axes"])
        return Block(b["kind"], b["base"], axes, tuple(b["seeds"]), b["point"])

    return Sweep(
        name=data["name"],
        title=data["title"],
        blocks=tuple(block(b) for b in data["blocks"]),
        metrics=tuple(data["metrics"]),
        figure=data["figure"],
        variant=data["variant"],
        methods=tuple(data["methods"]),
    )


def set_path(config: dict[str, Any], path: str, value: Value) -> None:
    """``set_path(c, "sim.channel.C", 60)`` sets ``c["sim"]["channel"]["C"] = 60``."""
    *parents, leaf = path.split(".")
    node = config
    for p in parents:
        node = node.setdefault(p, {})
    node[leaf] = value


def merge(config: dict[str, Any], part: dict[str, Any]) -> None:
    """Merge the partial config ``part`` into ``config``: tables key by key, values replaced."""
    for key, value in part.items():
        if isinstance(value, dict) and isinstance(config.get(key), dict):
            merge(config[key], value)
        else:
            config[key] = copy.deepcopy(value)


def expand(sweep: Sweep) -> list[RunSpec]:
    """All runs of a sweep, in a stable order (block, grid point, seed)."""
    out: list[RunSpec] = []
    for block in sweep.blocks:
        for combo in itertools.product(*(a.values for a in block.axes)):
            config = copy.deepcopy(block.base)
            point = dict(block.point)
            for axis, value in zip(block.axes, combo, strict=True):
                axis.apply(config, value)
                point[axis.name] = value
            config = canonical_config(block.kind, config)
            out.extend(RunSpec(block.kind, copy.deepcopy(config), s, point) for s in block.seeds)
    return out
