"""The named sweeps: experiment files shipped with the package (``named/*.toml``, the format
of :mod:`bench.experiments.files`), and the command line's variants of any experiment.

Every named sweep has a ``full`` version (the paper's setting, 5 seeds) and a ``quick`` one
(fewer points and seeds, shorter SA) that takes at most about 2 minutes on 2 cores. A user's
experiment file goes through the same :func:`build` (``agvbench sweep --config FILE``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from bench.experiments import files
from bench.experiments.canonical import flatten_sim
from bench.experiments.channel_sweep import DEFAULT_CHANNEL, canonical_spec
from bench.experiments.paper_sweeps import (
    ASSIGNMENT_FIELDS,
    DEFAULT_MRTA,
    EXTRA,
    NO_CONTENTION_C,
    SCHEMES,
    episode_mrta,
)
from bench.experiments.plan import SEEDS, Axis, Block, RunSpec, Sweep, expand, set_path
from bench.experiments.sensitivity import sensitivity
from bench.registry import method
from instances.errors import InputError

__all__ = [  # the data model and the figure sweeps' labels, importable from here too
    "EXTRA",
    "NO_CONTENTION_C",
    "SCHEMES",
    "SEEDS",
    "SWEEPS",
    "Axis",
    "Block",
    "RunSpec",
    "Sweep",
    "build",
    "expand",
    "for_variant",
    "get_sweep",
    "set_path",
]


def _named(name: str, quick: bool, mrta: str | None = None) -> Sweep:
    return get_sweep(name, quick, mrta)


def _registry() -> dict[str, tuple[str, Callable[[bool, str | None], Sweep]]]:
    out: dict[str, tuple[str, Callable[[bool, str | None], Sweep]]] = {}
    for name in files.named_names():
        head = files.header(files.named_file(name))
        out[name] = (head.description or head.title, functools.partial(_named, name))
        if name == "fig8":  # the extended part beside the figures it is built from
            out["sensitivity"] = (SENSITIVITY, functools.partial(_named, "sensitivity"))
    return out


SENSITIVITY = "the verdict points of Figs. 5-8 under each open parameter moved (the extended part)"
SWEEPS = _registry()  # name -> (description, (quick, mrta) -> Sweep)
REPRODUCTION = ("gap", "fig4", "fig5", "fig6", "fig7", "fig8")
EXTENDED = ("sensitivity",)  # the reproduction's extended part (docs/benchmarks.md)


def get_sweep(
    name: str,
    quick: bool = False,
    mrta: str | None = None,
    physics: str = "paper",
    methods: tuple[str, ...] | None = None,
    channel_spec: str | None = None,
) -> Sweep:
    """The named sweep's quick or full version (see :func:`build` for the options). The
    sensitivity sweep is built from the figure files' verdict blocks
    (:mod:`bench.experiments.sensitivity`)."""
    if name not in SWEEPS:
        raise InputError(f"unknown sweep {name!r}; known: {', '.join(SWEEPS)}", field="NAME")
    if name == "sensitivity":
        if methods is not None or channel_spec is not None:
            flag, owner = ("--methods", "gap") if methods is not None else ("--channel", "channel")
            raise InputError(f"applies to the {owner} sweep, not sensitivity", field=flag)
        sweep = sensitivity(quick, lambda f, q: get_sweep(f, q, mrta))
        variant = ("quick" if quick else "full") + (f"+{mrta}" if mrta not in (None, "sa") else "")
        if physics == "strict":
            sweep, variant = _on_strict_floor(sweep), variant + "+strict"
        elif physics != "paper":
            raise InputError(f"paper or strict, got {physics!r}", field="--physics")
        return replace(sweep, variant=variant)
    return build(files.named_file(name), quick, mrta, physics, methods, channel_spec)


def build(
    path: Path,
    quick: bool = False,
    mrta: str | None = None,
    physics: str = "paper",
    methods: tuple[str, ...] | None = None,
    channel_spec: str | None = None,
) -> Sweep:
    """The experiment file at ``path`` in its quick or full version: ``mrta`` replaces the
    task assignment of its episodes, ``physics="strict"`` puts every simulator episode on
    the strict floor (variant +strict), ``methods`` are a gap experiment's compared methods
    (registry names or plugins), ``channel_spec`` its ``channel`` parameter (variant
    +channel=SPEC unless the default)."""
    if physics not in ("paper", "strict"):
        raise InputError(f"paper or strict, got {physics!r}", field="--physics")
    if mrta is not None:
        episode_mrta(mrta, quick)  # checks the name for every sweep, also those without episodes
    head = files.header(path)
    if methods is not None and not head.methods:
        raise InputError(f"applies to the gap sweep, not {head.name}", field="--methods")
    for m in methods or ():
        method(m, "--methods")
    if channel_spec is not None and "channel" not in head.parameters:
        raise InputError(f"applies to the channel sweep, not {head.name}", field="--channel")
    params = {}
    if "channel" in head.parameters:
        params["channel"] = canonical_spec(channel_spec or DEFAULT_CHANNEL)
    sweep = files.load(path, quick, params, methods)
    variant = sweep.variant
    has_gap = any(b.kind == "gap" for b in sweep.blocks)
    if mrta is not None:
        sweep = _with_assignment(sweep, mrta, quick)
        variant += f"+{mrta}" if mrta != DEFAULT_MRTA and not has_gap else ""
    if physics == "strict":
        sweep, variant = _on_strict_floor(sweep), variant + "+strict"
    if methods is not None and tuple(methods) != tuple(head.methods):
        variant += "+methods=" + ",".join(methods)
    if params.get("channel", canonical_spec(DEFAULT_CHANNEL)) != canonical_spec(DEFAULT_CHANNEL):
        variant += "+channel=" + params["channel"]
    return replace(sweep, variant=variant)


def _with_assignment(sweep: Sweep, mrta: str, quick: bool) -> Sweep:
    """Every episode of ``sweep`` assigns tasks with ``mrta`` (:func:`episode_mrta`)."""
    fields = episode_mrta(mrta, quick)

    def assign(b: Block) -> Block:
        if b.kind != "episode" or not isinstance(b.base.get("sim"), dict):
            return b
        sim = {k: v for k, v in flatten_sim(b.base["sim"]).items() if k not in ASSIGNMENT_FIELDS}
        return replace(b, base={**b.base, "sim": {**sim, **fields}})

    return replace(sweep, blocks=tuple(assign(b) for b in sweep.blocks))


def _on_strict_floor(sweep: Sweep) -> Sweep:
    """Every simulator episode of ``sweep`` on the strict floor; blocks of the comm scheme's
    local fallback are left out (it is defined for paper physics only: SimConfig refuses)."""

    def strict(b: Block) -> Block | None:
        if not isinstance(b.base.get("sim"), dict):
            return b
        sim = flatten_sim(b.base["sim"])
        chan = sim.get("channel")
        if sim.get("fallback") == "local" or (
            isinstance(chan, dict) and chan.get("fallback") == "local"
        ):
            return None
        return replace(b, base={**b.base, "sim": {**sim, "physics": "strict"}})

    blocks = tuple(s for s in (strict(b) for b in sweep.blocks) if s is not None)
    return replace(sweep, blocks=blocks)


def for_variant(name: str, variant: str) -> Sweep:
    """The sweep as planned under ``variant`` (the report reads the metrics it names)."""
    quick = variant.startswith("quick")
    variant, _, spec = variant.partition("+channel=")
    head, _, listed = variant.partition("+methods=")
    physics = "strict" if "+strict" in head else "paper"
    chosen = tuple(listed.split(",")) if listed else None
    return get_sweep(name, quick, physics=physics, methods=chosen, channel_spec=spec or None)
