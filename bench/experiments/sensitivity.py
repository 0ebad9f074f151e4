"""The sensitivity sweep: the verdict points of Figs. 5-8 rerun with each parameter the paper
leaves open moved to an end of its plausible range (``agvbench sweep sensitivity``, the
extended part of the reproduction).

Each setting changes one choice of ours (docs/simulator.md): the collision freeze
(``collision_delay``, default 3; 0 makes local livelock), its jitter (``collision_jitter``,
default 2; only 0, the time budget has no room for 4), the congestion stop
(``congestion_delay``, default 3), and the A* settings (the paper's literal Manhattan h with
the penalty at M >= kappa_star instead of our exact h with count_self). The start-cell rule
(docs/model.md section 9) acts only past the 78 free cells of the paper floor, and every
verdict point has K <= 60, so no setting of it is needed. Every run is labelled with its
``figure`` and ``setting``; the report judges each claim on each setting's runs with the same
code as the default physics (:mod:`bench.report.sensitivity`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from bench.experiments.paper_sweeps import EXTRA, FALLBACK, LITERAL, LITERAL_ASTAR
from bench.experiments.plan import QUICK_SEEDS, Axis, Block, Sweep, Value

SENSITIVITY_SEEDS = tuple(range(10))
# Points read only by the trend rows (K = 2, the start of the fall): 6 seeds, enough for the
# report to keep them (more than half the 10 of the verdict points, bench.report.verdicts.cube)
# at 40% less cost; the trend tests then pair over those 6 seeds.
TREND_SEEDS = tuple(range(6))
SETTINGS: dict[str, dict[str, Value]] = {
    "collision_delay=1": {"sim": {"collision_delay": 1}},
    "collision_delay=6": {"sim": {"collision_delay": 6}},
    "collision_jitter=0": {"sim": {"collision_jitter": 0}},
    "congestion_delay=1": {"sim": {"congestion_delay": 1}},
    "congestion_delay=6": {"sim": {"congestion_delay": 6}},
    LITERAL: {"sim": dict(LITERAL_ASTAR)},
}
# The points per figure (axis -> values): each verdict block of the figure (its variants
# beside the grid too, but the literal A*, a setting here) keeps those of its own verdict values
# that are listed, so a variant keeps its own K. They are the points the verdict rows read
# (bench/report/claims*.py): Fig. 5 every scheme (the sigma and S = 2 rows read the sigma
# curves) and Fig. 7 every S listed, each at 3 or more K from 2 to 60 for the trend rows (a
# fall to K* and a rise after it; Fig. 5's K = 40 left out: its verdict grid then matches
# Fig. 7's); Fig. 6's contention curve at the D grid of the D* row. NARROW cuts a curve to the
# points its own rows read, TREND_ONLY gets TREND_SEEDS (docs/results/sweeps.md: the cost).
POINTS: dict[str, dict[str, tuple[Value, ...]]] = {
    "fig5": {"K": (2, 10, 20, 60)},
    "fig6": {"D": (2, 5, 25, 60, 150)},
    "fig7": {"S": (1, 2, 10, 20), "K": (2, 10, 20, 60)},
    "fig8": {"C": (1, 8, 60), "K": (60,)},
}
# (figure, the block's scheme) -> axis -> values: Fig. 6's fallback row reads D = 25, the
# reservation row tdma at the D it shares with contention (5 and 25 here)
NARROW: dict[tuple[str, str], dict[str, tuple[Value, ...]]] = {
    ("fig6", "comm tdma"): {"D": (5, 25)},
    ("fig6", f"comm {FALLBACK}"): {"D": (25,)},
}
TREND_ONLY: dict[str, tuple[str, tuple[Value, ...]]] = {"fig5": ("K", (2,)), "fig7": ("K", (2,))}
Figures = Callable[[str, bool], Sweep]  # a figure sweep (fig5 ... fig8) by name, quick or full


def _blocks(figure: str, quick: bool, figures: Figures) -> list[Block]:
    """The figure's verdict blocks (the blocks with the most seeds in the full version; its
    literal-A* variant left out, a setting of this sweep) at POINTS, taken from the version
    asked for."""
    full = figures(figure, False)
    most = max(len(b.seeds) for b in full.blocks)
    picked = [
        i
        for i, b in enumerate(full.blocks)
        if b.point.get(EXTRA) != LITERAL and len(b.seeds) == most
    ]
    sweep = full if not quick else figures(figure, True)
    out = []
    for i in picked:
        wanted = {
            **POINTS[figure],
            **NARROW.get((figure, str(full.blocks[i].point.get("scheme"))), {}),
        }
        axes = tuple(
            replace(a, values=tuple(v for v in wanted[a.name] if v in f.values))
            if a.name in wanted
            else a
            for a, f in zip(sweep.blocks[i].axes, full.blocks[i].axes, strict=True)
        )
        out.append(replace(sweep.blocks[i], axes=axes))
    return out


def _seeded(figure: str, block: Block, seeds: tuple[int, ...]) -> list[Block]:
    """``block`` with ``seeds``, its TREND_ONLY values split off with TREND_SEEDS."""
    axis, few = TREND_ONLY.get(figure, ("", ()))
    at = next((j for j, a in enumerate(block.axes) if a.name == axis), None)
    if at is None or seeds != SENSITIVITY_SEEDS or not set(few) & set(block.axes[at].values):
        return [replace(block, seeds=seeds)]
    vals = block.axes[at].values

    def part(keep: tuple[Value, ...], s: tuple[int, ...]) -> Block:
        axes = (*block.axes[:at], replace(block.axes[at], values=keep), *block.axes[at + 1 :])
        return replace(block, axes=axes, seeds=s)

    rest = tuple(v for v in vals if v not in few)
    return [
        part(tuple(v for v in vals if v in few), TREND_SEEDS),
        *([part(rest, seeds)] if rest else []),
    ]


def sensitivity(quick: bool, figures: Figures) -> Sweep:
    """Every setting x the verdict points of Figs. 5-8 (``figures``, the experiment files';
    quick: the first setting, 3 seeds)."""
    names = tuple(SETTINGS)[:1] if quick else tuple(SETTINGS)
    setting = Axis("setting", names, variants={n: SETTINGS[n] for n in names})
    seeds = QUICK_SEEDS if quick else SENSITIVITY_SEEDS
    blocks = tuple(
        replace(p, axes=(setting, *p.axes), point={**p.point, "figure": f})
        for f in POINTS
        for b in _blocks(f, quick, figures)
        for p in _seeded(f, b, seeds)
    )
    return Sweep(
        name="sensitivity",
        title="Sensitivity: the verdict points under the parameters the paper leaves open",
        figure="table",
        blocks=blocks,
        metrics=("makespan", "failed", "uplink_success_rate", "mean_info_age"),
    )
