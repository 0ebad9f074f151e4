"""Figs. 6-8: comm over a contention channel.

Fig. 6: makespan vs D with the no-D references, and the paired gain over local vs D with
the paper's 17.27% at D = 25. Figs. 7 and 8, on a (channel parameter x K) grid, in three
panels: a heat map coloured by the makespan relative to the best row at the same K (a
K = 2 column of 2000 slots no longer swamps the scale of the others; each cell still prints
its makespan), the makespan vs K with one line per row, and the makespan vs the row
parameter with one line per K. Fig. 7 marks the paper's S* = 10 at K = 60.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from bench.experiments.paper_sweeps import EXTRA
from bench.report.aggregate import SweepData, select, values
from bench.report.plot_parts import (
    PAPER_STYLE,
    BandPoint,
    band_legend,
    colours,
    mean_line,
    paired_gain,
    paper_value,
    where,
)
from bench.report.tables import cell, main_rows


def fig6(data: SweepData, plt: Any) -> Any:
    """Makespan vs D (contention channel, tdma band, any other D curve) with the no-D
    references, and the paired gain over local vs D with the paper's 17.27% at D = 25."""
    t = data.table
    fig, (ax, axg) = plt.subplots(1, 2, figsize=(15, 6.4), layout="constrained")
    with_d = t[t["D"].notna()] if "D" in t else t.iloc[0:0]
    curves = _d_curves(with_d)
    cols = colours(len(curves) + 3)
    bands: list[BandPoint] = []
    for (label, cond), col in zip(curves, cols[3:], strict=False):
        bands += mean_line(ax, where(with_d, cond), "D", "makespan", label, color=col)
    ds = sorted(set(pd.to_numeric(with_d["D"]).dropna())) if len(with_d) else [1.0, 50.0]
    for ref, col in zip(("local", "comm ideal", "comm silent"), cols, strict=False):
        r = select(t, scheme=ref)
        r = r[r["D"].isna()] if "D" in r else r
        if len(r):
            m, c = float(r["makespan_mean"].iloc[0]), float(r["makespan_ci95"].iloc[0])
            n = int(r["makespan_n"].iloc[0])  # its band's own count (the D curves' differ)
            ax.axhline(m, ls="--", color=col, label=f"{ref} (no D; 95% CI, n = {n} seeds)")
            ax.axhspan(m - c, m + c, color=col, alpha=0.12)
    ax.set(
        title="Fig. 6: makespan vs communication interval D (K = 60, C = S = 1)",
        xlabel="communication interval D (slots, log scale)",
        ylabel="makespan W (slots)",
    )
    log_x(ax, ds)
    gain, d = paper_value("fig6", "gain_pct"), paper_value("fig6", "D")
    local = select(t, scheme="local")
    local = local[local["D"].isna()] if "D" in local else local
    label = f"paper: {gain:g}% below local at D ≈ {d:g}"
    if len(local):
        target = (1 - gain / 100) * float(local["makespan_mean"].iloc[0])
        ax.plot([d], [target], marker="*", ms=14, ls="none", color="crimson", label=label, zorder=6)
    twin = _uplink(ax, select(with_d, scheme="comm"))
    ax.grid(alpha=0.3)
    band_legend(ax, bands, *([twin] if twin is not None else []), ncol=2)
    gains: list[BandPoint] = []
    for (lab, cond), col in zip(curves, cols[3:], strict=False):
        g = paired_gain(data.runs, "D", {"scheme": "local"}, cond)
        gains += mean_line(axg, g, "D", "gain", lab, None, color=col)
    axg.plot([d], [gain], marker="*", ms=14, ls="none", color="crimson", label=label, zorder=6)
    axg.axhline(0, color="grey", lw=0.8)
    axg.set(
        title="gain over local, paired per seed",
        xlabel="communication interval D (slots, log scale)",
        ylabel="(W_local - W) / W_local  (%)",
    )
    log_x(axg, ds)
    axg.grid(alpha=0.3)
    band_legend(axg, gains, ncol=2)
    return fig


