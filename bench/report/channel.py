"""Reproduction of the paper's Section 4 channel claims from the closed form (Fig. 4).

``agvbench channel repro [--plot docs/results/channel_fig4.png] [--mc-slots N]`` prints the
markdown tables of ``docs/results/channel.md``:

1. for C = 60, D = 2, the crossover (:func:`crossover_k`): the K from which single-link
   (S = 1) throughput exceeds S > 1 (the paper: K = 72), with the large-C approximation
   explaining the number;
2. the throughput-optimal interval D for C = S = 1 as K varies (the paper: larger D helps at
   high load);
3. a Monte Carlo check of the closed form around the crossover.

Also the helpers the ``agvbench channel`` CLI uses: grid rows and the Fig. 4 plot.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bench.report.tables import md_table
from instances.writers import atomic_path
from sim.channel import ChannelConfig, montecarlo, p_success, throughput

Row = dict[str, Any]


def analytic_row(cfg: ChannelConfig, k: int) -> Row:
    """One ``--json`` row of ``agvbench channel analytic``."""
    return _row(cfg, k, p_success(cfg, k))


def _row(cfg: ChannelConfig, k: int, p: float) -> Row:
    """The columns every channel row shares: the point and its success probability."""
    return {
        "agents": k,
        "channels": cfg.channels,
        "select": cfg.select,
        "interval": cfg.interval,
        "sigma": cfg.sigma,
        "p_success": p,
        "throughput": k * p,
    }


def analytic_rows(cfgs: Iterable[ChannelConfig], agents: Sequence[int]) -> list[Row]:
    return [analytic_row(cfg, k) for cfg in cfgs for k in agents]


def montecarlo_row(cfg: ChannelConfig, k: int, n_slots: int, seed: int) -> Row:
    """Monte Carlo row; the generator is seeded by (seed, C, S, D, K), so a point's estimate
    does not depend on the rest of the grid."""
    rng = np.random.default_rng([seed, cfg.channels, cfg.select, cfg.interval, k])
    p_hat, se = montecarlo(cfg, k, n_slots, rng)
    return {**_row(cfg, k, p_hat), "stderr": se, "p_closed": p_success(cfg, k)}


# ---------------------------------------------------------------- crossover


def crossover_k(single: ChannelConfig, multi: ChannelConfig, k_max: int = 1000) -> int | None:
    """The crossover: smallest K >= 2 from which ``single``'s throughput strictly exceeds
    ``multi``'s for every K up to ``k_max`` (None if it is not ahead at ``k_max``). A first
    crossing followed by a fall back does not count: the one definition the channel tables
    and the reproduction claim both use."""
    ahead = [throughput(single, k) > throughput(multi, k) for k in range(2, k_max + 1)]
    if not ahead[-1]:
        return None
    last_behind = max((i for i, a in enumerate(ahead) if not a), default=-1)
    return last_behind + 3  # index i is K = i + 2; the first K after the last one behind


def approx_p(select: int, load: float, sigma: float = 0.0) -> float:
    """Large-C approximation of P_success / P_t: each copy is good with probability
    ~ (1-sigma) e^(-S G), G = P_t (K-1) / C the others' attempts per channel, and copies are
    almost independent: P_success / P_t ~ 1 - (1 - (1-sigma) e^(-S G))^S."""
    return 1.0 - (1.0 - (1.0 - sigma) * math.exp(-select * load)) ** select


def approx_crossover_load(select: int, sigma: float = 0.0) -> float:
    """G* > 0 solving approx_p(1, G) = approx_p(S, G) (bisection); K* ~ 1 + C D G*.
    For S = 2, sigma = 0 it is ln((1+sqrt 5)/2) = 0.4812."""
    lo, hi = 1e-9, 50.0
    f = lambda g: approx_p(1, g, sigma) - approx_p(select, g, sigma)  # noqa: E731
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def crossover_table(
    channels: int = 60, interval: int = 2, selects: Sequence[int] = (2, 3, 4, 5, 6, 8)
) -> str:
    single = ChannelConfig(channels, 1, interval)
    head = ["S", "K from which eta(S=1) > eta(S)", "approx 1 + C D G*", "G*"]
    head += ["eta(S=1) at K*", "eta(S) at K*", "paper"]
    rows = []
    for s in selects:
        multi = ChannelConfig(channels, s, interval)
        k = crossover_k(single, multi)
        assert k is not None
        g = approx_crossover_load(s)
        eta = (f"{throughput(single, k):.3f}", f"{throughput(multi, k):.3f}")
        paper = "72" if s == 2 else "-"
        rows.append([s, k, f"{1 + channels * interval * g:.1f}", f"{g:.4f}", *eta, paper])
    return md_table(head, rows)


def crossover_sensitivity() -> str:
    """What it would take to see the S = 1 vs S = 2 crossover at K = 72."""
    rows: list[list[object]] = []
    for sigma in (0.0, 0.1, 0.2, 0.3, 0.35):
        k = crossover_k(ChannelConfig(60, 1, 2, sigma), ChannelConfig(60, 2, 2, sigma))
        rows.append([f"C=60, D=2, sigma={sigma:g}", k])
    for c in (72, 74):
        k = crossover_k(ChannelConfig(c, 1, 2), ChannelConfig(c, 2, 2))
        rows.append([f"C={c}, D=2, sigma=0", k])
    k = crossover_k(ChannelConfig(60, 1, 3), ChannelConfig(60, 2, 3))
    rows.append(["C=60, D=3, sigma=0", k])
    return md_table(["setting", "crossover K (S=1 vs S=2)"], rows)


def peak_table(channels: int = 60, interval: int = 2, selects: Sequence[int] = (1, 2, 3, 4)) -> str:
    """K maximising eta for each S: where each curve of Fig. 4(c) turns down."""
    rows = []
    for s in selects:
        cfg = ChannelConfig(channels, s, interval)
        k = max(range(1, 1001), key=lambda n: throughput(cfg, n))
        rows.append([s, k, f"{throughput(cfg, k):.3f}"])
    return md_table(["S", "K maximising eta", "max eta"], rows)


# ---------------------------------------------------------------- optimal interval


def best_interval(n_agents: int, channels: int = 1, select: int = 1, d_max: int = 2000) -> int:
    """argmax over D in 1..d_max of eta (smallest D on ties)."""
    return max(
        range(1, d_max + 1),
        key=lambda d: (throughput(ChannelConfig(channels, select, d), n_agents), -d),
    )


def optimal_interval_table(agents: Sequence[int] = (2, 5, 10, 20, 30, 40, 60, 80, 100)) -> str:
    head = ["K", "D* (C=S=1)", "eta at D*", "eta at D=2", "eta at D=25", "eta at D=100"]
    rows = []
    for k in agents:
        d = best_interval(k)
        eta = [throughput(ChannelConfig(1, 1, x), k) for x in (d, 2, 25, 100)]
        rows.append([k, d, *(f"{e:.4f}" for e in eta)])
    return md_table(head, rows)


def interval_sweep_table(
    n_agents: int = 60, intervals: Sequence[int] = (1, 2, 5, 10, 25, 40, 60, 80, 120, 240)
) -> str:
    rows = []
    for d in intervals:
        cfg = ChannelConfig(1, 1, d)
        rows.append([d, f"{throughput(cfg, n_agents):.4f}", f"{p_success(cfg, n_agents):.5f}"])
    return md_table(["D", f"eta (C=S=1, K={n_agents})", "P_success"], rows)


# ---------------------------------------------------------------- Monte Carlo check


def montecarlo_table(n_slots: int, seed: int = 0) -> str:
    rows = []
    for k in (40, 58, 72):
        for s in (1, 2, 3):
            r = montecarlo_row(ChannelConfig(60, s, 2), k, n_slots, seed)
            cells = (r["p_closed"], r["p_success"], r["stderr"])
            # a zero standard error (a few slots, every draw alike) has no z-score
            z = f"{(r['p_success'] - r['p_closed']) / r['stderr']:+.2f}" if r["stderr"] else "n/a"
            rows.append([k, s, *(f"{c:.5f}" for c in cells), z])
    head = ["K", "S", "closed-form P_success", "Monte Carlo", "stderr", "z"]
    return md_table(head, rows)


# ---------------------------------------------------------------- Fig. 4


def plot_fig4(
    panel_a: Sequence[Row], panel_bc: Sequence[Row], path: str | Path, title: str = ""
) -> None:
    """The paper's Fig. 4 (per its caption): (a) throughput vs K, one curve per D;
    (b) P_success vs K, one curve per S; (c) throughput vs K, one curve per S."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 5.2), layout="constrained")
    axes = fig.subplots(1, 3)
    panels = (
        (axes[0], panel_a, "interval", "throughput", "D", "(a) throughput vs K for several D"),
        (
            axes[1],
            panel_bc,
            "select",
            "p_success",
            "S",
            "(b) success probability vs K for several S",
        ),
        (axes[2], panel_bc, "select", "throughput", "S", "(c) throughput vs K for several S"),
    )
    from bench.report.figures import below, mark_crossover

    for ax, rows, group, metric, label, head in panels:
        if ax is axes[2] and _paper_setting(rows):  # the paper's K = 72
            mark_crossover(ax)
        _curves(ax, rows, group, metric, label)
        below(ax)
        ax.set_title(head + _fixed(rows, group), fontsize=10)
        ax.set_xlabel("number of AGVs K")
        ax.set_ylabel("throughput (packets/slot)" if metric == "throughput" else "P_success")
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)

    with atomic_path(path) as tmp:  # the format from the target's name, not the temp file's
        fig.savefig(tmp, dpi=120, format=Path(path).suffix.lstrip(".").lower() or "png")


