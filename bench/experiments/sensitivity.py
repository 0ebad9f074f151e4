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

from dataclasses import replace

from bench.experiments.paper_sweeps import (
    DEFAULT_MRTA,
    EXTRA,
    LITERAL_ASTAR,
    fig5,
    fig6,
    fig7,
    fig8,
)
from bench.experiments.plan import QUICK_SEEDS, Axis, Block, Sweep, Value

SENSITIVITY_SEEDS = tuple(range(10))
SETTINGS: dict[str, dict[str, Value]] = {
    "collision_delay=1": {"sim.collision_delay": 1},
    "collision_delay=6": {"sim.collision_delay": 6},
    "collision_jitter=0": {"sim.collision_jitter": 0},
    "congestion_delay=1": {"sim.congestion_delay": 1},
    "congestion_delay=6": {"sim.congestion_delay": 6},
    "literal A*": LITERAL_ASTAR,
}
# The points per figure (axis -> values; a figure's other axes keep the verdict values).
POINTS: dict[str, dict[str, tuple[Value, ...]]] = {
    "fig5": {"scheme": ("uncontrolled", "local", "comm ideal"), "K": (10, 60)},
    "fig6": {"D": (5, 25)},
    "fig7": {"S": (1, 2, 10, 20), "K": (10, 60)},
    "fig8": {"C": (1, 8, 60), "K": (60,)},
}
_SWEEPS = {"fig5": fig5, "fig6": fig6, "fig7": fig7, "fig8": fig8}


def _blocks(figure: str, quick: bool, mrta: str) -> list[Block]:
    """The figure's verdict blocks of the main grid (no variant beside it), at POINTS: the
    blocks with the most seeds in the full version, taken from the version asked for."""
    full = _SWEEPS[figure](False, mrta)
    most = max(len(b.seeds) for b in full.blocks)
    picked = [i for i, b in enumerate(full.blocks) if EXTRA not in b.point and len(b.seeds) == most]
    sweep = full if not quick else _SWEEPS[figure](True, mrta)
    return [
        replace(
            b, axes=tuple(replace(a, values=POINTS[figure].get(a.name, a.values)) for a in b.axes)
        )
        for b in (sweep.blocks[i] for i in picked)
    ]


def sensitivity(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    """Every setting x the verdict points of Figs. 5-8 (quick: the first setting, 3 seeds)."""
    names = tuple(SETTINGS)[:1] if quick else tuple(SETTINGS)
    setting = Axis("setting", names, variants={n: SETTINGS[n] for n in names})
    seeds = QUICK_SEEDS if quick else SENSITIVITY_SEEDS
    blocks = tuple(
        replace(b, axes=(setting, *b.axes), seeds=seeds, point={**b.point, "figure": f})
        for f in POINTS
        for b in _blocks(f, quick, mrta)
    )
    return Sweep(
        name="sensitivity",
        title="Sensitivity: the verdict points under the parameters the paper leaves open",
        figure="table",
        blocks=blocks,
        metrics=("makespan", "failed", "uplink_success_rate", "mean_info_age"),
    )
