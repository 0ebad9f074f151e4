"""Reports from the results store: per sweep a CSV, a markdown table and a PNG figure, plus the
reproduction section (the paper's Section 5 claims beside our numbers).

Aggregation is over seeds at each grid point: mean and the half-width of the 95% confidence
interval of the mean, ``ci95 = t_{0.975, n-1} * s / sqrt(n)`` (Student t, sample standard
deviation ``s``; 0 when n = 1). Only runs with status ``done`` enter; ``n`` says how many.
Each sweep is reported from the variant (``quick`` or ``full``) planned most recently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bench.store import Store
from bench.sweeps import SWEEPS, Sweep, get_sweep

# t_{0.975, df} for df = 1..30; beyond, the normal quantile.
_T975 = (
    12.706,
    4.303,
    3.182,
    2.776,
    2.571,
    2.447,
    2.365,
    2.306,
    2.262,
    2.228,
    2.201,
    2.179,
    2.160,
    2.145,
    2.131,
    2.120,
    2.110,
    2.101,
    2.093,
    2.086,
    2.080,
    2.074,
    2.069,
    2.064,
    2.060,
    2.056,
    2.052,
    2.048,
    2.045,
    2.042,
)

# Point columns averaged away (the gap sweep's exact and heuristic stages share a row).
_COLLAPSE = {"stage"}


def t975(df: int) -> float:
    return _T975[df - 1] if 1 <= df <= len(_T975) else 1.960


def ci95(values: np.ndarray) -> float:
    """Half-width of the 95% CI of the mean (0 for fewer than 2 values)."""
    v = values[~np.isnan(values)]
    if len(v) < 2:
        return 0.0
    return t975(len(v) - 1) * float(np.std(v, ddof=1)) / math.sqrt(len(v))


# ====================================================================== tables
@dataclass
class SweepData:
    sweep: Sweep
    runs: pd.DataFrame  # one row per (point, seed): point columns, seed, status, metrics
    table: pd.DataFrame  # one row per point: <m>_mean, <m>_ci95, <m>_n
    keys: list[str]  # the point columns of ``table``
    planned: int


def load_runs(store: Store, name: str, variant: str) -> pd.DataFrame:
    rows = []
    for point, run in store.sweep_rows(name, variant):
        metrics = {k: _num(v) for k, v in run.metrics.items() if k not in point}
        rows.append(
            {
                **metrics,
                **point,
                "seed": run.seed,
                "status": run.status,
                "duration_s": run.duration_s,
                "version": run.version,
                "error": (run.error or "").split("\n")[0],
            }
        )
    return pd.DataFrame(rows)


def _num(v: Any) -> Any:
    if v is None:
        return np.nan
    if isinstance(v, bool):
        return float(v)
    return v


def aggregate(runs: pd.DataFrame, keys: list[str], metrics: list[str]) -> pd.DataFrame:
    """Mean, 95% CI half-width and count of each metric at each point (done runs only)."""
    done = runs[runs["status"] == "done"] if len(runs) else runs
    out = []
    for point, grp in done.groupby(keys, sort=False, dropna=False) if keys else [((), done)]:
        point = point if isinstance(point, tuple) else (point,)
        row: dict[str, Any] = dict(zip(keys, point, strict=True))
        for m in metrics:
            vals = (
                pd.to_numeric(grp[m], errors="coerce").to_numpy(float) if m in grp else np.array([])
            )
            vals = vals[~np.isnan(vals)]
            row[f"{m}_mean"] = float(vals.mean()) if len(vals) else np.nan
            row[f"{m}_ci95"] = ci95(vals)
            row[f"{m}_n"] = len(vals)
        out.append(row)
    table = pd.DataFrame(out)
    return _sorted(table, keys) if len(table) else table


def _sorted(df: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    def order(col: pd.Series) -> pd.Series:
        num = pd.to_numeric(col, errors="coerce")
        if (num.notna() | col.isna()).all():  # numeric, with missing values sorted last
            return num.fillna(np.inf)
        return col.astype(str)

    return df.sort_values(keys, key=order, kind="stable").reset_index(drop=True) if keys else df


def sweep_data(store: Store, name: str) -> SweepData | None:
    variant = store.latest_variant(name)
    if variant is None:
        return None
    sweep = get_sweep(name, quick=variant.startswith("quick")) if name in SWEEPS else None
    if sweep is None:
        return None
    runs = load_runs(store, name, variant)
    keys = [k for k in _point_keys(sweep) if k in runs.columns]
    metrics = list(sweep.metrics)
    table = aggregate(runs, keys, metrics) if len(runs) else pd.DataFrame()
    return SweepData(sweep, runs, table, keys, store.planned(name, variant))


def _point_keys(sweep: Sweep) -> list[str]:
    keys: list[str] = []
    for b in sweep.blocks:
        for k in [*b.point, *(a.name for a in b.axes)]:
            if k not in keys and k not in _COLLAPSE:
                keys.append(k)
    return keys


def fmt(mean: float, ci: float, n: int) -> str:
    if n == 0 or (isinstance(mean, float) and math.isnan(mean)):
        return "-"
    if float(mean).is_integer() and ci == 0:
        return f"{mean:.0f}"
    digits = 0 if abs(mean) >= 100 else 2 if abs(mean) >= 1 else 4
    text = f"{mean:.{digits}f}"
    return f"{text} ± {ci:.{digits}f}" if n > 1 and ci > 0 else text


def markdown(data: SweepData) -> str:
    """The sweep's table: one row per point, ``mean ± ci95`` per metric, and n."""
    t, keys = data.table, data.keys
    metrics = [m for m in data.sweep.metrics if f"{m}_n" in t and t[f"{m}_n"].sum() > 0]
    head = [*keys, *metrics, "n"]
    lines = [
        f"### {data.sweep.title} ({data.sweep.variant})",
        "",
        f"{_status_line(data)}. Cells: mean ± 95% CI half-width over seeds.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for _, r in t.iterrows():
        n = max(int(r[f"{m}_n"]) for m in metrics) if metrics else 0
        cells = [_cell(r[k]) for k in keys] + [
            fmt(r[f"{m}_mean"], r[f"{m}_ci95"], int(r[f"{m}_n"])) for m in metrics
        ]
        lines.append("| " + " | ".join([*cells, str(n)]) + " |")
    pivot = pivot_markdown(data) or gap_markdown(data)
    return "\n".join(lines) + "\n" + (f"\n{pivot}" if pivot else "")


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:g}"
    return str(v)


