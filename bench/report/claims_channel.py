"""Claims of the channel figures (6, 7, 8), the paper's key finding 3 (scheduling optimum vs
throughput optimum), reservation vs contention, and the Fig. 4(c) readings table; each judged
by a paired test on per-seed differences (:mod:`bench.report.verdicts`)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pandas as pd

from bench.experiments.paper_sweeps import FALLBACK, LITERAL
from bench.report.channel import approx_crossover_load, crossover_k
from bench.report.paired import combine_all, combine_any, direction, locate, paired
from bench.report.paper import PAPER
from bench.report.tables import md_table
from bench.report.verdicts import (
    Judge,
    Outcome,
    Row,
    cube,
    levels,
    main_runs,
    numeric,
    series,
    trend,
    variant_runs,
)
from sim.channel import ChannelConfig, throughput

LOCAL = ("local", "-")  # Fig. 6's reference without a channel


# ---------------------------------------------------------------- Fig. 6
def _fig6(runs: pd.DataFrame) -> pd.DataFrame:
    return cube(runs, ["scheme", "D"])


def _gains(c: pd.DataFrame, scheme: str, d: float) -> np.ndarray:
    """Per seed: (W_local - W(D)) / W_local in %."""
    w = series(c, LOCAL, (scheme, d))
    return np.asarray(100 * (w[:, 0] - w[:, 1]) / w[:, 0]) if len(w) else np.empty(0)


def _reaching(c: pd.DataFrame, target: float) -> list[str]:
    """Every (curve, D) whose paired gain CI contains ``target``."""
    out = []
    for scheme in sorted({k[0] for k in c.columns} - {"local", "comm ideal", "comm silent"}):
        for d in levels(c, scheme):
            if locate(paired(_gains(c, scheme, d)), target)[0] == "reproduced":
                out.append(f"{scheme} at D = {d:g}")
    return out


def gain_judge(scheme: str) -> Judge:
    """Fig. 6's gain over local at the D nearest 25 for one curve; the row also lists every
    swept reading whose CI contains the paper's 17.27%."""

    def judge(runs: pd.DataFrame) -> Outcome | None:
        n, c = PAPER["fig6"].numbers, _fig6(runs)
        ds = levels(c, scheme)
        if not ds or LOCAL not in c.columns:
            return None
        d0 = min(ds, key=lambda d: abs(d - n["D"]))
        test = paired(_gains(c, scheme, d0))
        verdict, far = numeric(test, n["gain_pct"], "%")
        reach = _reaching(c, n["gain_pct"])
        ours = f"{test.mean:.2f}% at D = {d0:g}; {far}; {n['gain_pct']}% inside the CI of: " + (
            ", ".join(reach) if reach else "no swept curve and D"
        )
        return Outcome(verdict, ours, f"gain per seed {test.text(unit='%')}")

    return judge


def judge_fig6_dstar(runs: pd.DataFrame) -> Outcome | None:
    c = _fig6(runs)
    got = trend(c, "comm", "contention", axis="D")
    return None if got is None else Outcome(*got)


def judge_kf3_d(runs: pd.DataFrame) -> Outcome | None:
    """Fig. 6 against Fig. 4: the makespan-optimal D vs the throughput-optimal D (C = S = 1,
    K = 60, closed form over the same D)."""
    c = _fig6(runs)
    ds = levels(c, "comm")
    if len(ds) < 2:
        return None
    k = int(PAPER["kf3_d"].numbers["K"])
    d_thr = max(ds, key=lambda d: throughput(ChannelConfig(1, 1, int(d)), k))
    return _optimum_apart(c, "comm", ds, d_thr, "D")


def _optimum_apart(c: pd.DataFrame, group: object, xs: list[float], x_thr: float, axis: str
                   ) -> Outcome | None:  # fmt: skip
    """The makespan-optimal x against the throughput-optimal ``x_thr``: reproduced if W at
    ``x_thr`` is above W at the makespan optimum (paired); if the two coincide, refuted when
    the runner-up is worse (paired), else unresolved."""
    w = series(c, *[(group, x) for x in xs])
    if not len(w):
        return None
    order = np.argsort(w.mean(axis=0))
    best, i_thr = int(order[0]), xs.index(x_thr)
    ours = f"{axis}* (makespan) = {xs[best]:g}, {axis} (throughput) = {x_thr:g}"
    if best != i_thr:
        test = paired(w[:, i_thr] - w[:, best])
        return Outcome(
            direction(test), ours, f"W({axis}={x_thr:g}) - W({axis}={xs[best]:g}) {test.text()}"
        )
    second = int(order[1])
    test = paired(w[:, second] - w[:, best])
    verdict = "refuted" if direction(test) == "reproduced" else "unresolved"
    return Outcome(verdict, ours + " (they coincide)", f"runner-up worse by {test.text()}")


