"""Claims of the channel figures (6, 7, 8) and the Fig. 4(c) readings table: judged from the
runs with 95% CIs, each against the reference bands and readings of docs/channel.md."""

from __future__ import annotations

import math

import pandas as pd

from bench.experiments.paper_sweeps import EXTRA, NO_CONTENTION_C
from bench.report.aggregate import SweepData, select, values
from bench.report.channel import approx_crossover_load, crossover_k
from bench.report.claims import Claim, MeanCI, apart, mean_ci, pm
from bench.report.paper import PAPER
from bench.report.tables import main_rows, md_table
from sim.channel import ChannelConfig, throughput


def _curve(t: pd.DataFrame, scheme: str) -> list[tuple[float, MeanCI]]:
    """(D, mean ± CI) of one scheme's D sweep, by D."""
    rows = select(t, scheme=scheme)
    out = [(float(dv), mean_ci(rows, D=dv)) for dv in values(rows[rows["D"].notna()], "D")]
    return [(dv, x) for dv, x in out if x is not None]


def claim_fig6(d: SweepData | None) -> Claim:
    c = Claim.of("fig6", d)
    if d is None or "D" not in d.table:
        return c
    n, t = PAPER["fig6"].numbers, main_rows(d.table)
    local, silent = mean_ci(t, scheme="local"), mean_ci(t, scheme="comm silent")
    comm, tdma = _curve(t, "comm"), _curve(t, "comm tdma")
    if local is None or not comm:
        return c

    def gain(x: MeanCI) -> float:
        return (local[0] - x[0]) / local[0]

    d_near, w_near = min(comm, key=lambda dx: abs(dx[0] - n["D"]))
    d_best = min(comm, key=lambda dx: dx[1][0])[0]
    edge = d_best in (comm[0][0], comm[-1][0])
    parts = [
        f"contention: {100 * gain(w_near):.2f}% at D = {d_near:g} (W = {pm(w_near)} vs local "
        f"{pm(local)}); D* = {d_best:g} ({'at the edge of the grid' if edge else 'interior'})"
    ]
    if silent is not None:
        same = sum(abs(x[0] - silent[0]) < 1e-9 for _, x in comm)
        parts.append(
            f"silent band: {100 * gain(silent):.2f}% (the fallback alone; contention equals it "
            f"at {same} of {len(comm)} D)"
        )
    if tdma:
        at = dict(tdma).get(d_near)
        enough = [dv for dv, x in tdma if 100 * gain(x) >= n["gain_pct"]]
        need = (
            f"{n['gain_pct']}% needs contention-free delivery every D <= {max(enough):g} slots"
            if enough
            else f"no swept D gives {n['gain_pct']}%, not even tdma at D = {tdma[0][0]:g}"
        )
        parts.append(
            (f"tdma band: {100 * gain(at):.2f}% at D = {d_near:g}; " if at else "tdma band: ")
            + need
        )
    c.ours = "; ".join(parts)
    c.verdict = (
        "reproduced" if abs(100 * gain(w_near) - n["gain_pct"]) <= n["tolerance_pp"] else "refuted"
    )
    return c


def _by_s(t: pd.DataFrame, k: object) -> list[tuple[float, MeanCI]]:
    rows = select(t, K=k)
    out = [(float(s), mean_ci(rows, S=s)) for s in values(rows, "S")]
    return [(s, x) for s, x in out if x is not None]


def _curve_text(curve: list[tuple[float, MeanCI]]) -> str:
    return ", ".join(f"S={s:g}: {pm(x)}" for s, x in curve)


def _reading_k60(c: Claim, t: pd.DataFrame) -> Claim:
    n = PAPER["fig7_k60"].numbers
    ks = [k for k in values(t, "K") if float(k) <= n["K"]]
    curve = _by_s(t, ks[-1]) if ks else []
    if not curve:
        return c
    s_best, w_best = min(curve, key=lambda sx: sx[1][0])
    c.ours = f"S* = {s_best:g} at K = {ks[-1]} ({_curve_text(curve)})"
    w10 = dict(curve).get(n["S"])
    if s_best == n["S"]:
        c.verdict = "reproduced"
    elif w10 is not None:
        c.verdict = "refuted" if apart(w_best, w10) else "unresolved"
    return c


def _reading_k10(c: Claim, t: pd.DataFrame) -> Claim:
    k0 = PAPER["fig7_k10"].numbers["K"]
    low, high = _by_s(t, int(k0)), _by_s(t, values(t, "K")[-1] if "K" in t else None)
    if not low or not high:
        return c
    s_low, w_low = min(low, key=lambda sx: sx[1][0])
    s_high = min(high, key=lambda sx: sx[1][0])[0]
    one = dict(low).get(1.0)
    others = [x for s, x in low if s != 1.0]
    c.ours = (
        f"S* = {s_low:g} at K = {int(k0)} ({_curve_text(low)}); S* = {s_high:g} at the largest K"
    )
    if one is None or not others:
        return c
    best_other = min(others, key=lambda x: x[0])
    if s_low > 1 and apart(w_low, one) and s_high < s_low:
        c.verdict = "reproduced"
    elif s_low == 1 and apart(one, best_other):
        c.verdict = "refuted"
    else:
        c.verdict = "unresolved"
    return c


