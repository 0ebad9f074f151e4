"""The pieces every report figure shares: the paper-value marker, 95% CI bands and their
legend, colours, row selection, the paired gain, and the legend under the axes. A module of
its own so that the figure modules and the channel report import it down-hill."""

from __future__ import annotations

import textwrap
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from bench.experiments.paper_sweeps import EXTRA
from bench.report.aggregate import select
from bench.report.paired import paired
from bench.report.paper import PAPER

#: the marker style of a paper value (one look on every figure)
PAPER_STYLE: dict[str, Any] = {"color": "crimson", "lw": 1.6, "ls": "--", "zorder": 5}


def paper_value(claim: str, key: str) -> float:
    """The paper's number ``key`` of ``claim`` (bench.report.paper)."""
    return float(PAPER[claim].numbers[key])


#: one point behind a shaded band: (curve label, x axis name, x value, seed count)
BandPoint = tuple[str, str, float, int]


def ci_label(points: Sequence[BandPoint], what: str = "shaded") -> str:
    """The legend entry of the shaded bands (``what``: how they are drawn), with the seed
    count behind each point as the runs give it: one count, or the most common one and where
    the others are (the verdict points carry more seeds than the grid)."""
    counts = Counter(n for *_, n in points)
    main = max(counts, key=lambda n: (counts[n], -n))
    if len(counts) == 1:
        return f"{what}: 95% CI of the mean (n = {main} seeds)"
    others = [
        f"{n} {_where([p for p in points if p[3] == n], points)}"
        for n in sorted(counts)
        if n != main
    ]
    return f"{what}: 95% CI of the mean (n = {main} seeds per point; {'; '.join(others)})"


def _where(some: Sequence[BandPoint], every: Sequence[BandPoint]) -> str:
    """Where the points ``some`` lie: their x values, and the curves when not every curve."""
    xs: dict[str, list[float]] = {}
    for curve, _, x, _ in some:
        xs.setdefault(curve, []).append(x)
    axis = some[0][1]
    groups: dict[tuple[float, ...], list[str]] = {}
    for curve, got in xs.items():
        groups.setdefault(tuple(sorted(set(got))), []).append(curve)
    curves = {p[0] for p in every}
    out = []
    for vals, names in groups.items():
        at = f"at {axis} = " + ", ".join(f"{v:g}" for v in vals)
        if len(names) == len(curves):
            out.append(at)
        elif {x for c, _, x, _ in every if c in names} == set(vals):  # all of these curves
            out.append("on " + _names(names))
        else:
            out.append(f"{at} on " + _names(names))
    return " and ".join(out)


def _names(curves: list[str]) -> str:
    """Curve labels joined, one shared ``name = `` said once (K = 2, 10, not K = 2, K = 10)."""
    head = curves[0].split(" = ")[0] + " = "
    if len(curves) > 1 and all(c.startswith(head) and c.count(" = ") == 1 for c in curves):
        return head + ", ".join(c[len(head) :] for c in curves)
    return ", ".join(curves)


def mean_line(
    ax: Any,
    t: pd.DataFrame,
    x: str,
    metric: str,
    label: str,
    floor: float | None = 0.0,
    band: bool = True,
    **kw: Any,
) -> list[BandPoint]:
    """Mean with a shaded 95% CI band (unless not ``band``), sorted by ``x``; the band is
    clipped at ``floor`` (0: a count or a makespan is never negative; None for a gain);
    returns the seed count behind each point of the band (empty: no band)."""
    if not len(t) or f"{metric}_mean" not in t:
        return []
    t = t.assign(_x=pd.to_numeric(t[x], errors="coerce")).sort_values("_x")
    xs, m, c = (
        t["_x"].to_numpy(float),
        t[f"{metric}_mean"].to_numpy(float),
        t[f"{metric}_ci95"].to_numpy(float),
    )
    (ln,) = ax.plot(xs, m, marker="o", ms=3, label=label, **kw)
    if not band or not np.nansum(c) > 0:
        return []
    low = m - c if floor is None else np.maximum(m - c, floor)
    ax.fill_between(xs, low, m + c, alpha=0.2, color=ln.get_color())
    ns = t[f"{metric}_n"].to_numpy()
    return [(label, x, float(v), int(n)) for v, n in zip(xs, ns, strict=True) if n > 0]


