"""The report's PNG figures, one per sweep layout (Fig. 4-8, the gap bars, a plain line).

Each figure of the paper's Section 5 draws the paper's own number where the paper gives one
(:func:`paper_value` reads it from :data:`bench.report.paper.PAPER`): the K = 72 crossover on
Fig. 4(c), the 54.42% gain on Fig. 5, the 17.27% target at D = 25 on Fig. 6, S* = 10 at
K = 60 on Fig. 7. Shaded bands are 95% CIs of the mean over seeds, and every legend with a
band says so. Gains over local are paired per seed (the schemes of one seed share their
instance and channel).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bench.report.aggregate import SweepData, select, values
from bench.report.channel import mark_crossover
from bench.report.figures_channel import fig6, heat
from bench.report.gaps import SIM_COLS, method_title, small_rows
from bench.report.plot_parts import (
    PAPER_STYLE,
    BandPoint,
    band_legend,
    below,
    ci_label,
    colours,
    mean_line,
    paired_gain,
    paper_value,
)
from bench.report.tables import cell, main_rows
from instances.writers import atomic_path

# ---------------------------------------------------------------- Fig. 4


def _fig4(data: SweepData, plt: Any) -> Any:
    t = data.table
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.2), layout="constrained")
    a, bc = select(t, panel="a"), select(t, panel="bc")
    bars: list[list[BandPoint]] = [[], [], []]
    for d in values(a, "D"):
        bars[0] += _panel4(axes[0], select(a, D=d), "throughput", f"D = {cell(d)}")
    for s in values(bc, "S"):
        bars[1] += _panel4(axes[1], select(bc, S=s), "p_success", f"S = {cell(s)}")
        bars[2] += _panel4(axes[2], select(bc, S=s), "throughput", f"S = {cell(s)}")
    mark_crossover(axes[2])
    for ax, xl in zip(
        axes, ("number of AGVs K (log scale)", *["number of AGVs K"] * 2), strict=True
    ):
        ax.set_xlabel(xl)
    titles = (
        "(a) throughput, C = S = 1",
        "(b) success probability, C = 60, D = 2",
        "(c) throughput, C = 60, D = 2",
    )
    ylabels = ("throughput η (packets/slot)", "P_success", "throughput η (packets/slot)")
    _log_k(axes[0])
    for ax, title, yl, b in zip(axes, titles, ylabels, bars, strict=True):
        ax.set(title=title, ylabel=yl)
        ax.grid(alpha=0.3)
        mc = ci_label(b, "bars") if b else "no CI: one seed"
        below(ax, title=f"line: closed form; dots: Monte Carlo ({mc})")
    return fig


def _log_k(ax: Any) -> None:
    """Panel (a)'s K axis: each D peaks near K = D (1 ... 100), so a log axis spreads the
    peaks apart (on a linear one D = 1, 2, 5 crowded into the first tenth)."""
    from matplotlib.ticker import NullLocator

    ax.set_xscale("log")
    ticks = [1, 2, 5, 10, 20, 50, 100]
    ax.set_xticks(ticks, [str(k) for k in ticks])
    ax.xaxis.set_minor_locator(NullLocator())


def _panel4(ax: Any, t: pd.DataFrame, metric: str, label: str) -> list[BandPoint]:
    """The closed form as a line, the Monte Carlo mean as dots with 95% CI bars; returns the
    seed count behind each bar (none when one seed gives no CI)."""
    t = t.assign(_x=pd.to_numeric(t["K"])).sort_values("_x")
    (ln,) = ax.plot(t["_x"], t[f"{metric}_mean"], label=label)
    mc = f"mc_{metric}"
    if f"{mc}_mean" not in t or not t[f"{mc}_n"].sum() > 0:
        return []
    ax.errorbar(
        t["_x"],
        t[f"{mc}_mean"],
        yerr=t[f"{mc}_ci95"],
        fmt=".",
        ms=4,
        color=ln.get_color(),
        elinewidth=0.8,
    )
    with_ci = t[t[f"{mc}_n"] > 1]  # one seed draws a dot, no bar
    pairs = zip(with_ci["_x"], with_ci[f"{mc}_n"], strict=True)
    return [(label, "K", float(k), int(n)) for k, n in pairs]


# ---------------------------------------------------------------- Fig. 5


def _fig5(data: SweepData, plt: Any) -> Any:
    """Makespan vs K per scheme, the paired gain of comm over local, collisions. Only the
    paper's own Fig. 5 sweep is titled Fig. 5 and carries its numbers; another sweep with
    this layout (the channel sweep) keeps its own title."""
    t = main_rows(data.table)
    paper = data.sweep.name == "fig5"
    fig, axes = plt.subplots(1, 3, figsize=(17, 6), layout="constrained")
    schemes = values(t, "scheme")
    bands: list[BandPoint] = []
    coll: list[BandPoint] = []
    palette = dict(zip(schemes, colours(len(schemes)), strict=True))
    for s, col in palette.items():
        bands += mean_line(axes[0], select(t, scheme=s), "K", "makespan", s, color=col)
        coll += mean_line(axes[2], select(t, scheme=s), "K", "collisions", s, color=col)
    head = "Fig. 5: makespan vs K" if paper else data.sweep.title
    axes[0].set(title=head, xlabel="number of AGVs K", ylabel="makespan W (slots)")
    axes[2].set(
        title="collisions vs K", xlabel="number of AGVs K", ylabel="collisions", yscale="symlog"
    )
    axes[2].set_ylim(bottom=0)
    # the gain the figure is about: ideal comm in Fig. 5, the swept channel's comm elsewhere
    others = [s for s in schemes if s not in ("local", "comm ideal", "uncontrolled")]
    comm = "comm ideal" if paper or not others else others[0]
    both = "local" in palette and comm in palette
    gains = _gain_panel(axes[1], data.runs, comm, palette[comm]) if both else []
    # the schemes once, under the figure; each panel's own legend holds the rest
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=7, fontsize=8)
    if paper:
        _mark_fig5(axes[0], axes[1], t)
    for ax, b in zip(axes, (bands, gains, coll), strict=True):
        ax.grid(alpha=0.3)
        band_legend(ax, b, drop=tuple(schemes))
    return fig


def _gain_panel(ax: Any, runs: pd.DataFrame, comm: str, colour: Any) -> list[BandPoint]:
    g = paired_gain(runs, "K", {"scheme": "local"}, {"scheme": comm})
    label = f"{comm} vs local (paired per seed)"
    n = mean_line(ax, g, "K", "gain", label, None, color=colour) if len(g) else []
    ax.axhline(0, color="grey", lw=0.8)
    ax.set(
        title=f"gain of {comm} over local",
        xlabel="number of AGVs K",
        ylabel="(W_local - W) / W_local  (%)",
    )
    return n


def _mark_fig5(ax_w: Any, ax_gain: Any, t: pd.DataFrame) -> None:
    """The paper's 54.42% gain beyond K = 30 (up to 60): on the gain axis as a line over that
    range, on the makespan axis as the makespan it implies from our local curve; and the
    paper's turning point K = 10 of the non-communication baselines."""
    gain, lo, hi = (paper_value("fig5", k) for k in ("gain_pct", "K_above", "K_max"))
    label = f"paper: comm {gain:g}% below local for K > {lo:g}"
    ax_gain.hlines(gain, lo, hi, **PAPER_STYLE, label=label)
    local = select(t, scheme="local")
    if len(local):
        k = pd.to_numeric(local["K"]).to_numpy(float)
        w = local["makespan_mean"].to_numpy(float)
        keep = (k > lo) & (k <= hi)
        order = np.argsort(k[keep])
        ax_w.plot(k[keep][order], (1 - gain / 100) * w[keep][order], **PAPER_STYLE, label=label)
    turn = paper_value("fig5_beyond10", "K")
    ax_w.axvline(
        turn, color="crimson", lw=0.8, ls=":", label=f"paper: baselines degrade beyond K = {turn:g}"
    )