def _status_line(data: SweepData) -> str:
    r = data.runs
    done = int((r["status"] == "done").sum()) if len(r) else 0
    failed = int((r["status"] == "failed").sum()) if len(r) else 0
    total = float(r["duration_s"].sum()) if len(r) else 0.0
    versions = sorted(set(r["version"].dropna())) if "version" in r else []
    return (
        f"{done} runs done, {failed} failed, of {data.planned} planned; "
        f"{total:.0f} s of run time in all; code version {', '.join(versions) or '?'}"
    )


# ====================================================================== entry point
@dataclass
class ReportFiles:
    csv: list[Path]
    markdown: list[Path]
    png: list[Path]
    reproduction: Path | None


def write_report(
    store: Store, out: Path, reproduction: Path | None = None, sweeps: list[str] | None = None
) -> ReportFiles:
    """Write every stored sweep's CSV, markdown and PNG into ``out``, and the reproduction
    section into ``out/reproduction.md`` (and ``reproduction`` if given)."""
    out.mkdir(parents=True, exist_ok=True)
    files = ReportFiles([], [], [], None)
    datas: dict[str, SweepData] = {}
    names = sweeps or [n for n in SWEEPS if store.latest_variant(n) is not None]
    for name in names:
        data = sweep_data(store, name)
        if data is None or not len(data.runs):
            continue
        datas[name] = data
        csv = out / f"{name}.csv"
        data.table.to_csv(csv, index=False)
        data.runs.to_csv(out / f"{name}_runs.csv", index=False)
        md = out / f"{name}.md"
        md.write_text(markdown(data))
        files.csv.append(csv)
        files.markdown.append(md)
        png = draw(data, out / f"{name}.png")
        if png is not None:
            files.png.append(png)
    text = reproduction_markdown(datas)
    target = out / "reproduction.md"
    target.write_text(text)
    if reproduction is not None:
        splice_section(reproduction, text)
    files.reproduction = target
    return files