def _d_curves(with_d: pd.DataFrame) -> list[tuple[str, dict[str, Any]]]:
    """One curve per (scheme, variant) over D, as (label, selection): the contention channel
    ("comm"), the tdma band, and any variant beside them (e.g. another fallback reading)."""
    names = {"comm": "comm, contention C = S = 1", "comm tdma": "comm tdma (contention-free)"}
    out = []
    for s in values(with_d, "scheme"):
        sub = select(with_d, scheme=s)
        if EXTRA not in sub:
            out.append((names.get(s, s), {"scheme": s}))
            continue
        for e in values(sub, EXTRA):  # None selects the figure's own grid (no variant)
            plain = isinstance(e, float) and np.isnan(e)
            label = names.get(s, s) if plain else f"{s}, {e}"
            out.append((label, {"scheme": s, EXTRA: None if plain else e}))
    return out


def _uplink(ax: Any, comm: pd.DataFrame) -> Any:
    """The contention channel's uplink success on a twin axis (None without data)."""
    if "uplink_success_rate_mean" not in comm or not comm["uplink_success_rate_n"].sum() > 0:
        return None
    ax2 = ax.twinx()
    label = "uplink success (right axis, mean)"
    mean_line(ax2, comm, "D", "uplink_success_rate", label, band=False, color="grey", ls=":")
    ax2.set_ylabel("uplink success rate (dotted)")
    ax2.set_ylim(bottom=0)
    return ax2


def grid_means(t: pd.DataFrame, row: str, rows: list[Any], ks: list[Any]) -> np.ndarray:
    """Mean makespan per (row value, K), NaN where a point has no runs."""
    grid = np.full((len(rows), len(ks)), np.nan)
    for i, r in enumerate(rows):
        for j, k in enumerate(ks):
            sel = select(t, **{row: r, "K": k})
            if len(sel):
                grid[i, j] = float(sel["makespan_mean"].iloc[0])
    return grid


def relative(grid: np.ndarray) -> np.ndarray:
    """Each cell's makespan above the best of its K column, in % (0 = the best row)."""
    with np.errstate(invalid="ignore", all="ignore"):
        best = np.nanmin(np.where(np.isnan(grid), np.inf, grid), axis=0)
        return 100 * (grid / best[None, :] - 1)


def heat(data: SweepData, plt: Any, row: str, title: str) -> Any:
    t = main_rows(data.table)  # a variant beside the grid (Fig. 7's downlink=all) is a table
    rows, ks = values(t, row), values(t, "K")
    grid = grid_means(t, row, rows, ks)
    fig, axes = plt.subplots(1, 3, figsize=(19, 6.4), layout="constrained")
    _heat_panel(fig, axes[0], grid, rows, ks, row, title)
    by_k: list[BandPoint] = []
    for r, col in zip(rows, colours(len(rows)), strict=True):
        label = f"{row} = {cell(r)}"
        by_k += mean_line(axes[1], select(t, **{row: r}), "K", "makespan", label, color=col)
    axes[1].set(
        title=f"{title}: makespan vs K, one line per {row}",
        xlabel="number of AGVs K",
        ylabel="makespan W (slots, log scale)",
        yscale="log",
    )
    _plain_log_y(axes[1])
    by_row: list[BandPoint] = []
    for k, col in zip(ks, colours(len(ks), "plasma"), strict=True):
        by_row += mean_line(axes[2], select(t, K=k), row, "makespan", f"K = {cell(k)}", color=col)
    axes[2].set(
        title=f"{title}: makespan vs {row}, one line per K",
        xlabel=_row_label(row),
        ylabel="makespan W (slots, log scale)",
        yscale="log",
    )
    log_x(axes[2], [float(r) for r in rows], rotation=45)
    _plain_log_y(axes[2])
    if row == "S":
        s, k = paper_value("fig7_k60", "S"), paper_value("fig7_k60", "K")
        axes[2].axvline(s, **PAPER_STYLE, label=f"paper: S* = {s:g} at K = {k:g}")
    for ax, m in ((axes[1], by_k), (axes[2], by_row)):
        ax.grid(alpha=0.3)
        band_legend(ax, m, ncol=4 if len(ax.get_lines()) > 6 else 3)
    return fig


