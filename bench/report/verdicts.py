"""The pieces every verdict row is built from: a claim's row, the outcome of judging it, and
per-seed access to a sweep's runs (every scheme at one seed shares its instance and channel
trace, so claims are judged on per-seed differences, :mod:`bench.report.paired`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from bench.experiments.paper_sweeps import EXTRA
from bench.report.aggregate import select
from bench.report.paired import Paired, combine_all, direction, locate, paired


@dataclass
class Claim:
    """One row of the reproduction table."""

    figure: str
    claim: str
    paper: str
    ours: str
    test: str
    verdict: str  # "reproduced" | "refuted" | "unresolved" | "not run"
    sensitivity: str
    how: str
    command: str


@dataclass(frozen=True)
class Outcome:
    """What judging a claim on some runs gave: the verdict, our numbers and the test."""

    verdict: str
    ours: str
    test: str


Judge = Callable[[pd.DataFrame], Outcome | None]


def main_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs of the figure's own grid (no variant beside it)."""
    return runs[runs[EXTRA].isna()] if EXTRA in runs else runs


@dataclass(frozen=True)
class Row:
    """A verdict row: the paper's claim, the sweep whose runs judge it, the runs it reads."""

    key: str  # the claim in PAPER
    sweep: str | None  # None: closed form
    judge: Judge | None
    runs: Callable[[pd.DataFrame], pd.DataFrame] = main_runs
    label: str = ""  # added to the figure column (a variant)
    fill: tuple[tuple[str, str], ...] = ()  # PAPER text templates


def done(runs: pd.DataFrame) -> pd.DataFrame:
    return runs[runs["status"] == "done"] if "status" in runs else runs


def variant_runs(label: str) -> Callable[[pd.DataFrame], pd.DataFrame]:
    def pick(runs: pd.DataFrame) -> pd.DataFrame:
        return select(runs, **{EXTRA: label})

    return pick


def cube(runs: pd.DataFrame, by: Sequence[str], metric: str = "makespan") -> pd.DataFrame:
    """``metric`` per seed (rows) at each combination of ``by`` (columns), over done runs
    (a missing label is "-").
    Only the points with more than half the largest seed count are kept: the verdict points
    (20 seeds) and not the figure's grid around them (5 seeds); a quick sweep keeps all.
    Missing values stay NaN: a judge drops the seeds incomplete over the columns it uses."""
    runs = done(runs)
    if not len(runs) or metric not in runs or any(b not in runs for b in by):
        return pd.DataFrame()
    rows = runs.copy()
    for b in by:  # a point without this label (a reference without D) is labelled "-"
        rows[b] = rows[b].astype(object).where(rows[b].notna(), "-")
    vals = pd.to_numeric(rows[metric], errors="coerce")
    keys = [tuple(_num(v) for v in t) for t in rows[list(by)].itertuples(index=False)]
    frame = pd.DataFrame({"seed": rows["seed"].to_numpy(), "key": keys, "v": vals.to_numpy()})
    frame = frame.dropna(subset=["v"]).drop_duplicates(["seed", "key"])
    if not len(frame):
        return pd.DataFrame()
    wide = frame.pivot(index="seed", columns="key", values="v")
    counts = wide.notna().sum()
    return wide[[c for c in wide.columns if counts[c] > counts.max() / 2]]


def _num(v: Any) -> Any:
    """A point label as a number where it is one (K, S, D, C), else as given."""
    if isinstance(v, int | float | np.integer | np.floating):
        return float(v)
    try:
        return float(v)
    except (TypeError, ValueError):
        return v


def levels(c: pd.DataFrame, *fixed: Any) -> list[float]:
    """The numeric values of the next ``by`` column present for the leading labels
    ``fixed``, sorted."""
    n = len(fixed)
    out = {k[n] for k in c.columns if tuple(k[:n]) == tuple(_num(f) for f in fixed)}
    return sorted(v for v in out if not isinstance(v, str))


def series(c: pd.DataFrame, *keys: tuple[Any, ...]) -> np.ndarray:
    """The per-seed values at ``keys`` (a seeds x keys array over the seeds complete there)."""
    cols = [tuple(_num(v) for v in k) for k in keys]
    if any(k not in c.columns for k in cols):
        return np.empty((0, len(cols)))
    return c[cols].dropna().to_numpy(float)


def numeric(test: Paired, target: float, unit: str, digits: int = 2) -> tuple[str, str]:
    """(verdict, how far) of a numeric claim: the paper's ``target`` inside our CI or not
    (a distance in % is in percentage points)."""
    verdict, by = locate(test, target)
    if verdict == "refuted":
        side = "above" if target > test.hi else "below"
        far = f"{by:.{digits}f}{' pp' if unit == '%' else unit}"
        return verdict, f"the paper's {target:g}{unit} lies {far} {side} our CI"
    if verdict == "reproduced":
        return verdict, f"the paper's {target:g}{unit} lies inside our CI"
    return verdict, "no CI (fewer than 2 seeds)"


def trend(c: pd.DataFrame, group: Any, name: str, axis: str = "K") -> tuple[str, str, str] | None:
    """One curve's turning point over the last ``by`` column: K* = argmin of the mean; the
    curve falls to it and rises after it if W(first) - W(K*) > 0 and W(last) - W(K*) > 0,
    each paired. K* at an end: refuted if the end beats its neighbour, else unresolved.
    (K* is chosen from the same seeds, so the tests lean towards 'reproduced'.)"""
    xs = levels(c, group)
    w = series(c, *[(group, x) for x in xs])
    if len(xs) < 3 or not len(w):
        return None
    i = int(np.argmin(w.mean(axis=0)))
    label = f"{name}: {axis}* = {xs[i]:g}"
    if 0 < i < len(xs) - 1:
        fall, rise = paired(w[:, 0] - w[:, i]), paired(w[:, -1] - w[:, i])
        verdicts = (direction(fall), direction(rise))
        text = f"{label}, falls {fall.text(digits=0)}, rises {rise.text(digits=0)}"
        return combine_all(verdicts), f"{label} (of {', '.join(f'{x:g}' for x in xs)})", text
    j = 1 if i == 0 else len(xs) - 2
    edge = paired(w[:, j] - w[:, i])
    verdict = "refuted" if direction(edge) == "reproduced" else "unresolved"
    return verdict, f"{label} (at the edge)", f"{label}, next {axis} worse by {edge.text(digits=0)}"