SECTION_BEGIN = "<!-- reproduction:begin (written by agvbench report; do not edit) -->"
SECTION_END = "<!-- reproduction:end -->"


def splice_section(path: Path, text: str) -> None:
    """Write ``text`` between the reproduction markers of ``path`` (the rest of the file is
    kept, e.g. docs/benchmarks.md's protocol), or as the whole file if it has no markers."""
    old = path.read_text() if path.exists() else ""
    if SECTION_BEGIN in old and SECTION_END in old:
        head, rest = old.split(SECTION_BEGIN, 1)
        tail = rest.split(SECTION_END, 1)[1]
        text = f"{head}{SECTION_BEGIN}\n{text.rstrip()}\n{SECTION_END}{tail}"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


# ====================================================================== figures
def _sel(t: pd.DataFrame, **where: Any) -> pd.DataFrame:
    for k, v in where.items():
        if k not in t:
            return t.iloc[0:0]
        t = t[t[k].astype(str) == str(v)]
    return t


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


def _values(t: pd.DataFrame, col: str) -> list[Any]:
    vals = list(dict.fromkeys(t[col].tolist())) if col in t else []
    try:
        return sorted(vals, key=float)
    except (TypeError, ValueError):
        return vals


def _fig4(data: SweepData, plt: Any) -> Any:
    t = data.table
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    a, bc = _sel(t, panel="a"), _sel(t, panel="bc")
    for d in _values(a, "D"):
        _panel4(axes[0], _sel(a, D=d), "throughput", f"D = {_cell(d)}")
    for s in _values(bc, "S"):
        _panel4(axes[1], _sel(bc, S=s), "p_success", f"S = {_cell(s)}")
        _panel4(axes[2], _sel(bc, S=s), "throughput", f"S = {_cell(s)}")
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
    for s in _values(data.table, "scheme"):
        _line(axes[0], _sel(data.table, scheme=s), "K", "makespan", s)
        _line(axes[1], _sel(data.table, scheme=s), "K", "collisions", s)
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
    comm = t[t["D"].notna()] if "D" in t else t.iloc[0:0]
    _line(ax, comm, "D", "makespan", "comm, channel C = S = 1", color="C0")
    xs = pd.to_numeric(comm["D"]).to_numpy(float) if len(comm) else np.array([1.0, 50.0])
    for i, ref in enumerate(("local", "comm ideal")):
        r = _sel(t, scheme=ref)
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
    t = data.table
    rows, ks = _values(t, row), _values(t, "K")
    grid = np.full((len(rows), len(ks)), np.nan)
    for i, r in enumerate(rows):
        for j, k in enumerate(ks):
            sel = _sel(t, **{row: r, "K": k})
            if len(sel):
                grid[i, j] = float(sel["makespan_mean"].iloc[0])
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    im = axes[0].imshow(grid, aspect="auto", origin="lower", cmap="viridis")
    axes[0].set_xticks(range(len(ks)), [_cell(k) for k in ks])
    axes[0].set_yticks(range(len(rows)), [_cell(r) for r in rows])
    for i in range(len(rows)):
        for j in range(len(ks)):
            if not np.isnan(grid[i, j]):
                axes[0].text(
                    j, i, f"{grid[i, j]:.0f}", ha="center", va="center", fontsize=7, color="w"
                )
    fig.colorbar(im, ax=axes[0], label="makespan W (slots)")
    axes[0].set(title=f"{title}: mean makespan", xlabel="number of AGVs K", ylabel=row)
    for r in rows:
        _line(axes[1], _sel(t, **{row: r}), "K", "makespan", f"{row} = {_cell(r)}")
    axes[1].set(
        title=f"{title}: makespan vs K, one line per {row}",
        xlabel="number of AGVs K",
        ylabel="makespan W (slots)",
    )
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    return fig


