"""The reproduction section: each of the paper's claims (:mod:`bench.report.paper`) judged
from our runs, with the command that made them. 'Ours' is always computed, never copied.
The channel figures (6-8) are judged in :mod:`bench.report.claims_channel`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from bench.report.aggregate import SweepData, mean_at, select, values
from bench.report.channel import crossover_k
from bench.report.gaps import gap_markdown
from bench.report.paper import PAPER
from bench.report.tables import (
    cell,
    main_rows,
    md_table,
    pivot_markdown,
    status_line,
)
from sim.channel import ChannelConfig

MeanCI = tuple[float, float]


@dataclass
class Claim:
    figure: str
    claim: str
    paper: str
    ours: str
    verdict: str  # "reproduced" | "refuted" | "unresolved" | "not run"
    how: str
    command: str

    @classmethod
    def of(cls, key: str, d: SweepData | None = None, **fill: str) -> Claim:
        """The paper's claim ``key`` (:data:`PAPER`), not yet judged; ``fill`` completes its
        text templates; ``d`` (or the claim's sweep) gives the command."""
        p = PAPER[key]
        return cls(
            p.figure.format(**fill),
            p.claim.format(**fill),
            p.paper,
            "-",
            "not run",
            p.how,
            command(d, p.sweep),
        )


def command(d: SweepData | None, sweep: str | None) -> str:
    """The commands that produce a claim's runs and report (the variant actually stored)."""
    if d is None and sweep is None:
        return "agvbench report (closed form)"
    name = d.sweep.name if d is not None else sweep
    variant = d.sweep.variant if d is not None else "full"
    flags = (" --quick" if variant.startswith("quick") else "") + (
        " --mrta sa" if variant.endswith("+sa") else ""
    )
    return f"agvbench sweep {name}{flags}; agvbench report"


def mean_ci(t: pd.DataFrame, metric: str = "makespan", **where: Any) -> MeanCI | None:
    """(mean, 95% CI half-width) of ``metric`` at the point ``where`` selects."""
    sel = select(t, **where)
    if not len(sel) or f"{metric}_mean" not in sel:
        return None
    m, ci = float(sel[f"{metric}_mean"].iloc[0]), float(sel[f"{metric}_ci95"].iloc[0])
    return None if np.isnan(m) else (m, 0.0 if np.isnan(ci) else ci)


def pm(x: MeanCI) -> str:
    return f"{x[0]:.0f} ± {x[1]:.0f}"


def apart(a: MeanCI, b: MeanCI) -> bool:
    """The two 95% intervals do not overlap."""
    return abs(a[0] - b[0]) > a[1] + b[1]


def _within(ours: float, paper: float, tol_pp: float) -> str:
    return "reproduced" if abs(100 * ours - paper) <= tol_pp else "refuted"


def claim_fig5(d: SweepData | None) -> Claim:
    c = Claim.of("fig5", d)
    if d is None:
        return c
    n, t = PAPER["fig5"].numbers, main_rows(d.table)
    gains, ratios = {}, {}
    for k in values(t, "K"):
        if n["K_above"] < float(k) <= n["K_max"]:
            lo, co = mean_at(t, scheme="local", K=k), mean_at(t, scheme="comm ideal", K=k)
            if lo and co:
                gains[k], ratios[k] = (lo - co) / lo, lo / co - 1
    if not gains:
        return c
    g, r = float(np.mean(list(gains.values()))), float(np.mean(list(ratios.values())))
    each = ", ".join(f"K={k}: {100 * v:.1f}%" for k, v in gains.items())
    c.ours = f"{100 * g:.2f}% ({each}); W_local / W_comm - 1 = {100 * r:.1f}%"
    c.verdict = _within(g, n["gain_pct"], n["tolerance_pp"])
    capped = [mean_at(t, "failed", scheme="local", K=k) or 0.0 for k in gains]
    if any(capped):
        c.ours += (
            f"; local hit the slot cap in {100 * float(np.mean(capped)):.0f}% of these "
            "runs (its makespan is then the cap, so the gain is a lower bound)"
        )
    return c


def claim_fig5_beyond10(d: SweepData | None) -> Claim:
    c = Claim.of("fig5_beyond10", d)
    if d is None:
        return c
    t, k0 = main_rows(d.table), PAPER["fig5_beyond10"].numbers["K"]
    parts, rises, falls = [], [], []
    for scheme in ("uncontrolled", "local"):
        w0 = mean_ci(t, scheme=scheme, K=int(k0))
        found = [(k, mean_ci(t, scheme=scheme, K=k)) for k in values(t, "K") if float(k) > k0]
        later = [(k, x) for k, x in found if x is not None]
        if w0 is None or not later:
            return c
        kb, best = min(later, key=lambda kx: kx[1][0])
        parts.append(f"{scheme}: W(10) = {pm(w0)}, least beyond 10: W({kb}) = {pm(best)}")
        rises.append(w0[0] <= best[0])
        falls.append(best[0] < w0[0] and apart(w0, best))
    c.ours = "; ".join(parts)
    c.verdict = "reproduced" if all(rises) else "refuted" if all(falls) else "unresolved"
    return c


def _loss(t: pd.DataFrame, scheme: str, k_min: float) -> float | None:
    """Mean over K >= k_min of (W_scheme - W_ideal) / W_ideal."""
    out = []
    for k in values(t, "K"):
        w, ideal = mean_at(t, scheme=scheme, K=k), mean_at(t, scheme="comm ideal", K=k)
        if float(k) >= k_min and w is not None and ideal:
            out.append((w - ideal) / ideal)
    return float(np.mean(out)) if out else None


def claim_fig5_sigma(d: SweepData | None) -> Claim:
    c = Claim.of("fig5_sigma", d)
    if d is None:
        return c
    t, k_min = main_rows(d.table), PAPER["fig5_sigma"].numbers["K_min"]
    names = ("local", "uncontrolled", "comm sigma=0.1", "comm sigma=0.3")
    losses = {s: _loss(t, s, k_min) for s in (*names, "comm sigma=0.1 S=2", "comm sigma=0.3 S=2")}
    local = losses["local"]
    if local is None or losses["comm sigma=0.3"] is None:
        return c
    c.ours = "loss vs ideal: " + ", ".join(
        f"{s}: {100 * v:.1f}%" for s, v in losses.items() if v is not None
    )
    sig = [v for s, v in losses.items() if s in names[2:] and v is not None]
    c.verdict = "reproduced" if all(v < 0.5 * local for v in sig) else "refuted"
    return c


def claim_fig5_duplication(d: SweepData | None) -> Claim:
    c = Claim.of("fig5_duplication", d)
    if d is None:
        return c
    t, k_min = main_rows(d.table), PAPER["fig5_duplication"].numbers["K_min"]
    shares, parts = [], []
    for sigma in ("0.1", "0.3"):
        pairs = [
            (mean_at(t, scheme=f"comm sigma={sigma}", K=k),
             mean_at(t, scheme=f"comm sigma={sigma} S=2", K=k))
            for k in values(t, "K") if float(k) >= k_min
        ]  # fmt: skip
        wins = [two < one for one, two in pairs if one is not None and two is not None]
        if not wins:
            return c
        shares.append(float(np.mean(wins)))
        parts.append(f"sigma={sigma}: S=2 lower at {sum(wins)} of {len(wins)} K")
    c.ours = "; ".join(parts)
    good, bad = all(s >= 0.75 for s in shares), all(s <= 0.25 for s in shares)
    c.verdict = "reproduced" if good else "refuted" if bad else "unresolved"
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
    ok = k2 is not None and abs(k2 - n["K"]) <= n["tolerance_K"]
    c.verdict = "reproduced" if ok else "refuted"
    if not ok:
        c.ours += " (the readings that would give 72: table below)"
    return c


def claim_fig4a(d: SweepData | None) -> Claim:
    c = Claim.of("fig4a", d)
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
    c.verdict = "reproduced" if rising else "refuted"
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
    c = Claim.of("trend", d, figure=figure, what=what)
    if d is None or group not in d.table or "K" not in d.table:
        return c
    turns = _turning(main_rows(d.table), group)
    if not turns:
        return c
    label = "" if group == "scheme" else f"{group}="
    c.ours = ", ".join(f"{label}{cell(g)}: K*={k:g}" for g, (k, _) in turns.items())
    inner = [i for _, i in turns.values()]
    c.verdict = "reproduced" if all(inner) else "unresolved" if any(inner) else "refuted"
    return c


def all_claims(datas: dict[str, SweepData]) -> list[Claim]:
    from bench.report.claims_channel import claim_fig6, claim_fig7, claim_fig8

    f5, f7 = datas.get("fig5"), datas.get("fig7")
    return [
        claim_fig4a(datas.get("fig4")),
        claim_fig4(),
        claim_fig5(f5),
        claim_fig5_beyond10(f5),
        claim_fig5_sigma(f5),
        claim_fig5_duplication(f5),
        claim_trend(f5, "Fig. 5", "scheme"),
        claim_fig6(datas.get("fig6")),
        *claim_fig7(f7),
        claim_trend(f7, "Fig. 7", "S"),
        claim_fig8(datas.get("fig8")),
    ]


def reproduction_markdown(datas: dict[str, SweepData]) -> str:
    """The reproduction section: every claim judged, then the figure-shaped tables."""
    from bench.report.claims_channel import readings_72

    claims = all_claims(datas)
    variants = ", ".join(f"{n}: {d.sweep.variant}" for n, d in datas.items()) or "none"
    lines = [
        "## Reproduction of the paper's Section 5 claims",
        "",
        "Generated by `agvbench report` from the results store (sweep variants: "
        f"{variants}). 'Paper' is the number in the paper's text (its figures are blank "
        "in our copy); 'ours' is computed from our runs, never copied, and no default was "
        "tuned to meet the paper. Verdicts: reproduced; refuted (the evidence is in 'ours'); "
        "unresolved (the 95% CIs overlap or the data cannot tell). Regenerate with "
        "`for s in gap fig4 fig5 fig6 fig7 fig8; do agvbench sweep $s --db F --no-report; "
        "done; agvbench report --db F --out DIR --reproduction docs/benchmarks.md` "
        "(figures: `DIR/<sweep>.png`; sweep definitions and timings: docs/results/sweeps.md).",
        "",
        md_table(
            ["figure", "claim", "paper", "ours", "verdict", "how ours is computed", "command"],
            [[c.figure, c.claim, c.paper, c.ours, c.verdict, c.how, c.command] for c in claims],
        ),
        "",
        "### Fig. 4(c): readings that would put the crossover at K = 72",
        "",
        readings_72(),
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