def band_legend(
    ax: Any,
    bands: Sequence[BandPoint],
    *more: Any,
    under: bool = True,
    drop: tuple[str, ...] = (),
    **kw: Any,
) -> Any:
    """The axes' legend (and ``more`` axes' entries, e.g. a twin's; not the labels in
    ``drop``), with the band entry when a band was drawn (``bands``: its points, from
    :func:`mean_line`); ``under``: below the axes, never over a curve."""
    from matplotlib.patches import Patch

    handles, labels = [], []
    for a in (ax, *more):
        for h, lab in zip(*a.get_legend_handles_labels(), strict=True):
            if lab not in drop:
                handles.append(h)
                labels.append(lab)
    if bands:
        handles.append(Patch(color="grey", alpha=0.25))
        labels.append(wrapped(ci_label(bands)) if under else ci_label(bands))
    if under:
        kw = {"loc": "upper center", "bbox_to_anchor": (0.5, -0.13), "frameon": False, **kw}
        kw.setdefault("ncol", 1)
    return ax.legend(handles, labels, fontsize=kw.pop("fontsize", 7), **kw)


def wrapped(label: str, width: int = 52) -> str:
    """A long legend entry on several lines: under the axes it stays within their width, and
    two panels' legends side by side do not run into each other."""
    return textwrap.fill(label, width, break_long_words=False, break_on_hyphens=False)


def colours(n: int, cmap: str = "viridis") -> list[Any]:
    """``n`` distinct colours: tab10 up to 10, else an ordered sample of ``cmap``."""
    import matplotlib

    if n <= 10:
        return [matplotlib.colormaps["tab10"](i) for i in range(n)]
    return [matplotlib.colormaps[cmap](v) for v in np.linspace(0.0, 0.92, n)]


def where(t: pd.DataFrame, cond: dict[str, Any]) -> pd.DataFrame:
    """:func:`~bench.report.aggregate.select` where a value None selects the rows without
    that column's value (the figure's own grid, not a variant beside it)."""
    for k, v in cond.items():
        if v is not None:
            t = select(t, **{k: v})
        elif k in t:
            t = t[t[k].isna()]
    return t


def paired_gain(
    runs: pd.DataFrame, x: str, base: dict[str, Any], other: dict[str, Any]
) -> pd.DataFrame:
    """Per value of ``x``: the gain ``100 (W_base - W_other) / W_base`` of each seed (the two
    runs of one seed share instance and channel), its mean, 95% CI and n. ``base`` is paired
    on ``x`` too when its runs have it (Fig. 5's local at each K), else on the seed only
    (Fig. 6's local, which has no D)."""
    done = runs[runs["status"] == "done"] if len(runs) else runs
    if EXTRA in done:  # a variant beside the grid (e.g. the literal A*) only when asked for
        base, other = ({EXTRA: None, **w} for w in (base, other))
    b, o = where(done, base), where(done, other)
    if not len(b) or not len(o) or "makespan" not in done:
        return pd.DataFrame(columns=[x, "gain_mean", "gain_ci95", "gain_n"])
    on = ["seed", x] if x in b and b[x].notna().any() else ["seed"]
    pairs = o.merge(b[[*on, "makespan"]], on=on, suffixes=("", "_base"))
    pairs = pairs.assign(
        gain=100 * (pairs["makespan_base"] - pairs["makespan"]) / pairs["makespan_base"]
    )
    rows = []
    for xv, grp in pairs.groupby(x, sort=True):
        test = paired(pd.to_numeric(grp["gain"], errors="coerce"))  # the verdicts' own test
        rows.append({x: xv, "gain_mean": test.mean, "gain_ci95": test.half, "gain_n": test.n})
    return pd.DataFrame(rows)


def below(ax: Any, **kw: Any) -> Any:
    """The legend under the axes, never over a curve."""
    ncol = min(3, max(1, len(ax.get_legend_handles_labels()[0])))
    return ax.legend(
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=ncol,
        fontsize=7,
        title_fontsize=7,
        frameon=False,
        **kw,
    )