def _gap_fig(data: SweepData, plt: Any) -> Any:
    t = data.table
    cols = [
        ("greedy_makespan", "greedy"),
        ("sa_makespan", "SA/LNS"),
        ("sim_uncontrolled_makespan", "sim uncontrolled"),
        ("sim_local_makespan", "sim local"),
        ("sim_comm_makespan", "sim comm"),
        ("sim_comm_exact_makespan", "sim comm, exact plan"),
    ]
    cols = [(c, lab) for c, lab in cols if f"{c}_n" in t and t[f"{c}_n"].sum() > 0]
    fig, ax = plt.subplots(figsize=(max(7, 0.9 * len(t) + 3), 4.5))
    opt = t.get("cpsat_makespan_mean")
    width = 0.8 / max(1, len(cols))
    for i, (c, lab) in enumerate(cols):
        if opt is None:
            break
        gap = 100 * (t[f"{c}_mean"] - opt) / opt
        ax.bar(np.arange(len(t)) + i * width, gap, width, label=lab)
    ax.set_xticks(
        np.arange(len(t)) + 0.4 - width / 2,
        t["instance"].astype(str),
        rotation=45,
        ha="right",
        fontsize=7,
    )
    ax.set(title="Gap to the CP-SAT optimum", xlabel="instance", ylabel="(W - W*) / W*  (%)")
    ax.grid(alpha=0.3, axis="y")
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
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ====================================================================== reproduction
@dataclass
class Claim:
    figure: str
    claim: str
    paper: str
    ours: str
    verdict: str  # "yes" | "direction only" | "no" | "not run"
    how: str


def _mean(t: pd.DataFrame, metric: str = "makespan", **where: Any) -> float | None:
    sel = _sel(t, **where)
    if not len(sel) or f"{metric}_mean" not in sel:
        return None
    v = float(sel[f"{metric}_mean"].iloc[0])
    return None if math.isnan(v) else v


def _gain_verdict(ours: float, paper: float, tol_pp: float = 10.0) -> str:
    if abs(100 * ours - paper) <= tol_pp:
        return "yes"
    return "direction only" if ours > 0 else "no"


def claim_fig5(d: SweepData | None) -> Claim:
    c = Claim(
        "Fig. 5",
        "comm (ideal) beats local reasoning by 54.42% beyond K = 30",
        "54.42%",
        "-",
        "not run",
        "gain = (W_local - W_comm) / W_local, mean over the "
        "swept K with 30 < K <= 60; 'yes' if within 10 percentage points",
    )
    if d is None:
        return c
    gains = {}
    for k in _values(d.table, "K"):
        if 30 < float(k) <= 60:
            lo, co = _mean(d.table, scheme="local", K=k), _mean(d.table, scheme="comm ideal", K=k)
            if lo and co is not None:
                gains[k] = (lo - co) / lo
    if not gains:
        return c
    g = float(np.mean(list(gains.values())))
    each = ", ".join(f"K={k}: {100 * v:.1f}%" for k, v in gains.items())
    c.ours, c.verdict = f"{100 * g:.2f}% ({each})", _gain_verdict(g, 54.42)
    capped = [_mean(d.table, "failed", scheme="local", K=k) or 0.0 for k in gains]
    if any(capped):
        c.ours += (
            f"; local hit the slot cap in {100 * float(np.mean(capped)):.0f}% of these "
            "runs (its makespan is then the cap, so the gain is a lower bound)"
        )
    return c


