"""The report's PNG figures, one per sweep layout (Fig. 4-8, the gap bars, a plain line)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bench.report.aggregate import SweepData, select, values
from bench.report.gaps import SIM_COLS, method_title, small_rows
from bench.report.tables import cell, main_rows
from instances.writers import atomic_path


def _line(ax: Any, t: pd.DataFrame, x: str, metric: str, label: str, **kw: Any) -> None:
    """Mean with a shaded 95% CI band, sorted by ``x``."""
    if not len(t) or f"{metric}_mean" not in t:
        return
    t = t.assign(_x=pd.to_numeric(t[x], errors="coerce")).sort_values("_x")
    xs, m, c = (
        t["_x"].to_numpy(float),
        t[f"{metric}_mean"].to_numpy(float),
        t[f"{metric}_ci95"].to_numpy(float),
    )
    (ln,) = ax.plot(xs, m, marker="o", ms=3, label=label, **kw)
    if np.nansum(c) > 0:
        ax.fill_between(xs, m - c, m + c, alpha=0.2, color=ln.get_color())


def _fig4(data: SweepData, plt: Any) -> Any:
    t = data.table
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    a, bc = select(t, panel="a"), select(t, panel="bc")
    for d in values(a, "D"):
        _panel4(axes[0], select(a, D=d), "throughput", f"D = {cell(d)}")
    for s in values(bc, "S"):
        _panel4(axes[1], select(bc, S=s), "p_success", f"S = {cell(s)}")
        _panel4(axes[2], select(bc, S=s), "throughput", f"S = {cell(s)}")
    titles = (
        "(a) throughput, C = S = 1",
        "(b) success probability, C = 60, D = 2",
        "(c) throughput, C = 60, D = 2",
    )
    ylabels = ("throughput η (packets/slot)", "P_success", "throughput η (packets/slot)")
    for ax, title, yl in zip(axes, titles, ylabels, strict=True):
        ax.set(title=title, xlabel="number of AGVs K", ylabel=yl)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, title="line: closed form; dots: Monte Carlo", title_fontsize=7)
    return fig


def _panel4(ax: Any, t: pd.DataFrame, metric: str, label: str) -> None:
    t = t.assign(_x=pd.to_numeric(t["K"])).sort_values("_x")
    (ln,) = ax.plot(t["_x"], t[f"{metric}_mean"], label=label)
    mc = f"mc_{metric}"
    if f"{mc}_mean" in t and t[f"{mc}_n"].sum() > 0:
        ax.errorbar(
            t["_x"],
            t[f"{mc}_mean"],
            yerr=t[f"{mc}_ci95"],
            fmt=".",
            ms=4,
            color=ln.get_color(),
            elinewidth=0.8,
        )


def _fig5(data: SweepData, plt: Any) -> Any:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for s in values(data.table, "scheme"):
        _line(axes[0], select(data.table, scheme=s), "K", "makespan", s)
        _line(axes[1], select(data.table, scheme=s), "K", "collisions", s)
    axes[0].set(
        title="Fig. 5: makespan vs K", xlabel="number of AGVs K", ylabel="makespan W (slots)"
    )
    axes[1].set(
        title="collisions vs K", xlabel="number of AGVs K", ylabel="collisions", yscale="symlog"
    )
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def _fig6(data: SweepData, plt: Any) -> Any:
    t = data.table
    fig, ax = plt.subplots(figsize=(7, 4.5))
    with_d = t[t["D"].notna()] if "D" in t else t.iloc[0:0]
    # one line per channel mode: the contention channel ("comm") and the tdma band
    for i, s in enumerate(values(with_d, "scheme")):
        label = "comm, contention C = S = 1" if s == "comm" else f"{s} (contention-free)"
        _line(ax, select(with_d, scheme=s), "D", "makespan", label, color=f"C{(0, 4, 5)[i % 3]}")
    comm = select(with_d, scheme="comm")
    xs = pd.to_numeric(with_d["D"]).to_numpy(float) if len(with_d) else np.array([1.0, 50.0])
    for i, ref in enumerate(("local", "comm ideal", "comm silent")):
        r = select(t, scheme=ref)
        r = r[r["D"].isna()] if "D" in r else r
        if len(r):
            m, c = float(r["makespan_mean"].iloc[0]), float(r["makespan_ci95"].iloc[0])
            ax.axhline(m, ls="--", color=f"C{i + 1}", label=f"{ref} (no D)")
            ax.axhspan(m - c, m + c, color=f"C{i + 1}", alpha=0.12)
    ax.set(
        title="Fig. 6: makespan vs communication interval D (K = 60, C = S = 1)",
        xlabel="communication interval D (slots)",
        ylabel="makespan W (slots)",
        xlim=(float(np.nanmin(xs)) - 1, float(np.nanmax(xs)) + 1),
    )
    if "uplink_success_rate_mean" in comm and comm["uplink_success_rate_n"].sum() > 0:
        ax2 = ax.twinx()
        _line(ax2, comm, "D", "uplink_success_rate", "uplink success", color="grey", ls=":")
        ax2.set_ylabel("uplink success rate (dotted)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _heat(data: SweepData, plt: Any, row: str, title: str) -> Any:
    t = main_rows(data.table)  # a variant beside the grid (Fig. 7's downlink=all) is a table
    rows, ks = values(t, row), values(t, "K")
    grid = np.full((len(rows), len(ks)), np.nan)
    for i, r in enumerate(rows):
        for j, k in enumerate(ks):
            sel = select(t, **{row: r, "K": k})
            if len(sel):
                grid[i, j] = float(sel["makespan_mean"].iloc[0])
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    im = axes[0].imshow(grid, aspect="auto", origin="lower", cmap="viridis")
    axes[0].set_xticks(range(len(ks)), [cell(k) for k in ks])
    axes[0].set_yticks(range(len(rows)), [cell(r) for r in rows])
    for i in range(len(rows)):
        for j in range(len(ks)):
            if not np.isnan(grid[i, j]):
                axes[0].text(
                    j, i, f"{grid[i, j]:.0f}", ha="center", va="center", fontsize=7, color="w"
                )
    fig.colorbar(im, ax=axes[0], label="makespan W (slots)")
    axes[0].set(title=f"{title}: mean makespan", xlabel="number of AGVs K", ylabel=row)
    for r in rows:
        _line(axes[1], select(t, **{row: r}), "K", "makespan", f"{row} = {cell(r)}")
    axes[1].set(
        title=f"{title}: makespan vs K, one line per {row}",
        xlabel="number of AGVs K",
        ylabel="makespan W (slots)",
    )
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    return fig


def _gap_fig(data: SweepData, plt: Any) -> Any:
    """The table's own gap numbers (``<method>_gap``, ``sim_<scheme>_gap``: to W*, never to
    an unproven makespan); an instance without W* has no bars and says so in its label."""
    t = small_rows(data.table)
    cols = [(f"{m}_gap", method_title(m)) for m in data.sweep.methods]
    cols += [(metric.replace("_makespan", "_gap"), head) for head, metric in SIM_COLS]
    cols = [(c, lab) for c, lab in cols if f"{c}_n" in t and t[f"{c}_n"].sum() > 0]
    fig, ax = plt.subplots(figsize=(max(7, 0.9 * len(t) + 3), 4.5))
    width = 0.8 / max(1, len(cols))
    for i, (c, lab) in enumerate(cols):
        ax.bar(np.arange(len(t)) + i * width, 100 * t[f"{c}_mean"].astype(float), width, label=lab)
    opt = t["opt_makespan_mean"] if "opt_makespan_mean" in t else pd.Series(np.nan, t.index)
    marks = ["" if ok else " (no W*)" for ok in opt.notna()]
    labels = [f"{name}{mark}" for name, mark in zip(t["instance"], marks, strict=True)]
    ax.set_xticks(
        np.arange(len(t)) + 0.4 - width / 2,
        labels,
        rotation=45,
        ha="right",
        fontsize=7,
    )
    ax.set(title="Gap to the proven optimum W*", xlabel="instance", ylabel="(W - W*) / W*  (%)")
    ax.grid(alpha=0.3, axis="y")
    if cols:
        ax.legend(fontsize=8)
    return fig


def _table_fig(data: SweepData, plt: Any) -> Any:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    x = data.keys[0] if data.keys else None
    if x is not None:
        _line(ax, data.table, x, data.sweep.metrics[0], data.sweep.metrics[0])
    ax.set(title=data.sweep.title, xlabel=x or "", ylabel=data.sweep.metrics[0])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def draw(data: SweepData, path: Path) -> Path | None:
    """The sweep's figure as a PNG (None when there is nothing to draw)."""
    if not len(data.table):
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kind = data.sweep.figure
    if kind == "fig4":
        fig = _fig4(data, plt)
    elif kind == "fig5":
        fig = _fig5(data, plt)
    elif kind == "fig6":
        fig = _fig6(data, plt)
    elif kind == "fig7":
        fig = _heat(data, plt, "S", "Fig. 7 (C = 60, D = 2)")
    elif kind == "fig8":
        fig = _heat(data, plt, "C", "Fig. 8 (S = 1, D = 2)")
    elif kind == "gap":
        fig = _gap_fig(data, plt)
    else:
        fig = _table_fig(data, plt)
    fig.tight_layout()

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format=path.suffix.lstrip(".").lower() or "png")
    plt.close(fig)
    return path