def judge_reservation(runs: pd.DataFrame) -> Outcome | None:
    """Reservation (tdma) vs contention at K/C = 60: per seed, the mean over the common D of
    (W_contention - W_tdma) / W_contention."""
    c = _fig6(runs)
    ds = sorted(set(levels(c, "comm")) & set(levels(c, "comm tdma")))
    w = series(c, *[("comm", d) for d in ds], *[("comm tdma", d) for d in ds])
    if not ds or not len(w):
        return None
    a, b = w[:, : len(ds)], w[:, len(ds) :]
    test = paired(100 * ((a - b) / a).mean(axis=1))
    each = ", ".join(
        f"D={d:g}: {x:.0f} vs {y:.0f}" for d, x, y in zip(ds, a.mean(0), b.mean(0), strict=True)
    )
    ours = f"contention vs tdma (K = 60, C = 1): {each}"
    return Outcome(direction(test), ours, f"tdma shorter by {test.text(unit='%')}")


# ---------------------------------------------------------------- Fig. 7
def _fig7(runs: pd.DataFrame) -> pd.DataFrame:
    return cube(runs, ["K", "S"])


def _by_s(c: pd.DataFrame, k: float) -> tuple[list[float], np.ndarray]:
    ss = levels(c, k)
    return ss, series(c, *[(k, s) for s in ss])


def _curve_text(ss: list[float], w: np.ndarray) -> str:
    return ", ".join(f"S={s:g}: {m:.0f}" for s, m in zip(ss, w.mean(axis=0), strict=True))


def judge_fig7_k60(runs: pd.DataFrame) -> Outcome | None:
    """S* = 10 at K = 60: reproduced if W(10) is below both neighbours' (paired); if the
    least mean is another S, refuted when W(10) is above it (paired), else unresolved."""
    n, c = PAPER["fig7_k60"].numbers, _fig7(runs)
    ss, w = _by_s(c, n["K"])
    if n["S"] not in ss or not len(w):
        return None
    i10, best = ss.index(n["S"]), int(np.argmin(w.mean(axis=0)))
    ours = f"S* = {ss[best]:g} at K = {n['K']:g} ({_curve_text(ss, w)})"
    if best == i10:
        near = [j for j in (i10 - 1, i10 + 1) if 0 <= j < len(ss)]
        tests = [(ss[j], paired(w[:, j] - w[:, i10])) for j in near]
        verdict = combine_all([direction(t) for _, t in tests])
        text = "; ".join(f"W(S={s:g}) - W(S=10) {t.text(digits=0)}" for s, t in tests)
        return Outcome(verdict, ours, text)
    test = paired(w[:, i10] - w[:, best])
    verdict = "refuted" if direction(test) == "reproduced" else "unresolved"
    return Outcome(verdict, ours, f"W(S=10) - W(S={ss[best]:g}) {test.text(digits=0)}")


def judge_fig7_k10(runs: pd.DataFrame) -> Outcome | None:
    """S*(K=10) > 1 beats S = 1 (paired) and the largest K has a smaller S* (by the means):
    reproduced; S = 1 best at K = 10 with the runner-up worse (paired): refuted."""
    k0, c = PAPER["fig7_k10"].numbers["K"], _fig7(runs)
    ks = [k for k in {key[0] for key in c.columns} if not isinstance(k, str)]
    ss, w = _by_s(c, k0)
    if 1.0 not in ss or len(ss) < 2 or not len(w) or not ks:
        return None
    hi_ss, hi_w = _by_s(c, max(ks))
    best, one = int(np.argmin(w.mean(axis=0))), ss.index(1.0)
    s_high = hi_ss[int(np.argmin(hi_w.mean(axis=0)))] if len(hi_w) else math.nan
    ours = f"S* = {ss[best]:g} at K = {k0:g} ({_curve_text(ss, w)}); "
    ours += f"S* = {s_high:g} at K = {max(ks):g}"
    if best != one:
        test = paired(w[:, one] - w[:, best])
        verdict = direction(test)
        if verdict == "reproduced" and not s_high < ss[best]:
            verdict = "unresolved"
        return Outcome(verdict, ours, f"W(S=1) - W(S={ss[best]:g}) {test.text(digits=0)}")
    runner = int(np.argsort(w.mean(axis=0))[1])
    test = paired(w[:, runner] - w[:, one])
    verdict = "refuted" if direction(test) == "reproduced" else "unresolved"
    return Outcome(verdict, ours, f"W(S={ss[runner]:g}) - W(S=1) {test.text(digits=0)}")


def judge_kf3_s(runs: pd.DataFrame) -> Outcome | None:
    """Fig. 7 against Fig. 4: at each K of the verdict points with every S, the makespan-
    optimal S vs the throughput-optimal S (C = 60, D = 2, closed form); shown at one K
    suffices (combine_any)."""
    c = _fig7(runs)
    outs = []
    for k in sorted(k for k in {key[0] for key in c.columns} if not isinstance(k, str)):
        ss = levels(c, k)
        if k < 10 or len(ss) < 2:
            continue
        s_thr = max(ss, key=lambda s: throughput(ChannelConfig(60, int(s), 2), int(k)))
        got = _optimum_apart(c, k, ss, s_thr, "S")
        if got is not None:
            outs.append((k, got))
    if not outs:
        return None
    return Outcome(
        combine_any([o.verdict for _, o in outs]),
        "; ".join(f"K={k:g}: {o.ours}" for k, o in outs),
        "; ".join(f"K={k:g}: {o.test}" for k, o in outs),
    )