def claim_fig6(d: SweepData | None) -> Claim:
    c = Claim(
        "Fig. 6",
        "comm over a C = S = 1 channel beats local by 17.27% near D = 25, "
        "with an interior optimum D*",
        "17.27% at D ≈ 25",
        "-",
        "not run",
        "gain = (W_local - W_comm(D)) / W_local at the swept D nearest 25; D* = argmin_D "
        "W_comm(D); 'yes' if the gain is within 10 pp",
    )
    if d is None or "D" not in d.table:
        return c
    comm = d.table[d.table["D"].notna()]
    local = _sel(d.table, scheme="local")
    local = local[local["D"].isna()] if "D" in local else local
    if not len(comm) or not len(local):
        return c
    w_local = float(local["makespan_mean"].iloc[0])
    ds = pd.to_numeric(comm["D"]).to_numpy(float)
    near = comm.iloc[int(np.argmin(np.abs(ds - 25)))]
    g = (w_local - float(near["makespan_mean"])) / w_local
    best = comm.iloc[int(np.nanargmin(comm["makespan_mean"].to_numpy(float)))]
    interior = float(best["D"]) not in (ds.min(), ds.max())
    c.ours = (
        f"{100 * g:.2f}% at D = {near['D']:g}; D* = {best['D']:g} "
        f"({'interior' if interior else 'at the edge of the grid'})"
    )
    c.verdict = _gain_verdict(g, 17.27)
    capped = float(local["failed_mean"].iloc[0]) if "failed_mean" in local else 0.0
    if capped > 0:
        c.ours += (
            f"; local hit the slot cap in {100 * capped:.0f}% of its runs (the gain is "
            "then a lower bound)"
        )
    return c


def claim_fig7(d: SweepData | None) -> Claim:
    c = Claim(
        "Fig. 7",
        "at K = 60 (C = 60, D = 2) the best number of selected channels is "
        "S = 10; beyond it more copies add contention",
        "S* = 10 at K = 60",
        "-",
        "not run",
        "S* = argmin_S W(S, K=60) over the swept S (our reading of the paper's "
        "garbled 'inflection point at K = 10 when the number of AGVs is 60'); 'yes' if "
        "S* = 10, 'direction only' if S* is interior (an optimum exists but elsewhere)",
    )
    if d is None or "S" not in d.table:
        return c
    ks = [k for k in _values(d.table, "K") if float(k) <= 60]
    if not ks:
        return c
    k = ks[-1]
    sub = _sel(d.table, K=k)
    ss = pd.to_numeric(sub["S"]).to_numpy(float)
    w = sub["makespan_mean"].to_numpy(float)
    s_best = ss[int(np.nanargmin(w))]
    curve = ", ".join(f"S={s:g}: {v:.0f}" for s, v in sorted(zip(ss, w, strict=True)))
    c.ours = f"S* = {s_best:g} at K = {k} ({curve})"
    c.verdict = (
        "yes" if s_best == 10 else "direction only" if s_best not in (ss.min(), ss.max()) else "no"
    )
    return c


def claim_fig8(d: SweepData | None) -> Claim:
    c = Claim(
        "Fig. 8",
        "more channels C lower the makespan, but the benefit saturates",
        "saturation in C",
        "-",
        "not run",
        "per K >= 20: total = W(C_min) - min_C W, tail = improvement added by the last "
        "three C values; 'yes' if total > 2% of W(C_min) and tail < 10% of total "
        "(median over K), 'direction only' if C helps without saturating",
    )
    if d is None or "C" not in d.table:
        return c
    totals, tails = [], []
    for k in _values(d.table, "K"):
        if float(k) < 20:
            continue
        sub = _sel(d.table, K=k).assign(_c=lambda x: pd.to_numeric(x["C"])).sort_values("_c")
        w = sub["makespan_mean"].to_numpy(float)
        if len(w) < 4:
            continue
        total = w[0] - np.nanmin(w)
        tail = np.nanmin(w[:-3]) - np.nanmin(w)
        totals.append(total / w[0])
        tails.append(tail / total if total > 0 else 0.0)
    if not totals:
        return c
    tot, tl = float(np.median(totals)), float(np.median(tails))
    c.ours = (
        f"C_min -> best: {100 * tot:.1f}% lower makespan; last three C values add "
        f"{100 * tl:.0f}% of that (medians over K >= 20)"
    )
    c.verdict = "yes" if tot > 0.02 and tl < 0.10 else "direction only" if tot > 0.02 else "no"
    return c