# ---------------------------------------------------------------- the rest


def _gap_fig(data: SweepData, plt: Any) -> Any:
    """The table's own gap numbers (``<method>_gap``, ``sim_<scheme>_gap``: to W*, never to
    an unproven makespan); an instance without W* has no bars and says so in its label."""
    t = small_rows(data.table)
    cols = [(f"{m}_gap", method_title(m)) for m in data.sweep.methods]
    cols += [(metric.replace("_makespan", "_gap"), head) for head, metric in SIM_COLS]
    cols = [(c, lab) for c, lab in cols if f"{c}_n" in t and t[f"{c}_n"].sum() > 0]
    fig, ax = plt.subplots(figsize=(max(7, 0.9 * len(t) + 3) + 2.5, 4.5))
    width = 0.8 / max(1, len(cols))
    whiskers = False
    for i, (c, lab) in enumerate(cols):
        mean, ci = 100 * t[f"{c}_mean"].astype(float), None
        if f"{c}_ci95" in t:  # one seed has no CI: no whisker (not one of length 0)
            ci = 100 * t[f"{c}_ci95"].astype(float).where(t[f"{c}_n"] > 1)
            whiskers = whiskers or bool(ci.notna().any())
        ax.bar(
            np.arange(len(t)) + i * width,
            mean,
            width,
            yerr=None if ci is None else _cut_at_zero(mean, ci),
            error_kw={"elinewidth": 0.8, "capsize": 2},
            label=f"{lab} ({_seeds(t[f'{c}_n'])})",
        )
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
    if cols:  # beside the axes, never over a bar
        ax.legend(
            fontsize=8,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            title="mean over seeds, whiskers: 95% CI (cut at 0)" if whiskers else "one seed: no CI",
            title_fontsize=8,
        )
    return fig


