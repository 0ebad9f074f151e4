"""Named sweeps, defined as data.

A :class:`Sweep` is a list of :class:`Block` s. A block is one run kind with a base config, a
grid of :class:`Axis` (their product), a tuple of seeds and fixed point labels. Planning a
sweep expands every block into :class:`RunSpec` s: a run's ``config`` is the base with each
axis value written at its dotted paths, and its ``point`` (the labels the report groups by)
is the block's fixed labels plus one label per axis. The point is not part of the run's key,
so an identical run planned by two sweeps (fig5's ``local`` at K=60 and fig6's ``local``
reference) is computed once.

Every sweep has a ``full`` version (the paper's setting, 5 seeds) and a ``quick`` one (fewer
points and seeds, shorter SA) that takes at most about 2 minutes on 2 cores.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bench.experiments.runs import ROOT, file_sha256
from bench.experiments.store import run_key
from instances.build_sets import instance_files
from instances.errors import InputError

Value = Any


@dataclass(frozen=True)
class Axis:
    """One grid dimension. Each value is written at every path in ``paths`` (dotted, into the
    config); or, when ``variants`` is given, each value is a label whose dict of
    ``{dotted path: value}`` is applied."""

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

    def settings(self, value: Value) -> dict[str, Value]:
        if self.variants is not None:
            return self.variants[value]
        return {p: value for p in self.paths}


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


def set_path(config: dict[str, Any], path: str, value: Value) -> None:
    """``set_path(c, "sim.channel.C", 60)`` sets ``c["sim"]["channel"]["C"] = 60``."""
    *parents, leaf = path.split(".")
    node = config
    for p in parents:
        node = node.setdefault(p, {})
    node[leaf] = value


def expand(sweep: Sweep) -> list[RunSpec]:
    """All runs of a sweep, in a stable order (block, grid point, seed)."""
    out: list[RunSpec] = []
    for block in sweep.blocks:
        for combo in itertools.product(*(a.values for a in block.axes)):
            config = copy.deepcopy(block.base)
            point = dict(block.point)
            for axis, value in zip(block.axes, combo, strict=True):
                for path, v in axis.settings(value).items():
                    set_path(config, path, v)
                point[axis.name] = value
            out.extend(RunSpec(block.kind, copy.deepcopy(config), s, point) for s in block.seeds)
    return out


# ====================================================================== the sweeps
PAPER_K = (2, 5, 10, 20, 30, 40, 50, 60)
FIG5_K = (2, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 80, 100)
SEEDS = (0, 1, 2, 3, 4)
QUICK_SEEDS = (0, 1, 2)

# Task assignment inside the episodes: ``sa`` (the default, the paper's own method) runs
# SA/LNS at every batch release, from the previous release's plan with a cooling schedule of
# max(0.25, new / open) of the 919 levels (heuristics.assigners.SAAssigner; 0.04-0.06 s per
# release on the paper preset at K = 60). Its own stop ends it; the wall-clock limit is set
# far above that so it never binds -- a binding wall-clock stop would make a run depend on
# the machine's load. Quick versions cap it at 100 iterations per release. ``greedy`` is the
# deterministic, cheaper alternative (--mrta greedy).
GAP_METHODS = ("greedy", "sa")
DEFAULT_MRTA = "sa"
GAP_MRTA: dict[str, Any] = {"mrta": "sa", "mrta_time_limit": 30.0}


def episode_mrta(choice: str, quick: bool) -> dict[str, Any]:
    """SimConfig fields for the figure sweeps' task assignment (see the comment above); any
    method with an online assigner (a plugin too) is passed on by name."""
    from bench.registry import online_method

    online_method(choice, "--mrta")  # an unknown name or an offline-only method fails here
    if choice != "sa":
        return {"mrta": choice}
    if quick:
        return {"mrta": "sa", "mrta_iterations": 100, "mrta_time_limit": 60.0}
    return {"mrta": "sa", "mrta_time_limit": 60.0}


SCHEMES: dict[str, dict[str, Value]] = {
    "uncontrolled": {"sim.scheme": "uncontrolled"},
    "local": {"sim.scheme": "local"},
    "comm ideal": {"sim.scheme": "comm"},
    "comm sigma=0.1": {"sim.scheme": "comm", "sim.sigma": 0.1},
    "comm sigma=0.3": {"sim.scheme": "comm", "sim.sigma": 0.3},
    # The paper credits multi-link duplication for the robustness to sigma: the same errors
    # with each packet sent on S = 2 channels (a packet is lost only if both copies are).
    "comm sigma=0.1 S=2": {"sim.scheme": "comm", "sim.sigma": 0.1, "sim.select": 2},
    "comm sigma=0.3 S=2": {"sim.scheme": "comm", "sim.sigma": 0.3, "sim.select": 2},
}
# Reference bands of Figs. 6 and 8 (docs/channel.md, mode=): silent = no uplink ever
# succeeds (the comm scheme's fallback alone); tdma = contention-free delivery every D slots.
SILENT: dict[str, Value] = {"sim.scheme": "comm", "sim.channel": {"mode": "silent"}}
# A block whose point has EXTRA is a variant beside the figure's grid (another reading of
# the paper); the report shows it as its own table or reference line.
EXTRA = "extra"


def _sim(quick: bool, mrta: str, **fields: Value) -> dict[str, Any]:
    base = GAP_MRTA if mrta == "gap" else episode_mrta(mrta, quick)
    return {**base, **fields}


def _paper(quick: bool) -> dict[str, Any]:
    return {"preset": "paper"}


def small_set(quick: bool) -> list[dict[str, Any]]:
    """Instance specs of the shipped ``small`` set (or generated stand-ins if it is absent)."""
    folder = ROOT / "instances" / "sets" / "small"
    files = instance_files(folder) if folder.is_dir() else []
    if files:
        chosen = files[:: max(1, len(files) // 4)][:4] if quick else files
        return [{"file": str(p.relative_to(ROOT)), "sha256": file_sha256(p)} for p in chosen]
    ks, seeds = ((2, 3), (0,)) if quick else ((2, 3, 4), (0, 1, 2))
    return [{"preset": "small", "agents": k, "seed": s, "lines": 3} for k in ks for s in seeds]


def _case_label(spec: dict[str, Any]) -> str:
    if "file" in spec:
        return Path(spec["file"]).stem
    return f"small-k{spec['agents']}-s{spec['seed']}"


def gap(quick: bool, mrta: str = DEFAULT_MRTA, methods: tuple[str, ...] = GAP_METHODS) -> Sweep:
    cases = small_set(quick)
    case_axis = Axis(
        "instance",
        tuple(_case_label(c) for c in cases),
        variants={_case_label(c): {"instance": c} for c in cases},
    )
    exact = {"threads": 1, "time_limit": 10.0 if quick else 30.0}
    milp = {"threads": 1, "time_limit": 20.0 if quick else 60.0}
    sa = {"time_limit": None, "iterations": 500 if quick else None}  # no wall-clock stop
    heuristic = {
        "stage": "heuristic",
        "cpsat": exact,
        "methods": {m: (sa if m == "sa" else {}) for m in methods},
        "replay_exact": True,
        "schemes": ["uncontrolled", "local", "comm"],
        "sim": _sim(quick, "gap"),
    }
    return Sweep(
        name="gap",
        title="Gap to optimal on the small set",
        figure="gap",
        blocks=(
            Block(
                "gap",
                {"stage": "exact", "cpsat": exact, "milp": milp},
                (case_axis,),
                seeds=(0,),
                point={"stage": "exact"},
            ),
            Block(
                "gap",
                heuristic,
                (case_axis,),
                seeds=(0,) if quick else SEEDS[:3],
                point={"stage": "heuristic"},
            ),
        ),
        metrics=(
            "n_agents",
            "n_tasks",
            "cpsat_makespan",
            "cpsat_bound",
            "cpsat_time_s",
            "milp_makespan",
            "milp_bound",
            "milp_time_s",
            *(f"{m}_{x}" for m in methods for x in ("makespan", "gap", "time_s")),
            "sim_uncontrolled_makespan",
            "sim_local_makespan",
            "sim_comm_makespan",
            "sim_comm_exact_makespan",
            "cpsat_valid",
            "milp_valid",
            *(f"{m}_valid" for m in methods),
        ),
        methods=methods,
    )


def fig4(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    ks_a = (
        (1, 2, 5, 10, 20, 30, 40, 60, 80, 100)
        if quick
        else (1, 2, 3, 5, 8, 10, 15, 20, 25, 30, 40, 50, 60, 70, 80, 90, 100)
    )
    ks_bc = (
        (1, 10, 20, 40, 60, 72, 100, 150)
        if quick
        else (1, 5, 10, 20, 30, 40, 50, 60, 65, 70, 72, 75, 80, 90, 100, 120, 150)
    )
    seeds = (0,) if quick else SEEDS
    slots = 2000 if quick else 10000
    k_axis_a = Axis("K", ks_a, paths=("agents",))
    k_axis_bc = Axis("K", ks_bc, paths=("agents",))
    return Sweep(
        name="fig4",
        title="Fig. 4: uplink success and throughput (closed form and Monte Carlo)",
        figure="fig4",
        blocks=(
            Block(
                "channel",
                {"channel": {"C": 1, "S": 1}, "mc_slots": slots},
                (
                    Axis(
                        "D",
                        (1, 2, 5, 10, 20) if quick else (1, 2, 5, 10, 20, 50, 100),
                        paths=("channel.D",),
                    ),
                    k_axis_a,
                ),
                seeds,
                point={"panel": "a"},
            ),
            Block(
                "channel",
                {"channel": {"C": 60, "D": 2}, "mc_slots": slots},
                (
                    Axis("S", (1, 2, 3, 4) if quick else (1, 2, 3, 4, 5, 10), paths=("channel.S",)),
                    k_axis_bc,
                ),
                seeds,
                point={"panel": "bc"},
            ),
        ),
        metrics=("p_success", "throughput", "mc_p_success", "mc_throughput"),
    )


def fig5(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    ks = (2, 5, 10, 20, 30, 40, 60, 100) if quick else FIG5_K
    schemes = tuple(SCHEMES)
    return Sweep(
        name="fig5",
        title="Fig. 5: makespan vs number of AGVs K",
        figure="fig5",
        blocks=(
            Block(
                "episode",
                {"instance": _paper(quick), "sim": _sim(quick, mrta)},
                (
                    Axis("scheme", schemes, variants=SCHEMES),
                    Axis("K", ks, paths=("instance.agents",)),
                ),
                seeds=QUICK_SEEDS if quick else SEEDS,
            ),
        ),
        metrics=("makespan", "failed", "collisions", "congestion_events", "replans", "runtime_s"),
    )


def _comm_channel(quick: bool, mrta: str, c: int, s: int, d: int) -> dict[str, Any]:
    return {
        "instance": _paper(quick),
        "sim": _sim(quick, mrta, scheme="comm", channel={"C": c, "S": s, "D": d}),
    }


def fig6(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    ds = (1, 5, 10, 25, 50) if quick else (1, 2, 5, 10, 15, 20, 25, 30, 40, 50)
    seeds = QUICK_SEEDS if quick else SEEDS
    base = _comm_channel(quick, mrta, 1, 1, 1)
    base["instance"]["agents"] = 60
    tdma = copy.deepcopy(base)
    tdma["sim"]["channel"] = {"mode": "tdma", "D": 1}
    ref = {"instance": {**_paper(quick), "agents": 60}, "sim": _sim(quick, mrta)}
    d_axis = Axis("D", ds, paths=("sim.channel.D",))
    refs = {**{k: SCHEMES[k] for k in ("local", "comm ideal")}, "comm silent": SILENT}
    return Sweep(
        name="fig6",
        title="Fig. 6: makespan vs communication interval D (K=60, C=S=1)",
        figure="fig6",
        blocks=(
            Block("episode", base, (d_axis,), seeds, point={"scheme": "comm"}),
            Block("episode", tdma, (d_axis,), seeds, point={"scheme": "comm tdma"}),
            Block("episode", ref, (Axis("scheme", tuple(refs), variants=refs),), seeds),
        ),
        metrics=("makespan", "failed", "uplink_success_rate", "mean_info_age", "collisions"),
    )


def _channel_by_k(
    name: str, title: str, axis: Axis, base: dict[str, Any], quick: bool, *extras: Block
) -> Sweep:
    """Fig. 7 and Fig. 8: comm over a contention channel, one channel parameter x K."""
    ks = (10, 30, 60) if quick else PAPER_K
    return Sweep(
        name=name,
        title=title,
        figure=name,
        blocks=(
            Block(
                "episode",
                base,
                (axis, Axis("K", ks, paths=("instance.agents",))),
                seeds=QUICK_SEEDS if quick else SEEDS,
                point={"scheme": "comm"},
            ),
            *extras,
        ),
        metrics=("makespan", "failed", "uplink_success_rate", "mean_info_age"),
    )


def fig7(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    ss = (1, 2, 10) if quick else (1, 2, 5, 10, 20, 30)
    s_axis = Axis("S", ss, paths=("sim.channel.S",))
    base = _comm_channel(quick, mrta, 60, 1, 2)
    # The broadcast-to-all reading of the downlink ("AP broadcasts the current congestion
    # map"), at the two K the garbled sentence can mean.
    everyone = copy.deepcopy(base)
    everyone["sim"]["channel"]["downlink"] = "all"
    broadcast = Block(
        "episode",
        everyone,
        (s_axis, Axis("K", (10, 60), paths=("instance.agents",))),
        seeds=QUICK_SEEDS if quick else SEEDS,
        point={"scheme": "comm", EXTRA: "downlink=all"},
    )
    title = "Fig. 7: makespan vs selected channels S and K (C=60, D=2)"
    return _channel_by_k("fig7", title, s_axis, base, quick, broadcast)


# Fig. 8's no-contention row: C at the documented maximum, so that with K <= 60 AGVs
# sending every other slot a copy collides with probability below 0.3%.
NO_CONTENTION_C = 10_000


def fig8(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    cs = (1, 10, 60, 240) if quick else (1, 2, 4, 6, 8, 10, 20, 40, 60, 120, 240)
    return _channel_by_k(
        "fig8",
        "Fig. 8: makespan vs available channels C and K (S=1, D=2)",
        Axis("C", (*cs, NO_CONTENTION_C), paths=("sim.channel.C",)),
        _comm_channel(quick, mrta, 1, 1, 2),
        quick,
    )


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
    "gap": ("CP-SAT/MILP optimum, greedy/SA gaps and simulated makespans on the small set", gap),
    "fig4": ("closed-form and Monte Carlo channel curves (Fig. 4 a-c)", fig4),
    "fig5": ("makespan vs K for 7 schemes (Fig. 5; sigma with S = 1 and S = 2)", fig5),
    "fig6": ("makespan vs interval D, K=60, C=S=1, with tdma and silent bands (Fig. 6)", fig6),
    "fig7": ("makespan for S x K, C=60, D=2, plus downlink=all (Fig. 7)", fig7),
    "fig8": ("makespan for C x K, C up to 240 and a no-contention row (Fig. 8)", fig8),
    "smoke": ("greedy on paper instances: a seconds-long check of the machinery", smoke),
    "load": ("probe runs: the runner and store at 10,000 runs and under concurrent sweeps", load),
}
REPRODUCTION = ("gap", "fig4", "fig5", "fig6", "fig7", "fig8")


def get_sweep(
    name: str,
    quick: bool = False,
    mrta: str = DEFAULT_MRTA,
    physics: str = "paper",
    methods: tuple[str, ...] | None = None,
) -> Sweep:
    """The named sweep's quick or full version; ``mrta`` is the figure sweeps' assignment,
    ``physics="strict"`` puts every simulator episode on the strict floor (variant +strict),
    ``methods`` are the gap sweep's compared methods (registry names or plugins)."""
    if name not in SWEEPS:
        raise InputError(f"unknown sweep {name!r}; known: {', '.join(SWEEPS)}", field="NAME")
    if physics not in ("paper", "strict"):
        raise InputError(f"paper or strict, got {physics!r}", field="--physics")
    episode_mrta(mrta, quick)  # checks the name for every sweep, also those without episodes
    from dataclasses import replace

    from bench.registry import method

    episode_mrta(mrta, quick)  # every sweep checks its --mrta, used or not
    if methods is not None and name != "gap":
        raise InputError(f"applies to the gap sweep, not {name}", field="--methods")
    chosen = tuple(methods) if methods is not None else GAP_METHODS
    for m in chosen:
        method(m, "--methods")
    sweep = gap(quick, mrta, chosen) if name == "gap" else SWEEPS[name][1](quick, mrta)
    other = mrta != DEFAULT_MRTA and name != "gap"  # the gap sweep has its own assignment
    variant = ("quick" if quick else "full") + (f"+{mrta}" if other else "")
    if physics == "strict":
        blocks = tuple(
            replace(b, base={**b.base, "sim": {**b.base["sim"], "physics": "strict"}})
            if isinstance(b.base.get("sim"), dict)
            else b
            for b in sweep.blocks
        )
        sweep, variant = replace(sweep, blocks=blocks), variant + "+strict"
    if name == "gap" and chosen != GAP_METHODS:
        variant += "+methods=" + ",".join(chosen)
    return replace(sweep, variant=variant)


def for_variant(name: str, variant: str) -> Sweep:
    """The sweep as planned under ``variant`` (the report reads the metrics it names)."""
    quick = variant.startswith("quick")
    head, _, listed = variant.partition("+methods=")
    physics = "strict" if "+strict" in head else "paper"
    chosen = tuple(listed.split(",")) if listed else None
    return get_sweep(name, quick=quick, physics=physics, methods=chosen)