def log_x(ax: Any, xs: list[float], rotation: float = 0) -> None:
    """A log x axis over the swept values (1 ... 150 or 10000: the small ones are where the
    curves change), ticked at each value in plain numbers, with room at both ends (a paper
    marker at an end value stays inside the axes)."""
    from matplotlib.ticker import NullLocator

    lo, hi = min(xs), max(xs)
    ax.set_xscale("log")
    ax.set_xlim(lo / 1.25, hi * 1.25)
    ax.set_xticks(xs, [f"{x:g}" for x in xs], fontsize=7, rotation=rotation)
    ax.xaxis.set_minor_locator(NullLocator())


def _plain_log_y(ax: Any) -> None:
    """Log axes labelled in plain numbers at 4-8 ticks: the makespans of Figs. 7 and 8 span
    less than a decade (about 550-2000), where 1, 2, 5 x 10^n labels only two or three; the
    swept values only on x. Called once the curves are drawn (the ticks follow the limits)."""
    from matplotlib.ticker import LogLocator, NullLocator, ScalarFormatter

    lo, hi = ax.get_ylim()
    decades = np.log10(hi / lo) if lo > 0 and hi > lo else 2.0
    subs = (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0) if decades <= 1.2 else (1.0, 2.0, 5.0)
    ax.xaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=subs, numticks=99))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_locator(NullLocator())


def _row_label(row: str) -> str:
    return {
        "S": "selected channels S (log scale)",
        "C": "available channels C (log scale; 10000: no contention)",
    }.get(row, row)


def _heat_panel(
    fig: Any, ax: Any, grid: np.ndarray, rows: list[Any], ks: list[Any], row: str, title: str
) -> None:
    rel = relative(grid)
    top = float(np.nanmax(rel)) if np.isfinite(rel).any() else 1.0
    im = ax.imshow(rel, aspect="auto", origin="lower", cmap="magma_r", vmin=0, vmax=max(top, 1e-9))
    ax.set_xticks(range(len(ks)), [cell(k) for k in ks])
    ax.set_yticks(range(len(rows)), [cell(r) for r in rows])
    for i in range(len(rows)):
        for j in range(len(ks)):
            if not np.isnan(grid[i, j]):
                dark = rel[i, j] > 0.55 * top
                text = f"{grid[i, j]:.0f}" + ("*" if rel[i, j] == 0 else "")
                ax.text(
                    j, i, text, ha="center", va="center", fontsize=7, color="w" if dark else "k"
                )
    fig.colorbar(im, ax=ax, label=f"makespan above the best {row} at the same K (%)")
    ax.set(
        title=f"{title}: mean makespan (* best {row} per K)",
        xlabel="number of AGVs K",
        ylabel=row,
    )
    if row == "S":
        _paper_cell(ax, rows, ks)


def _paper_cell(ax: Any, rows: list[Any], ks: list[Any]) -> None:
    """Fig. 7's paper value on the heat map: a box around (S* = 10, K = 60)."""
    from matplotlib.patches import Rectangle

    s, k = paper_value("fig7_k60", "S"), paper_value("fig7_k60", "K")
    at_s = next((n for n, r in enumerate(rows) if float(r) == s), None)
    at_k = next((n for n, v in enumerate(ks) if float(v) == k), None)
    if at_s is None or at_k is None:
        return
    box = Rectangle((at_k - 0.5, at_s - 0.5), 1, 1, fill=False, ec=PAPER_STYLE["color"], lw=2.5)
    box.set_label(f"paper: S* = {s:g} at K = {k:g}")
    ax.add_patch(box)
    ax.legend(handles=[box], loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=7)
