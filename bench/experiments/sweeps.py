"""The named sweeps: a registry of functions returning a :class:`Sweep`.

Every sweep has a ``full`` version (the paper's setting, 5 seeds) and a ``quick`` one (fewer
points and seeds, shorter SA) that takes at most about 2 minutes on 2 cores. The data model
is :mod:`bench.experiments.plan`; the paper's figure sweeps are in
:mod:`bench.experiments.paper_sweeps`, the gap sweep in :mod:`bench.experiments.gap_sweep`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from bench.experiments.channel_sweep import DEFAULT_CHANNEL, canonical_spec, channel
from bench.experiments.gap_sweep import GAP_METHODS, gap
from bench.experiments.paper_sweeps import (
    DEFAULT_MRTA,
    EXTRA,
    NO_CONTENTION_C,
    SCHEMES,
    episode_mrta,
    fig4,
    fig5,
    fig6,
    fig7,
    fig8,
)
from bench.experiments.plan import SEEDS, Axis, Block, RunSpec, Sweep, expand, set_path
from instances.errors import InputError

__all__ = [  # the data model and the figure sweeps' labels, importable from here too
    "EXTRA",
    "NO_CONTENTION_C",
    "SCHEMES",
    "SWEEPS",
    "Axis",
    "Block",
    "RunSpec",
    "Sweep",
    "expand",
    "for_variant",
    "get_sweep",
    "set_path",
]


def _sensitivity(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    from bench.experiments.sensitivity import sensitivity  # it builds on the figure sweeps

    return sensitivity(quick, mrta)


def smoke(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    """Greedy on generated paper instances: checks the machinery in seconds."""
    ks = (2, 10, 30) if quick else (2, 5, 10, 20, 30, 40, 50, 60)
    return Sweep(
        name="smoke",
        title="Smoke: greedy estimated makespan vs K (no simulator)",
        figure="table",
        blocks=(
            Block(
                "greedy",
                {"instance": {"preset": "paper"}},
                (Axis("K", ks, paths=("instance.agents",)),),
                seeds=(0, 1) if quick else SEEDS,
            ),
        ),
        metrics=("makespan",),
    )


def load(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    """Probe runs (no model): the runner and store under many runs and concurrent sweeps."""
    groups, seeds = (24, 10) if quick else (100, 100)
    return Sweep(
        name="load",
        title="Load: probe runs through the runner and store (value = 2 seed + group)",
        figure="table",
        blocks=(
            Block(
                "probe",
                {"sleep": 0.03 if quick else 0.0},
                (Axis("group", tuple(range(groups)), paths=("offset",)),),
                seeds=tuple(range(seeds)),
            ),
        ),
        metrics=("value",),
    )


SWEEPS: dict[str, tuple[str, Callable[[bool, str], Sweep]]] = {
    "gap": (
        "CP-SAT/MILP optimum, greedy/SA gaps and simulated makespans on the small set; "
        "greedy/SA gaps to the references of the small, medium and paper sets",
        gap,
    ),
    "fig4": ("closed-form and Monte Carlo channel curves (Fig. 4 a-c)", fig4),
    "fig5": ("makespan vs K for 7 schemes (Fig. 5; sigma with S = 1 and S = 2)", fig5),
    "fig6": ("makespan vs interval D, K=60, C=S=1, with tdma and silent bands (Fig. 6)", fig6),
    "fig7": ("makespan for S x K, C=60, D=2, plus downlink=all (Fig. 7)", fig7),
    "fig8": ("makespan for C x K, C up to 240 and a no-contention row (Fig. 8)", fig8),
    "sensitivity": (
        "the verdict points of Figs. 5-8 under each open parameter moved (the extended part)",
        _sensitivity,
    ),
    "channel": (
        "makespan vs K over one channel model (--channel), local and ideal beside",
        channel,
    ),
    "smoke": ("greedy on paper instances: a seconds-long check of the machinery", smoke),
    "load": ("probe runs: the runner and store at 10,000 runs and under concurrent sweeps", load),
}
REPRODUCTION = ("gap", "fig4", "fig5", "fig6", "fig7", "fig8")
EXTENDED = ("sensitivity",)  # the reproduction's extended part (docs/benchmarks.md)


def get_sweep(
    name: str,
    quick: bool = False,
    mrta: str = DEFAULT_MRTA,
    physics: str = "paper",
    methods: tuple[str, ...] | None = None,
    channel_spec: str | None = None,
) -> Sweep:
    """The named sweep's quick or full version; ``mrta`` is the figure sweeps' assignment,
    ``physics="strict"`` puts every simulator episode on the strict floor (variant +strict),
    ``methods`` are the gap sweep's compared methods (registry names or plugins),
    ``channel_spec`` the channel sweep's model (variant +channel=SPEC unless the default)."""
    if name not in SWEEPS:
        raise InputError(f"unknown sweep {name!r}; known: {', '.join(SWEEPS)}", field="NAME")
    if physics not in ("paper", "strict"):
        raise InputError(f"paper or strict, got {physics!r}", field="--physics")
    episode_mrta(mrta, quick)  # checks the name for every sweep, also those without episodes
    from bench.registry import method

    if methods is not None and name != "gap":
        raise InputError(f"applies to the gap sweep, not {name}", field="--methods")
    chosen = tuple(methods) if methods is not None else GAP_METHODS
    for m in chosen:
        method(m, "--methods")
    if channel_spec is not None and name != "channel":
        raise InputError(f"applies to the channel sweep, not {name}", field="--channel")
    spec = canonical_spec(channel_spec or DEFAULT_CHANNEL) if name == "channel" else None
    if name == "gap":
        sweep = gap(quick, mrta, chosen)
    elif spec is not None:
        sweep = channel(quick, mrta, spec)
    else:
        sweep = SWEEPS[name][1](quick, mrta)
    other = mrta != DEFAULT_MRTA and name != "gap"  # the gap sweep has its own assignment
    variant = ("quick" if quick else "full") + (f"+{mrta}" if other else "")
    if physics == "strict":
        sweep, variant = _on_strict_floor(sweep), variant + "+strict"
    if name == "gap" and chosen != GAP_METHODS:
        variant += "+methods=" + ",".join(chosen)
    if spec is not None and spec != canonical_spec(DEFAULT_CHANNEL):
        variant += "+channel=" + spec
    return replace(sweep, variant=variant)


def _on_strict_floor(sweep: Sweep) -> Sweep:
    """Every simulator episode of ``sweep`` on the strict floor."""
    blocks = tuple(
        replace(b, base={**b.base, "sim": {**b.base["sim"], "physics": "strict"}})
        if isinstance(b.base.get("sim"), dict)
        else b
        for b in sweep.blocks
    )
    return replace(sweep, blocks=blocks)


def for_variant(name: str, variant: str) -> Sweep:
    """The sweep as planned under ``variant`` (the report reads the metrics it names)."""
    quick = variant.startswith("quick")
    variant, _, spec = variant.partition("+channel=")
    head, _, listed = variant.partition("+methods=")
    physics = "strict" if "+strict" in head else "paper"
    chosen = tuple(listed.split(",")) if listed else None
    return get_sweep(name, quick, physics=physics, methods=chosen, channel_spec=spec or None)