def _paper_setting(rows: Sequence[Row]) -> bool:
    """Whether the rows are Fig. 4(c)'s setting (C = 60, D = 2), where the paper gives K = 72."""
    return {(r["channels"], r["interval"]) for r in rows} == {(60, 2)}


def _curves(ax: Any, rows: Sequence[Row], group: str, metric: str, label: str) -> None:
    for value in sorted({r[group] for r in rows}):
        pts = sorted((r["agents"], r[metric]) for r in rows if r[group] == value)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], label=f"{label}={value}")


def _fixed(rows: Sequence[Row], group: str) -> str:
    """The parameters held fixed in a panel, for its title."""
    keys = [k for k in ("channels", "select", "interval", "sigma") if k != group]
    names = {"channels": "C", "select": "S", "interval": "D", "sigma": "sigma"}
    parts = []
    for k in keys:
        vals = sorted({r[k] for r in rows})
        if len(vals) == 1:
            parts.append(f"{names[k]}={vals[0]:g}")
    return "\n" + ", ".join(parts) if parts else ""


def paper_fig4(path: str | Path) -> None:
    """Fig. 4 with the paper's settings: (a) C=S=1, D in {1,2,5,10,25,50}; (b), (c) C=60,
    D=2, S in {1,...,4}; K = 1..150."""
    agents = list(range(1, 151))
    a = analytic_rows((ChannelConfig(1, 1, d) for d in (1, 2, 5, 10, 25, 50)), agents)
    bc = analytic_rows((ChannelConfig(60, s, 2) for s in (1, 2, 3, 4)), agents)
    plot_fig4(a, bc, path)


def repro_markdown(mc_slots: int) -> str:
    """All the tables of ``docs/results/channel.md`` (``agvbench channel repro``)."""
    parts = [
        ("Crossover: C = 60, D = 2, sigma = 0", crossover_table()),
        ("Throughput peaks, C = 60, D = 2", peak_table()),
        ("What would move the S=1 vs S=2 crossover to K = 72", crossover_sensitivity()),
        ("Throughput-optimal D for C = S = 1", optimal_interval_table()),
        ("Throughput vs D at K = 60, C = S = 1", interval_sweep_table()),
        (
            f"Monte Carlo check (C = 60, D = 2, {mc_slots} slots, seed 0)",
            montecarlo_table(mc_slots),
        ),
    ]
    return "\n\n".join(f"### {title}\n\n{table}" for title, table in parts) + "\n"
