"""The reproduction section: each of the paper's claims (:mod:`bench.report.paper`) judged
from our runs. 'Ours' is always computed, never copied."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from bench.report.aggregate import SweepData, mean_at, select, values
from bench.report.channel import crossover_k
from bench.report.paper import PAPER
from bench.report.tables import cell, gap_markdown, md_table, pivot_markdown, status_line
from sim.channel import ChannelConfig


@dataclass
class Claim:
    figure: str
    claim: str
    paper: str
    ours: str
    verdict: str  # "yes" | "direction only" | "no" | "not run"
    how: str

    @classmethod
    def of(cls, key: str, **fill: str) -> Claim:
        """The paper's claim ``key`` (:data:`PAPER`), not yet judged; ``fill`` completes its
        text templates."""
        p = PAPER[key]
        return cls(p.figure.format(**fill), p.claim.format(**fill), p.paper, "-", "not run", p.how)


def _gain_verdict(ours: float, paper: float, tol_pp: float) -> str:
    if abs(100 * ours - paper) <= tol_pp:
        return "yes"
    return "direction only" if ours > 0 else "no"


def claim_fig5(d: SweepData | None) -> Claim:
    c = Claim.of("fig5")
    if d is None:
        return c
    n = PAPER["fig5"].numbers
    gains = {}
    for k in values(d.table, "K"):
        if n["K_above"] < float(k) <= n["K_max"]:
            lo, co = (
                mean_at(d.table, scheme="local", K=k),
                mean_at(d.table, scheme="comm ideal", K=k),
            )
            if lo and co is not None:
                gains[k] = (lo - co) / lo
    if not gains:
        return c
    g = float(np.mean(list(gains.values())))
    each = ", ".join(f"K={k}: {100 * v:.1f}%" for k, v in gains.items())
    c.ours, c.verdict = (
        f"{100 * g:.2f}% ({each})",
        _gain_verdict(g, n["gain_pct"], n["tolerance_pp"]),
    )
    capped = [mean_at(d.table, "failed", scheme="local", K=k) or 0.0 for k in gains]
    if any(capped):
        c.ours += (
            f"; local hit the slot cap in {100 * float(np.mean(capped)):.0f}% of these "
            "runs (its makespan is then the cap, so the gain is a lower bound)"
        )
    return c


def claim_fig6(d: SweepData | None) -> Claim:
    c = Claim.of("fig6")
    if d is None or "D" not in d.table:
        return c
    comm = d.table[d.table["D"].notna()]
    local = select(d.table, scheme="local")
    local = local[local["D"].isna()] if "D" in local else local
    if not len(comm) or not len(local):
        return c
    n = PAPER["fig6"].numbers
    w_local = float(local["makespan_mean"].iloc[0])
    ds = pd.to_numeric(comm["D"]).to_numpy(float)
    near = comm.iloc[int(np.argmin(np.abs(ds - n["D"])))]
    g = (w_local - float(near["makespan_mean"])) / w_local
    best = comm.iloc[int(np.nanargmin(comm["makespan_mean"].to_numpy(float)))]
    interior = float(best["D"]) not in (ds.min(), ds.max())
    c.ours = (
        f"{100 * g:.2f}% at D = {near['D']:g}; D* = {best['D']:g} "
        f"({'interior' if interior else 'at the edge of the grid'})"
    )
    c.verdict = _gain_verdict(g, n["gain_pct"], n["tolerance_pp"])
    capped = float(local["failed_mean"].iloc[0]) if "failed_mean" in local else 0.0
    if capped > 0:
        c.ours += (
            f"; local hit the slot cap in {100 * capped:.0f}% of its runs (the gain is "
            "then a lower bound)"
        )
    return c


def claim_fig7(d: SweepData | None) -> Claim:
    c = Claim.of("fig7")
    if d is None or "S" not in d.table:
        return c
    n = PAPER["fig7"].numbers
    ks = [k for k in values(d.table, "K") if float(k) <= n["K"]]
    if not ks:
        return c
    k = ks[-1]
    sub = select(d.table, K=k)
    ss = pd.to_numeric(sub["S"]).to_numpy(float)
    w = sub["makespan_mean"].to_numpy(float)
    s_best = ss[int(np.nanargmin(w))]
    curve = ", ".join(f"S={s:g}: {v:.0f}" for s, v in sorted(zip(ss, w, strict=True)))
    c.ours = f"S* = {s_best:g} at K = {k} ({curve})"
    c.verdict = (
        "yes"
        if s_best == n["S"]
        else "direction only"
        if s_best not in (ss.min(), ss.max())
        else "no"
    )
    return c


def claim_fig8(d: SweepData | None) -> Claim:
    c = Claim.of("fig8")
    if d is None or "C" not in d.table:
        return c
    n = PAPER["fig8"].numbers
    last = int(n["tail_values"])
    totals, tails = [], []
    for k in values(d.table, "K"):
        if float(k) < n["K_min"]:
            continue
        sub = select(d.table, K=k).assign(_c=lambda x: pd.to_numeric(x["C"])).sort_values("_c")
        w = sub["makespan_mean"].to_numpy(float)
        if len(w) < last + 1:
            continue
        total = w[0] - np.nanmin(w)
        tail = np.nanmin(w[:-last]) - np.nanmin(w)
        totals.append(total / w[0])
        tails.append(tail / total if total > 0 else 0.0)
    if not totals:
        return c
    tot, tl = float(np.median(totals)), float(np.median(tails))
    c.ours = (
        f"C_min -> best: {100 * tot:.1f}% lower makespan; last three C values add "
        f"{100 * tl:.0f}% of that (medians over K >= 20)"
    )
    helps = tot > n["total_min"]
    c.verdict = "yes" if helps and tl < n["tail_max"] else "direction only" if helps else "no"
    return c


def claim_fig4() -> Claim:
    c = Claim.of("fig4c")
    n = PAPER["fig4c"].numbers
    single = ChannelConfig(int(n["C"]), 1, int(n["D"]))
    xs = {
        s: crossover_k(single, ChannelConfig(int(n["C"]), s, int(n["D"]))) for s in (2, 3, 4, 5, 10)
    }
    c.ours = ", ".join(f"S={s}: K={k}" for s, k in xs.items())
    k2 = xs[2]
    c.verdict = "yes" if k2 is not None and abs(k2 - n["K"]) <= n["tolerance_K"] else "no"
    return c


def claim_fig4a(d: SweepData | None) -> Claim:
    c = Claim.of("fig4a")
    if d is None or "panel" not in d.table:
        return c
    a = select(d.table, panel="a")
    if not len(a):
        return c
    k = values(a, "K")[-1]
    sub = select(a, K=k).assign(_d=lambda x: pd.to_numeric(x["D"])).sort_values("_d")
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
    for g in values(t, group):
        sub = select(t, **{group: g}).assign(_k=lambda x: pd.to_numeric(x["K"])).sort_values("_k")
        w = sub["makespan_mean"].to_numpy(float)
        if len(w) >= 3 and not np.isnan(w).all():
            i = int(np.nanargmin(w))
            out[g] = (float(sub["_k"].iloc[i]), 0 < i < len(w) - 1)
    return out


def claim_trend(d: SweepData | None, figure: str, group: str) -> Claim:
    what = "scheme" if group == "scheme" else f"value of {group}"
    c = Claim.of("trend", figure=figure, what=what)
    if d is None or group not in d.table or "K" not in d.table:
        return c
    turns = _turning(d.table, group)
    if not turns:
        return c
    label = "" if group == "scheme" else f"{group}="
    c.ours = ", ".join(f"{label}{cell(g)}: K*={k:g}" for g, (k, _) in turns.items())
    inner = [i for _, i in turns.values()]
    c.verdict = "yes" if all(inner) else "direction only" if any(inner) else "no"
    return c


def reproduction_markdown(datas: dict[str, SweepData]) -> str:
    """The reproduction section: every claim judged, then the figure-shaped tables."""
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
        md_table(
            ["figure", "claim", "paper", "ours", "reproduced", "how ours is computed"],
            [[c.figure, c.claim, c.paper, c.ours, c.verdict, c.how] for c in claims],
        ),
    ]
    for name in ("gap", "fig5", "fig6", "fig7", "fig8"):
        d = datas.get(name)
        pivot = (pivot_markdown(d) or gap_markdown(d)) if d is not None else ""
        if pivot and d is not None:
            lines += [
                "",
                f"### {d.sweep.title} ({d.sweep.variant})",
                "",
                status_line(d) + ".",
                "",
                pivot.rstrip(),
            ]
    return "\n".join(lines) + "\n"