def crossover_k(channels: int, select: int, interval: int, k_max: int = 500) -> int | None:
    """Smallest K > 1 from which single-link throughput exceeds ``select``-link throughput for
    every larger K up to ``k_max`` (closed form of :mod:`sim.channel`)."""
    from sim.channel import parse_channel_spec, throughput

    one = parse_channel_spec(f"C={channels},S=1,D={interval}")
    many = parse_channel_spec(f"C={channels},S={select},D={interval}")
    diff = [throughput(one, k) - throughput(many, k) for k in range(2, k_max + 1)]
    last_bad = max((i for i, v in enumerate(diff) if v <= 0), default=-1)
    return None if last_bad == len(diff) - 1 else last_bad + 3


def claim_fig4() -> Claim:
    c = Claim(
        "Fig. 4(c)",
        "for C = 60, D = 2, single-link throughput overtakes multi-link at K = 72",
        "K = 72",
        "-",
        "not run",
        "closed form (DESIGN section 8): smallest K after which throughput(S=1) > "
        "throughput(S) for all larger K; 'yes' if S = 2 crosses within ±2 of 72",
    )
    try:
        xs = {s: crossover_k(60, s, 2) for s in (2, 3, 4, 5, 10)}
    except ImportError:
        return c
    c.ours = ", ".join(f"S={s}: K={k}" for s, k in xs.items())
    k2 = xs[2]
    c.verdict = "yes" if k2 is not None and abs(k2 - 72) <= 2 else "no"
    return c


def claim_fig4a(d: SweepData | None) -> Claim:
    c = Claim(
        "Fig. 4(a)",
        "with C = S = 1, a larger interval D raises throughput at high load",
        "throughput improves with larger D",
        "-",
        "not run",
        "fig4 panel (a): at the largest swept K, the D with the highest closed-form "
        "throughput; 'yes' if it is the largest swept D and throughput rises with D there",
    )
    if d is None or "panel" not in d.table:
        return c
    a = _sel(d.table, panel="a")
    if not len(a):
        return c
    k = _values(a, "K")[-1]
    sub = _sel(a, K=k).assign(_d=lambda x: pd.to_numeric(x["D"])).sort_values("_d")
    eta = sub["throughput_mean"].to_numpy(float)
    ds = sub["_d"].to_numpy(float)
    rising = bool(np.all(np.diff(eta) > 0))
    curve = ", ".join(f"D={dd:g}: {e:.3g}" for dd, e in zip(ds, eta, strict=True))
    c.ours = f"at K = {k}: {curve}"
    c.verdict = "yes" if rising else "no"
    return c


def _turning(t: pd.DataFrame, group: str) -> dict[Any, tuple[float, bool]]:
    """Per value of ``group``: the K of least mean makespan and whether it is interior."""
    out: dict[Any, tuple[float, bool]] = {}
    for g in _values(t, group):
        sub = _sel(t, **{group: g}).assign(_k=lambda x: pd.to_numeric(x["K"])).sort_values("_k")
        w = sub["makespan_mean"].to_numpy(float)
        if len(w) >= 3 and not np.isnan(w).all():
            i = int(np.nanargmin(w))
            out[g] = (float(sub["_k"].iloc[i]), 0 < i < len(w) - 1)
    return out


def claim_trend(d: SweepData | None, figure: str, group: str) -> Claim:
    what = "scheme" if group == "scheme" else f"value of {group}"
    c = Claim(
        f"{figure} (trend)",
        f"for every {what}, the makespan first falls with K "
        "(parallel production), then rises (congestion)",
        "a turning point in K",
        "-",
        "not run",
        "K* = argmin_K mean makespan per curve; 'yes' if K* is interior "
        "(neither the smallest nor the largest swept K) for every curve, 'direction only' "
        "if for some",
    )
    if d is None or group not in d.table or "K" not in d.table:
        return c
    turns = _turning(d.table, group)
    if not turns:
        return c
    label = "" if group == "scheme" else f"{group}="
    c.ours = ", ".join(f"{label}{_cell(g)}: K*={k:g}" for g, (k, _) in turns.items())
    inner = [i for _, i in turns.values()]
    c.verdict = "yes" if all(inner) else "direction only" if any(inner) else "no"
    return c


