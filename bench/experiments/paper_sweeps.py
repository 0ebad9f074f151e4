"""The paper's figure sweeps (Figs. 4-8): channel curves and simulated episodes.

Each function returns the quick or full :class:`~bench.experiments.plan.Sweep` of one figure;
``mrta`` is the task assignment inside the episodes (see :func:`episode_mrta`).
"""

from __future__ import annotations

import copy
from dataclasses import replace
from typing import Any

from bench.experiments.plan import QUICK_SEEDS, SEEDS, Axis, Block, Sweep, Value

PAPER_K = (2, 5, 10, 20, 30, 40, 50, 60)
FIG5_K = (2, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 80, 100)

# Task assignment inside the episodes: ``sa`` (the default, the paper's own method) runs
# SA/LNS at every batch release, from the previous release's plan with a cooling schedule of
# max(0.25, new / open) of the 919 levels (heuristics.assigners.SAAssigner; 0.04-0.06 s per
# release on the paper preset at K = 60). Its own stop ends it; the wall-clock limit is set
# far above that so it never binds -- a binding wall-clock stop would make a run depend on
# the machine's load. Quick versions cap it at 100 iterations per release. ``greedy`` is the
# deterministic, cheaper alternative (--mrta greedy).
DEFAULT_MRTA = "sa"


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

# The verdict rows (bench/report/claims*.py) are paired tests over VERDICT_SEEDS at the
# points below; the rest of each figure's grid keeps SEEDS (it draws the figure only). A
# claim uses the points with the most seeds, so the quick versions (QUICK_SEEDS everywhere)
# are judged the same way.
VERDICT_SEEDS = tuple(range(20))
VERDICT_K5 = (2, 10, 20, 40, 60)  # Fig. 5, every scheme
VERDICT_D6 = (2, 5, 25, 60, 150)  # Fig. 6, contention, tdma and fallback=local
VERDICT_K7 = (2, 10, 20, 60)  # Fig. 7, every S
VERDICT_C8, VERDICT_K8 = (1, 8, 60), (20, 40, 60)  # Fig. 8 within the paper's C <= 60
# The paper's literal A* (docs/simulator.md): Manhattan h, penalty at M >= kappa_star.
LITERAL_ASTAR: dict[str, Value] = {"sim.astar_heuristic": "manhattan", "sim.count_self": False}
LITERAL = "literal A*"
# The paper's fallback (sim.channel_config, fallback=local): a stale map makes an AGV reason
# as the local scheme.
FALLBACK = "fallback=local"


def at(block: Block, seeds: tuple[int, ...], **values: tuple[Value, ...]) -> Block:
    """``block`` over ``seeds`` with the named axes cut to ``values`` (the verdict points);
    runs it shares with the grid are computed once (same config and seed, same point)."""
    axes = tuple(replace(a, values=values.get(a.name, a.values)) for a in block.axes)
    return replace(block, axes=axes, seeds=seeds)


def verdict_seeds(quick: bool) -> tuple[int, ...]:
    return QUICK_SEEDS if quick else VERDICT_SEEDS


def _sim(quick: bool, mrta: str, **fields: Value) -> dict[str, Any]:
    return {**episode_mrta(mrta, quick), **fields}


def _paper(quick: bool) -> dict[str, Any]:
    return {"preset": "paper"}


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
    base = {"instance": _paper(quick), "sim": _sim(quick, mrta)}
    k_axis = Axis("K", ks, paths=("instance.agents",))
    grid = Block(
        "episode",
        base,
        (Axis("scheme", tuple(SCHEMES), variants=SCHEMES), k_axis),
        seeds=QUICK_SEEDS if quick else SEEDS,
    )
    literal = {s: {**SCHEMES[s], **LITERAL_ASTAR} for s in ("local", "comm ideal")}
    paper_astar = Block(
        "episode",
        base,
        (Axis("scheme", tuple(literal), variants=literal), k_axis),
        point={EXTRA: LITERAL},
    )
    vs = verdict_seeds(quick)
    return Sweep(
        name="fig5",
        title="Fig. 5: makespan vs number of AGVs K",
        figure="fig5",
        blocks=(
            grid,
            at(grid, vs, K=VERDICT_K5),
            at(paper_astar, vs, K=(60,)),
        ),
        metrics=("makespan", "failed", "collisions", "congestion_events", "replans", "runtime_s"),
    )


def _comm_channel(quick: bool, mrta: str, c: int, s: int, d: int) -> dict[str, Any]:
    return {
        "instance": _paper(quick),
        "sim": _sim(quick, mrta, scheme="comm", channel={"C": c, "S": s, "D": d}),
    }