def judge_s_influence(runs: pd.DataFrame) -> Outcome | None:
    """The influence of S grows with K: per seed, the spread of W over S (std / mean across
    the S values) at the largest K minus at K = 10."""
    c = _fig7(runs)
    ks = sorted(k for k in {key[0] for key in c.columns} if not isinstance(k, str) and k >= 10)
    if len(ks) < 2:
        return None
    lo_k, hi_k = ks[0], ks[-1]
    ss = sorted(set(levels(c, lo_k)) & set(levels(c, hi_k)))
    w = series(c, *[(lo_k, s) for s in ss], *[(hi_k, s) for s in ss])
    if len(ss) < 2 or not len(w):
        return None
    a, b = w[:, : len(ss)], w[:, len(ss) :]
    spread_a = a.std(axis=1, ddof=1) / a.mean(axis=1)
    spread_b = b.std(axis=1, ddof=1) / b.mean(axis=1)
    test = paired(100 * (spread_b - spread_a))
    ours = (
        f"spread of W over S = {', '.join(f'{s:g}' for s in ss)}: {100 * spread_a.mean():.1f}% "
        f"at K = {lo_k:g}, {100 * spread_b.mean():.1f}% at K = {hi_k:g}"
    )
    return Outcome(direction(test), ours, f"growth {test.text(unit=' pp')}")


# ---------------------------------------------------------------- Fig. 8
def judge_fig8(runs: pd.DataFrame) -> Outcome | None:
    """Within the paper's C range (C <= 60: nine values), per seed over K >= 20: C helps if
    W(C_min) > W(C_max); the benefit saturates if the gain of the upper half of the range (in
    log C, C_mid to C_max) is below that of the lower half (C_min to C_mid)."""
    n, c = PAPER["fig8"].numbers, cube(runs, ["K", "C"])
    ks = sorted(k for k in {key[0] for key in c.columns} if not isinstance(k, str))
    ks = [k for k in ks if k >= n["K_min"]]
    if not ks:
        return None
    cs = sorted(set.intersection(*[{x for x in levels(c, k) if x <= n["C_max"]} for k in ks]))
    if len(cs) < 3:
        return None
    lo, hi = cs[0], cs[-1]
    mid = min(cs[1:-1], key=lambda x: abs(math.log(x) - 0.5 * math.log(lo * hi)))
    w = series(c, *[(k, x) for k in ks for x in (lo, mid, hi)]).reshape(-1, len(ks), 3)
    if not len(w):
        return None
    first = (w[:, :, 0] - w[:, :, 1]) / w[:, :, 0]
    second = (w[:, :, 1] - w[:, :, 2]) / w[:, :, 0]
    helps = paired(100 * (first + second).mean(axis=1))
    sat = paired(100 * (first - second).mean(axis=1))
    ours = (
        f"K = {', '.join(f'{k:g}' for k in ks)}: C {lo:g} -> {mid:g} gains "
        f"{100 * first.mean():.1f}%, C {mid:g} -> {hi:g} gains {100 * second.mean():.1f}%"
    )
    test = f"gain C {lo:g} -> {hi:g} {helps.text(unit='%')}; "
    test += f"lower minus upper half {sat.text(unit=' pp')}"
    return Outcome(combine_all([direction(helps), direction(sat)]), ours, test)


FIG7_VARIANTS: tuple[tuple[str, Callable[[pd.DataFrame], pd.DataFrame]], ...] = (
    ("", main_runs),
    (" downlink=all", variant_runs("downlink=all")),
)
CHANNEL_ROWS: tuple[Row, ...] = (
    Row("fig6", "fig6", gain_judge("comm")),
    Row("fig6", "fig6", gain_judge(f"comm {FALLBACK}"), label=f" {FALLBACK}"),
    Row("fig6_dstar", "fig6", judge_fig6_dstar),
    Row("kf3_d", "fig6", judge_kf3_d),
    Row("reservation", "fig6", judge_reservation),
    *(
        Row(key, "fig7", judge, pick, label)
        for label, pick in FIG7_VARIANTS
        for key, judge in (("fig7_k60", judge_fig7_k60), ("fig7_k10", judge_fig7_k10))
    ),
    Row("fig7_k60", "fig7", judge_fig7_k60, variant_runs(FALLBACK), f" {FALLBACK}"),
    Row("fig7_k60", "fig7", judge_fig7_k60, variant_runs(LITERAL), " literal A*"),
    Row("kf3_s", "fig7", judge_kf3_s),
    Row("s_influence", "fig7", judge_s_influence),
    Row("fig8", "fig8", judge_fig8),
)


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