def reproduction_markdown(datas: dict[str, SweepData]) -> str:
    claims = [
        claim_fig4a(datas.get("fig4")),
        claim_fig4(),
        claim_fig5(datas.get("fig5")),
        claim_trend(datas.get("fig5"), "Fig. 5", "scheme"),
        claim_fig6(datas.get("fig6")),
        claim_fig7(datas.get("fig7")),
        claim_trend(datas.get("fig7"), "Fig. 7", "S"),
        claim_fig8(datas.get("fig8")),
    ]
    variants = ", ".join(f"{n}: {d.sweep.variant}" for n, d in datas.items()) or "none"
    lines = [
        "## Reproduction of the paper's Section 5 claims",
        "",
        "Generated by `agvbench report` from the results store (sweep variants: "
        f"{variants}). 'Paper' is the number in the paper's text (its figures are blank "
        "in our copy); 'ours' is computed from our runs, never copied. Regenerate with "
        "`for s in gap fig4 fig5 fig6 fig7 fig8; do agvbench sweep $s --db F --no-report; "
        "done; agvbench report --db F --out DIR --reproduction docs/benchmarks.md` "
        "(figures: `DIR/<sweep>.png`; sweep definitions and timings: docs/results/sweeps.md).",
        "",
        "| figure | claim | paper | ours | reproduced | how ours is computed |",
        "|---|---|---|---|---|---|",
    ]
    for c in claims:
        lines.append(f"| {c.figure} | {c.claim} | {c.paper} | {c.ours} | {c.verdict} | {c.how} |")
    for name in ("gap", "fig5", "fig6", "fig7", "fig8"):
        d = datas.get(name)
        pivot = (pivot_markdown(d) or gap_markdown(d)) if d is not None else ""
        if pivot and d is not None:
            lines += [
                "",
                f"### {d.sweep.title} ({d.sweep.variant})",
                "",
                _status_line(d) + ".",
                "",
                pivot.rstrip(),
            ]
    return "\n".join(lines) + "\n"


# ====================================================================== pivots
_PIVOTS: dict[str, tuple[str, str]] = {  # figure -> (row column, column column) of makespan
    "fig5": ("K", "scheme"),
    "fig6": ("D", "scheme"),
    "fig7": ("S", "K"),
    "fig8": ("C", "K"),
}


def pivot_markdown(data: SweepData, metric: str = "makespan") -> str:
    """Mean ``metric`` (± 95% CI) laid out like the figure: rows x columns; '' if n/a."""
    if data.sweep.figure not in _PIVOTS or not len(data.table):
        return ""
    rcol, ccol = _PIVOTS[data.sweep.figure]
    t = data.table
    if rcol not in t or ccol not in t or f"{metric}_mean" not in t:
        return ""
    t = t[t[rcol].notna()]  # fig6's references have no D: shown below the table
    rows, cols = _values(t, rcol), _values(t, ccol)
    if data.sweep.figure == "fig5":
        from bench.sweeps import SCHEMES

        cols = [c for c in SCHEMES if c in cols] + [c for c in cols if c not in SCHEMES]
    lines = [
        f"{metric} (mean ± 95% CI over seeds), {rcol} down, {ccol} across:",
        "",
        "| " + " | ".join([f"{rcol} \\ {ccol}", *map(_cell, cols)]) + " |",
        "|" + "---|" * (len(cols) + 1),
    ]
    for r in rows:
        cells = []
        for c in cols:
            sel = _sel(t, **{rcol: r, ccol: c})
            cells.append(
                fmt(
                    sel[f"{metric}_mean"].iloc[0],
                    sel[f"{metric}_ci95"].iloc[0],
                    int(sel[f"{metric}_n"].iloc[0]),
                )
                if len(sel)
                else "-"
            )
        lines.append("| " + " | ".join([_cell(r), *cells]) + " |")
    if data.sweep.figure == "fig6":  # the D-independent references
        for ref in ("local", "comm ideal"):
            sel = _sel(data.table, scheme=ref)
            if len(sel):
                v = fmt(
                    sel[f"{metric}_mean"].iloc[0],
                    sel[f"{metric}_ci95"].iloc[0],
                    int(sel[f"{metric}_n"].iloc[0]),
                )
                lines.append(f"\nReference without a channel: {ref} = {v}.")
    return "\n".join(lines) + "\n"