def fig6(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    ds = (1, 5, 10, 25, 50) if quick else (1, 2, 5, 10, 20, 25, 40, 50, 60, 80, 100, 150)
    seeds = QUICK_SEEDS if quick else SEEDS
    base = _comm_channel(quick, mrta, 1, 1, 1)
    base["instance"]["agents"] = 60
    tdma = copy.deepcopy(base)
    tdma["sim"]["channel"] = {"mode": "tdma", "D": 1}
    ref = {"instance": {**_paper(quick), "agents": 60}, "sim": _sim(quick, mrta)}
    d_axis = Axis("D", ds, paths=("sim.channel.D",))
    refs = {**{k: SCHEMES[k] for k in ("local", "comm ideal")}, "comm silent": SILENT}
    curves = [
        Block("episode", base, (d_axis,), seeds, point={"scheme": "comm"}),
        Block("episode", tdma, (d_axis,), seeds, point={"scheme": "comm tdma"}),
    ]
    back = copy.deepcopy(base)
    back["sim"]["channel"]["fallback"] = "local"
    curves.append(Block("episode", back, (d_axis,), seeds, point={"scheme": f"comm {FALLBACK}"}))
    local = Block("episode", ref, (Axis("scheme", ("local",), variants=refs),))
    vs, vd = verdict_seeds(quick), VERDICT_D6 if not quick else (5, 25)
    return Sweep(
        name="fig6",
        title="Fig. 6: makespan vs communication interval D (K=60, C=S=1)",
        figure="fig6",
        blocks=(
            *curves,
            Block("episode", ref, (Axis("scheme", tuple(refs), variants=refs),), seeds),
            *(at(b, vs, D=vd) for b in curves),
            at(local, vs),
        ),
        metrics=("makespan", "failed", "uplink_success_rate", "mean_info_age", "collisions"),
    )


def _channel_by_k(
    name: str, title: str, axis: Axis, base: dict[str, Any], quick: bool, *verdict: Block
) -> Sweep:
    """Fig. 7 and Fig. 8: comm over a contention channel, one channel parameter x K, and the
    blocks ``verdict(grid)`` adds (verdict points, variants beside the grid)."""
    ks = (10, 30, 60) if quick else PAPER_K
    grid = Block(
        "episode",
        base,
        (axis, Axis("K", ks, paths=("instance.agents",))),
        seeds=QUICK_SEEDS if quick else SEEDS,
        point={"scheme": "comm"},
    )
    return Sweep(
        name=name,
        title=title,
        figure=name,
        blocks=(grid, *verdict),
        metrics=("makespan", "failed", "uplink_success_rate", "mean_info_age"),
    )


def _variant(block: Block, label: str, sim: dict[str, Any], **values: tuple[Value, ...]) -> Block:
    """``block`` with ``sim`` merged into its episodes' sim config, labelled EXTRA = label."""
    base = copy.deepcopy(block.base)
    for key, value in sim.items():
        if isinstance(value, dict):
            base["sim"][key] = {**base["sim"].get(key, {}), **value}
        else:
            base["sim"][key] = value
    return at(replace(block, base=base, point={**block.point, EXTRA: label}), block.seeds, **values)


def fig7(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    ss = (1, 2, 10) if quick else (1, 2, 5, 10, 20, 30)
    s_axis = Axis("S", ss, paths=("sim.channel.S",))
    base = _comm_channel(quick, mrta, 60, 1, 2)
    vs = verdict_seeds(quick)
    k_axis = Axis("K", (10, 60), paths=("instance.agents",))
    one = Block("episode", base, (s_axis, k_axis), vs, point={"scheme": "comm"})
    # The broadcast-to-all reading of the downlink ("AP broadcasts the current congestion
    # map"), at the two K the garbled sentence can mean; the paper's fallback; the literal
    # A* around S = 10 at K = 60.
    variants = [_variant(one, "downlink=all", {"channel": {"downlink": "all"}})]
    variants.append(_variant(one, FALLBACK, {"channel": {"fallback": "local"}}, K=(60,)))
    literal = {k.removeprefix("sim."): v for k, v in LITERAL_ASTAR.items()}
    near10 = tuple(s for s in ss if 5 <= s <= 20) if not quick else ss
    variants.append(_variant(one, LITERAL, literal, S=near10, K=(60,)))
    title = "Fig. 7: makespan vs selected channels S and K (C=60, D=2)"
    sweep = _channel_by_k("fig7", title, s_axis, base, quick, *variants)
    grid = sweep.blocks[0]
    vk = VERDICT_K7 if not quick else (10, 60)
    return replace(sweep, blocks=(grid, at(grid, vs, K=vk), *variants))


# Fig. 8's no-contention row: C at the documented maximum, so that with K <= 60 AGVs
# sending every other slot a copy collides with probability below 0.3%.
NO_CONTENTION_C = 10_000


def fig8(quick: bool, mrta: str = DEFAULT_MRTA) -> Sweep:
    cs = (1, 10, 60, 240) if quick else (1, 2, 4, 6, 8, 10, 20, 40, 60, 120, 240)
    sweep = _channel_by_k(
        "fig8",
        "Fig. 8: makespan vs available channels C and K (S=1, D=2)",
        Axis("C", (*cs, NO_CONTENTION_C), paths=("sim.channel.C",)),
        _comm_channel(quick, mrta, 1, 1, 2),
        quick,
    )
    grid = sweep.blocks[0]
    vc, vk = (VERDICT_C8, VERDICT_K8) if not quick else ((1, 10, 60), (30, 60))
    return replace(sweep, blocks=(grid, at(grid, verdict_seeds(quick), C=vc, K=vk)))