def _cut_at_zero(mean: pd.Series, ci: pd.Series) -> np.ndarray:
    """Whiskers (below, above) of ``mean +- ci`` with the lower end cut at 0: a gap to the
    optimum is never negative, though with n = 3 the t interval of its mean can reach below."""
    return np.vstack([np.minimum(ci, mean), ci])


def _seeds(n: pd.Series) -> str:
    """The seed count behind a bar series: one number, or its range over the instances."""
    got = sorted({int(v) for v in n.dropna() if v > 0})
    if not got:
        return "no runs"
    return f"n = {got[0]}" if len(got) == 1 else f"n = {got[0]}-{got[-1]}"


def _table_fig(data: SweepData, plt: Any) -> Any:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    x = data.keys[0] if data.keys else None
    n = mean_line(ax, data.table, x, data.sweep.metrics[0], data.sweep.metrics[0]) if x else []
    ax.set(title=data.sweep.title, xlabel=x or "", ylabel=data.sweep.metrics[0])
    ax.grid(alpha=0.3)
    band_legend(ax, n, fontsize=8, under=False)
    return fig


def _numeric_x(data: SweepData) -> bool:
    x = data.keys[0] if data.keys else None
    if x is None or x not in data.table:
        return False
    return bool(pd.to_numeric(data.table[x], errors="coerce").notna().any())


def draw(data: SweepData, path: Path) -> Path | None:
    """The sweep's figure as a PNG (None when there is nothing to draw: no runs, or a plain
    sweep whose first axis is not numeric, such as the sensitivity sweep's figure labels,
    whose result is its table of verdicts per setting)."""
    if not len(data.table) or (data.sweep.figure == "table" and not _numeric_x(data)):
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
        fig = fig6(data, plt)
    elif kind == "fig7":
        fig = heat(data, plt, "S", "Fig. 7 (C = 60, D = 2)")
    elif kind == "fig8":
        fig = heat(data, plt, "C", "Fig. 8 (S = 1, D = 2)")
    elif kind == "gap":
        fig = _gap_fig(data, plt)
    else:
        fig = _table_fig(data, plt)
    if fig.get_layout_engine() is None:
        fig.tight_layout()

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format=path.suffix.lstrip(".").lower() or "png")
    plt.close(fig)
    return path