_GAP_COLS: tuple[tuple[str, str, str], ...] = (  # header, metric, kind (n: number, p: percent)
    ("K", "n_agents", "n"),
    ("tasks", "n_tasks", "n"),
    ("W* CP-SAT", "cpsat_makespan", "n"),
    ("CP-SAT s", "cpsat_time_s", "n"),
    ("W* MILP", "milp_makespan", "n"),
    ("MILP s", "milp_time_s", "n"),
    ("greedy gap", "greedy_gap", "p"),
    ("SA/LNS gap", "sa_gap", "p"),
    ("sim uncontrolled", "sim_uncontrolled_makespan", "n"),
    ("sim local", "sim_local_makespan", "n"),
    ("sim comm", "sim_comm_makespan", "n"),
    ("sim comm, exact plan", "sim_comm_exact_makespan", "n"),
)


_VALID = ("cpsat_valid", "milp_valid", "greedy_valid", "sa_valid")


def gap_markdown(data: SweepData) -> str:
    """The gap table: optimum and solve times, estimated gaps (W - W*) / W* in %, then the
    simulated makespans; means ± 95% CI over the heuristic seeds. Summary line at the end."""
    t = data.table
    if data.sweep.figure != "gap" or not len(t):
        return ""
    lines = [
        "| instance | " + " | ".join(h for h, _, _ in _GAP_COLS) + " |",
        "|" + "---|" * (len(_GAP_COLS) + 1),
    ]
    for _, r in t.iterrows():
        cells = []
        for _, m, kind in _GAP_COLS:
            mean, ci, n = r.get(f"{m}_mean"), r.get(f"{m}_ci95", 0.0), int(r.get(f"{m}_n", 0))
            if kind == "p" and n:
                cells.append(f"{100 * mean:.1f}%" + (f" ± {100 * ci:.1f}" if ci >= 5e-4 else ""))
            else:
                cells.append(fmt(mean, ci, n))
        lines.append(f"| {str(r['instance']).removeprefix('small-')} | " + " | ".join(cells) + " |")
    summary = []
    checked = [(m, t[f"{m}_mean"], t[f"{m}_n"]) for m in _VALID if f"{m}_mean" in t]
    n_plans = sum(int((mean * n).sum()) for _, mean, n in checked if n.sum() > 0)
    n_all = sum(int(n.sum()) for _, _, n in checked)
    if n_all:
        summary.append(
            f"{n_plans} of {n_all} plans (CP-SAT, MILP, greedy, SA/LNS) pass the "
            "independent validator"
        )
    for label, m in (("greedy", "greedy_gap"), ("SA/LNS", "sa_gap")):
        if f"{m}_mean" in t and t[f"{m}_n"].sum() > 0:
            v = t[f"{m}_mean"].dropna()
            summary.append(f"{label} gap median {100 * v.median():.1f}%, max {100 * v.max():.1f}%")
    opt = t.get("cpsat_makespan_mean")
    for label, m in (
        ("uncontrolled", "sim_uncontrolled_makespan"),
        ("local", "sim_local_makespan"),
        ("comm", "sim_comm_makespan"),
        ("comm with the exact plan", "sim_comm_exact_makespan"),
    ):
        if opt is not None and f"{m}_mean" in t and t[f"{m}_n"].sum() > 0:
            ratio = (t[f"{m}_mean"] / opt).dropna()
            summary.append(f"simulated {label} / W* mean {ratio.mean():.2f}")
    return "\n".join(lines) + "\n\n" + "; ".join(summary) + ".\n"