def claim_fig7(d: SweepData | None) -> list[Claim]:
    """Both readings of the garbled sentence, on the paper's downlink and on broadcast-to-all."""
    out = []
    for label, rows in (("", main_rows), (" downlink=all", _broadcast)):
        a, b = Claim.of("fig7_k60", d), Claim.of("fig7_k10", d)
        a.figure, b.figure = a.figure.replace(")", f"{label})"), b.figure.replace(")", f"{label})")
        if d is not None and "S" in d.table:
            t = rows(d.table)
            if len(t):
                a, b = _reading_k60(a, t), _reading_k10(b, t)
        out += [a, b]
    return out


def _broadcast(t: pd.DataFrame) -> pd.DataFrame:
    return select(t, **{EXTRA: "downlink=all"})


def claim_fig8(d: SweepData | None) -> Claim:
    c = Claim.of("fig8", d)
    if d is None or "C" not in d.table:
        return c
    n, t = PAPER["fig8"].numbers, main_rows(d.table)
    parts, helps, saturates = [], [], []
    for k in values(t, "K"):
        if float(k) < n["K_min"]:
            continue
        rows = select(t, K=k)
        curve = [(float(cv), mean_ci(rows, C=cv)) for cv in values(rows, "C")]
        free = dict(curve).get(float(NO_CONTENTION_C))
        finite = [(cv, x) for cv, x in curve if cv != NO_CONTENTION_C and x is not None]
        if free is None or len(finite) < 2:
            continue
        w0 = finite[0][1]
        helps.append(w0[0] > free[0] and apart(w0, free))
        # C_sat: from here on, no finite C is distinguishable from no contention
        sat = next((cv for i, (cv, _) in enumerate(finite)
                    if not any(apart(x, free) for _, x in finite[i:])), None)  # fmt: skip
        saturates.append(sat is not None and sat < finite[-1][0])
        where = f"C_sat = {sat:g}" if sat is not None else "no C reaches it"
        parts.append(f"K={k}: {pm(w0)} at C={finite[0][0]:g}, {pm(free)} no contention, {where}")
    if not parts:
        return c
    c.ours = "; ".join(parts)
    if not any(helps):
        c.verdict = "unresolved"
    elif all(s for s, h in zip(saturates, helps, strict=True) if h):
        c.verdict = "reproduced"
    else:
        c.verdict = "refuted" if not any(saturates) else "unresolved"
    return c


# ---------------------------------------------------------------- Fig. 4(c) readings
def readings_72() -> str:
    """What would put the S = 1 vs S = 2 throughput crossover at K = 72 (C = 60, D = 2): each
    reading computed from the closed form (the paper's own formula)."""
    n = PAPER["fig4c"].numbers
    c, dd, target = int(n["C"]), int(n["D"]), int(n["K"])

    def cross(ch: int, sigma: float = 0.0, kmax: int = 400) -> int | None:
        return crossover_k(ChannelConfig(ch, 1, dd, sigma), ChannelConfig(ch, 2, dd, sigma), kmax)

    base = cross(c)
    two = ChannelConfig(c, 2, dd)
    peak = max(range(1, 400), key=lambda k: throughput(two, k))
    sigma = next((s / 100 for s in range(0, 91) if (cross(c, s / 100) or 0) >= target), math.nan)
    chans = next((ch for ch in range(c, 3 * c) if (cross(ch) or 0) >= target), None)
    d_real = (target - 1) / (c * approx_crossover_load(2))
    rows = [
        ["ours (the paper's formula as printed)", f"C={c}, D={dd}, sigma=0", f"K = {base}"],
        ["S = 2 throughput peak read as the crossover", f"C={c}, D={dd}", f"K = {peak}"],
        ["a per-copy error sigma", f"C={c}, D={dd}", f"sigma = {sigma:.2f}: K = {cross(c, sigma)}"],
        ["more channels", f"D={dd}, sigma=0", f"C = {chans}: K = {cross(chans) if chans else '-'}"],
        ["a longer interval (large-C approximation K = 1 + C D G*)", f"C={c}",
         f"D = {d_real:.2f}"],
    ]  # fmt: skip
    for step in (10, 12, 24):
        first = step * math.ceil((base or 0) / step)
        rows.append(
            ["a coarse K grid (first grid K past the crossover)", f"K step {step}", f"K = {first}"]
        )
    return md_table(["reading", "setting", "gives"], rows)
